"""Command-line overrides checked before Hydra starts a run.

Hydra reports a mistyped key or an unknown config option in several lines and exits with code 1,
after it has created the run folder. :func:`job_configs` composes the config with the command
line's overrides first, for a multirun (``-m``) once per job of the sweep, and turns such a
mistake into the project's one-line form ``error: <key>: <what is wrong>; allowed: <what is
allowed>`` with exit code 2, before anything is written. Hydra's own flags (``--help``,
``--cfg``, ``--config-name`` ...) are left to Hydra, which checks them itself.
"""

from __future__ import annotations

import itertools
import re
from pathlib import Path

from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import ValueType
from hydra.errors import HydraException
from omegaconf import DictConfig, ListConfig, OmegaConf, open_dict
from omegaconf.errors import OmegaConfBaseException

from pipelines.framework.validation import ConfigError, check_writable_folder, renamed

_MULTIRUN_FLAGS = ("-m", "--multirun")
_HYDRA_FLAGS = ("-h", "--help", "--hydra-help", "-c", "--cfg", "-i", "--info",
                "-p", "--package", "--run", "-r", "--shell-completion", "-sc", "--config-dir",
                "-cd", "--config-path", "-cp", "--config-name", "-cn", "--experimental-rerun")
_GRAMMAR = "key=value in Hydra's override grammar (quote a value with special characters)"


def _compose(config_dir: Path, config_name: str, overrides: list[str] = (),
             with_hydra: bool = False) -> DictConfig:
    with initialize_config_dir(str(config_dir), version_base="1.3"):
        return compose(config_name, overrides=list(overrides), return_hydra_config=with_hydra)


def _allowed_keys(config: DictConfig, dotted_key: str, how_to_add: str = "") -> str:
    """The keys next to ``dotted_key`` in ``config`` (its deepest existing parent's), readable;
    ``how_to_add`` is Hydra's suggestion of the override that adds the key."""
    parts = dotted_key.split(".")[:-1]
    while parts and not isinstance(OmegaConf.select(config, ".".join(parts)),
                                   DictConfig | ListConfig):
        parts.pop()
    parent_key = ".".join(parts)
    parent = OmegaConf.select(config, parent_key) if parent_key else config
    if isinstance(parent, ListConfig):
        return f"indices 0..{len(parent) - 1} of '{parent_key}' (it has {len(parent)} items)"
    keys = ", ".join(sorted(str(key) for key in parent.keys())) or "none yet"
    where = f"under '{parent_key}'" if parent_key else "at the top level"
    return f"one of the keys {where}: {keys} (prefix a new key with +{how_to_add})"


def _allowed_groups(config_dir: Path, config_name: str) -> str:
    config = _compose(config_dir, config_name, with_hydra=True)
    groups = sorted(key for key in config.hydra.runtime.choices if not key.startswith("hydra/"))
    return f"one of the config groups {', '.join(groups)}"


def _one_line(error: Exception, config_dir: Path, config_name: str, overrides: list[str]) -> str:
    message = str(error).strip()
    cause = str(error.__cause__ or "").strip().splitlines()
    unknown = re.match(r"Could not override '([^']+)'", message)
    if unknown and renamed(unknown.group(1)):
        return renamed(unknown.group(1))
    if unknown:
        return _unknown_key(unknown.group(1), message, cause, config_dir, config_name)
    missing = re.search(r"Could not find '([^'/]+)/([^']*)'", message)
    if missing:
        group, option = missing.groups()
        options = re.findall(r"^\t(\S+)$", message.split("Config search path")[0], re.MULTILINE)
        if group == "experiment":
            options = [name for name in options if _owner(config_dir, name) == config_name]
        allowed = ", ".join(options) if options else f"the files of conf/{group}/"
        if not option:  # `group=` with nothing after the =
            return f"{group}: no option given; allowed: one of {allowed}"
        return f"{group}: no option '{option}'; allowed: {allowed}"
    merging = re.match(r"Error merging override (\S+?)=", message)
    if merging:
        key = merging.group(1).lstrip("+~")
        reason = cause[0] if cause else "cannot be set"
        # the keys as the other overrides left them (an experiment preset may shorten a list)
        others = [override for override in overrides
                  if override.lstrip("+~").split("=", 1)[0] != key]
        try:
            config = _compose(config_dir, config_name, others)
        except (HydraException, OmegaConfBaseException, ValueError):
            config = _compose(config_dir, config_name)
        allowed = _allowed_keys(config, key)
        return f"{key}: {reason}; allowed: {allowed}"
    deleting = re.search(r"Could not delete from config. '([^']+)' does not exist", message)
    if deleting:
        key = deleting.group(1)
        allowed = _allowed_keys(_compose(config_dir, config_name), key)
        return f"~{key}: not a key of the {config_name} config; allowed: {allowed}"
    undeletable = re.match(r"Could not delete '([^']+)'. No match in the defaults list", message)
    if undeletable:
        group = undeletable.group(1)
        return (f"~{group}: not in the defaults list of conf/{config_name}.yaml; allowed: "
                f"{_allowed_groups(config_dir, config_name)}")
    repeated = re.match(r"(\S+) appears more than once in the final defaults list", message)
    if repeated:
        group = repeated.group(1)
        return (f"+{group}: the defaults list has {group} already; allowed: "
                f"{group}=<option> (without +) to replace it")
    text = " ".join(line.strip() for line in message.splitlines() if line.strip())
    return f"overrides: {text}; allowed: overrides that compose with conf/{config_name}.yaml"


def _unknown_key(key: str, message: str, cause: list[str], config_dir: Path,
                 config_name: str) -> str:
    """``key`` (or, for a mapping given as its value, the new key inside it) is not in the
    config; the keys that are, and how to add one."""
    if "@" in key or "/" in key:
        allowed = _allowed_groups(config_dir, config_name)
        return f"{key}: not a key of the {config_name} config; allowed: {allowed}"
    inner = re.search(r"full_key: (\S+)", "\n".join(cause))
    suggestion = re.search(r"To append to your config use (\S+)", message)
    how_to_add = ""
    if inner and inner.group(1).startswith(f"{key}.") and suggestion:
        # `costs={off:1.0}` merges into the mapping at `costs`: `off` is the unknown key
        key, how_to_add = inner.group(1), f": {suggestion.group(1)}"
    config = _compose(config_dir, config_name, with_hydra=key.startswith("hydra."))
    allowed = _allowed_keys(config, key, how_to_add)
    return f"{key}: not a key of the {config_name} config; allowed: {allowed}"


def _owner(config_dir: Path, preset: str) -> str | None:
    """The pipeline a preset of ``experiment/`` belongs to: the longest primary config name
    that prefixes it (``fig4_kinds_smoke`` is fig4_kinds', not fig4's)."""
    names = [path.stem for path in config_dir.glob("*.yaml")]
    owners = [name for name in names if preset.startswith(f"{name}_")]
    return max(owners, key=len, default=None)


def sweep_jobs(parsed) -> list[list[str]]:
    """The jobs of a multirun: the cartesian product of every sweep override's values (Hydra's
    basic sweeper does the same), each job a list of ``key=value`` overrides.

    A glob over a config group (``env=glob(*)``) expands to the group's options when the
    overrides were parsed with a config loader (:func:`expand_sweep` does); without one, and
    for a sweep that is not discrete (an interval, for an optimizing sweeper), raises
    ValueError.
    """
    choices: dict[str, list[str]] = {}  # a key given twice: the last one wins, as in Hydra
    for override in parsed:
        key = override.get_key_element()
        glob = override.value_type == ValueType.GLOB_CHOICE_SWEEP
        if not override.is_sweep_override():
            choices[key] = [f"{key}={override.get_value_element_as_str()}"]
        elif override.is_discrete_sweep() and not (glob and override.config_loader is None):
            choices[key] = [f"{key}={value}" for value in override.sweep_string_iterator()]
        else:
            raise ValueError(f"{key}: a sweep of type {override.value_type.name}")
    return [list(job) for job in itertools.product(*choices.values())]


def expand_sweep(config_dir: Path, overrides: list[str]) -> list[list[str]]:
    """:func:`sweep_jobs` of ``overrides``, a glob expanded against its group's options in
    ``config_dir`` (and in the search path's plugins, as Hydra's sweeper expands it)."""
    with initialize_config_dir(str(config_dir), version_base="1.3"):
        return sweep_jobs(_parse(overrides, GlobalHydra.instance().config_loader()))


def _parse(arguments: list[str], config_loader=None):
    """The overrides parsed one by one, so that a malformed one is named; a ``config_loader``
    lets a glob sweep list its group's options."""
    parser = OverridesParser.create(config_loader=config_loader)
    parsed = []
    for argument in arguments:
        try:
            parsed += parser.parse_overrides([argument])
        except HydraException as error:
            text = " ".join(line.strip() for line in str(error).splitlines() if line.strip())
            reason = text.split(" See https://")[0]
            reason = reason.replace(f"Error parsing override '{argument}' ", "")
            raise ConfigError(f"{argument}: not an override ({reason}); allowed: {_GRAMMAR}"
                              ) from None
    return parsed


def _resolved(config: DictConfig) -> DictConfig:
    """``config`` with every interpolation resolved, or a ConfigError naming the key."""
    try:
        OmegaConf.to_container(config, resolve=True)  # names the key, unlike OmegaConf.resolve
        OmegaConf.resolve(config)
    except OmegaConfBaseException as error:
        key = getattr(error, "full_key", None) or "config"
        reason = str(error).splitlines()[0]
        raise ConfigError(f"{key}: {reason}; allowed: a value, or an interpolation of an "
                          "existing key") from None
    return config


def job_configs(config_dir: Path, config_name: str, arguments: list[str]) -> list[DictConfig]:
    """The resolved config of every job the command line launches (one for a run, one per sweep
    point for ``-m``); raises :class:`ConfigError` (one line) when the overrides do not compose.

    Returns an empty list for Hydra's own flags, which Hydra checks itself.

    Parameters
    ----------
    config_dir : Path
        The folder of the primary configs (``conf/``).
    config_name : str
        The pipeline's primary config.
    arguments : list of str
        The command line after the program name (``sys.argv[1:]``).
    """
    if any(argument.split("=", 1)[0] in _HYDRA_FLAGS for argument in arguments):
        return []
    multirun = any(argument in _MULTIRUN_FLAGS for argument in arguments)
    overrides = [argument for argument in arguments if argument not in _MULTIRUN_FLAGS]
    _parse(overrides)  # a malformed override is named before anything is composed
    if multirun:
        try:
            jobs = expand_sweep(config_dir, overrides)
        except ValueError:  # a sweep this cannot expand (an interval) is Hydra's to check
            return []
    else:
        jobs = [overrides]
    configs = []
    for job in jobs:
        try:
            config = _compose(config_dir, config_name, job, with_hydra=True)
        except (HydraException, OmegaConfBaseException, ValueError) as error:
            raise ConfigError(_one_line(error, config_dir, config_name, job)) from None
        # as in a Hydra job: ${hydra:...} resolves, and the config has no hydra node
        HydraConfig.instance().set_config(config)
        _check_writable(config, ["paths.outputs", "hydra.sweep.dir" if multirun else
                                 "hydra.run.dir"])
        with open_dict(config):
            del config["hydra"]
        configs.append(_resolved(config))
    return configs


def _check_writable(config: DictConfig, keys: list[str]) -> None:
    """The outputs folder, and the folder Hydra creates first (the run's or the sweep's, by
    default inside it), must be folders that can be created and written: Hydra's own failure
    there is a traceback and exit code 1."""
    for key in keys:
        try:
            folder = OmegaConf.select(config, key)
        except OmegaConfBaseException:  # an interpolation that fails is named by _resolved
            return
        if isinstance(folder, str):
            check_writable_folder(key, folder)


def check_overrides(config_dir: Path, config_name: str, arguments: list[str]) -> None:
    """Raise :class:`ConfigError` (one line) when the overrides do not compose with the config
    (:func:`job_configs` without its result)."""
    job_configs(config_dir, config_name, arguments)
