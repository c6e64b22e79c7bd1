"""Command-line overrides checked before Hydra starts a run.

Hydra reports a mistyped key or an unknown config option in several lines and exits with code 1,
after it has created the run folder. :func:`check_overrides` composes the config with the
command line's overrides first and turns such a mistake into the project's one-line form
``error: <key>: <what is wrong>; allowed: <what is allowed>`` with exit code 2, before anything
is written. Multirun sweeps (``-m``) and Hydra's own flags (``--help``, ``--cfg``) are left to
Hydra, which checks them itself.
"""

from __future__ import annotations

import re
from pathlib import Path

from hydra import compose, initialize_config_dir
from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from pipelines._validation import ConfigError

_HYDRA_FLAGS = ("-m", "--multirun", "-h", "--help", "--hydra-help", "-c", "--cfg", "-i", "--info",
                "-p", "--package", "--run", "-r", "--shell-completion", "-sc", "--config-dir",
                "-cd", "--config-path", "-cp", "--config-name", "-cn", "--experimental-rerun")


def _allowed_keys(config: DictConfig, dotted_key: str) -> str:
    """The keys next to ``dotted_key`` in ``config`` (its parent's keys), as a readable list."""
    parent_key = dotted_key.rsplit(".", 1)[0] if "." in dotted_key else ""
    parent = OmegaConf.select(config, parent_key) if parent_key else config
    if not isinstance(parent, DictConfig):
        return f"'{parent_key}' has no sub-keys"
    keys = ", ".join(sorted(str(key) for key in parent.keys()))
    where = f"under '{parent_key}'" if parent_key else "at the top level"
    return f"one of the keys {where}: {keys} (prefix a new key with +)"


def _one_line(error: Exception, config_dir: Path, config_name: str) -> str:
    message = str(error).strip()
    unknown = re.match(r"Could not override '([^']+)'", message)
    if unknown:
        key = unknown.group(1)
        with initialize_config_dir(str(config_dir), version_base="1.3"):
            config = compose(config_name)
        allowed = _allowed_keys(config, key)
        return f"{key}: not a key of the {config_name} config; allowed: {allowed}"
    missing = re.search(r"Could not find '([^'/]+)/([^']+)'", message)
    if missing:
        group, option = missing.groups()
        options = re.findall(r"^\t(\S+)$", message.split("Config search path")[0], re.MULTILINE)
        allowed = ", ".join(options) if options else f"the files of conf/{group}/"
        return f"{group}: no option '{option}'; allowed: {allowed}"
    return " ".join(line.strip() for line in message.splitlines() if line.strip())


def check_overrides(config_dir: Path, config_name: str, arguments: list[str]) -> None:
    """Raise :class:`ConfigError` (one line) when the overrides do not compose with the config.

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
        return
    try:
        with initialize_config_dir(str(config_dir), version_base="1.3"):
            compose(config_name, overrides=list(arguments))
    except (HydraException, OmegaConfBaseException, ValueError) as error:
        raise ConfigError(_one_line(error, config_dir, config_name)) from None
