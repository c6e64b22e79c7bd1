"""Every primary config composes (with and without its smoke preset), passes its pipeline's
validation, and every ``_target_`` node in it instantiates."""

from __future__ import annotations

import importlib
import importlib.util
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from conftest import CONF_DIR, REPO_ROOT, compose_config
from hydra.utils import instantiate
from omegaconf import DictConfig, ListConfig, OmegaConf

from pipelines.framework import ConfigError

PRIMARY_CONFIGS = sorted(path.stem for path in CONF_DIR.glob("*.yaml") if path.stem != "base")
SMOKE_PRESETS = sorted(path.stem for path in (CONF_DIR / "experiment").glob("*_smoke.yaml"))


def _variants() -> list[tuple[str, tuple[str, ...]]]:
    variants = []
    for name in PRIMARY_CONFIGS:
        variants.append((name, ()))
        if f"{name}_smoke" in SMOKE_PRESETS:
            variants.append((name, (f"experiment={name}_smoke",)))
    return variants


VARIANTS = _variants()
OUTPUTS = "test-outputs-never-written"


@cache
def composed(name: str, overrides: tuple[str, ...]) -> DictConfig:
    """Each variant is composed once; tests must not modify the result."""
    cfg = compose_config(name, [*overrides, f"paths.outputs={OUTPUTS}"])
    OmegaConf.set_readonly(cfg, True)
    return cfg
IDS = [" ".join((name, *overrides)) for name, overrides in VARIANTS]


def target_nodes(node, path: str = "") -> list[tuple[str, DictConfig]]:
    """Every mapping with a ``_target_`` key anywhere in the config, with its dotted path."""
    found = []
    if isinstance(node, DictConfig):
        if "_target_" in node:
            found.append((path or "<root>", node))
        for key in node:
            found += target_nodes(node._get_node(key), f"{path}.{key}" if path else str(key))
    elif isinstance(node, ListConfig):
        for index in range(len(node)):
            found += target_nodes(node._get_node(index), f"{path}[{index}]")
    return found


def test_primary_configs_are_discovered():
    assert "appendix_a" in PRIMARY_CONFIGS
    assert "appendix_a_smoke" in SMOKE_PRESETS


@pytest.mark.parametrize("preset", SMOKE_PRESETS)
def test_every_smoke_preset_belongs_to_a_primary_config(preset):
    assert preset.removesuffix("_smoke") in PRIMARY_CONFIGS


@pytest.mark.parametrize(("name", "overrides"), VARIANTS, ids=IDS)
def test_config_composes_and_resolves(name, overrides):
    container = OmegaConf.to_container(composed(name, overrides), resolve=True)
    assert container["paths"]["outputs"] == OUTPUTS
    assert isinstance(container["seed"], int)
    assert isinstance(container["n_jobs"], int)


@pytest.mark.parametrize(("name", "overrides"), VARIANTS, ids=IDS)
def test_config_passes_its_pipeline_validation(name, overrides):
    if importlib.util.find_spec(f"pipelines.{name}") is None:  # a module or a package
        pytest.skip(f"no pipelines/{name}.py nor pipelines/{name}/")
    module = importlib.import_module(f"pipelines.{name}")
    module.validate(composed(name, overrides))


@pytest.mark.parametrize(("name", "overrides"), VARIANTS, ids=IDS)
def test_every_target_instantiates(name, overrides):
    for path, node in target_nodes(composed(name, overrides)):
        try:
            instantiate(node)
        except Exception as error:  # the failing node's path makes the report useful
            pytest.fail(f"{name}: {path} ({node._target_}) does not instantiate: {error}")


@pytest.mark.parametrize("name", PRIMARY_CONFIGS)
def test_run_and_sweep_folders_live_under_outputs(name, tmp_path):
    cfg = compose_config(name, [f"paths.outputs={tmp_path}"], hydra_config=True)
    run_dir = Path(cfg.hydra.run.dir)
    sweep_dir = Path(cfg.hydra.sweep.dir)
    assert run_dir.parent == tmp_path / "runs" / name
    assert sweep_dir.parent == tmp_path / "multiruns" / name
    # microseconds in the folder name: quick successive runs never share a folder
    assert len(run_dir.name.split("-")[-1]) == 6
    assert cfg.hydra.job.chdir is False


def test_target_nodes_finds_nested_targets():
    cfg = OmegaConf.create(
        {"a": {"_target_": "builtins.dict", "b": {"_target_": "builtins.list"}},
         "c": [{"_target_": "builtins.set"}], "d": 1}
    )
    assert [path for path, _ in target_nodes(cfg)] == ["a", "a.b", "c[0]"]


# --- groups, swaps and the vocabulary ----------------------------------------------------------

RUNNING = (REPO_ROOT / "docs" / "running.md").read_text()
DOCUMENTED_SWAPS = [line.split("python -m ", 1)[1].split("#")[0].split()
                    for line in RUNNING.split("## Configuring")[1]
                    .split("```bash")[1].split("```")[0].strip().splitlines()]


@pytest.mark.parametrize("command", DOCUMENTED_SWAPS, ids=[" ".join(c) for c in DOCUMENTED_SWAPS])
def test_the_documented_swaps_compose_and_validate(command):
    from pipelines.framework.overrides import job_configs
    module_name, *arguments = command
    module = importlib.import_module(module_name)
    configs = job_configs(CONF_DIR, module_name.split(".")[1],
                          [*arguments, f"paths.outputs={OUTPUTS}"])
    assert configs
    for cfg in configs:
        module.validate(cfg)


def test_a_swap_replaces_the_target_and_keeps_the_figure_size():
    octant = compose_config("fig4", ["reward_space=octant"])
    assert octant.reward_space._target_ == "rrc.reward_space.octant"
    assert octant.reward_space.n == 1000  # the figure's size, not the option's default
    from pipelines import fig4
    from pipelines.groups import build_reward_space

    rewards = build_reward_space(fig4.validate(compose_config(
        "fig4", ["reward_space=octant", "reward_space.n=50"])))
    assert rewards.shape == (50, 3) and (rewards >= 0).all()
    sampled = fig4.validate(compose_config("fig4", ["reward_space=sampled",
                                                    "reward_space.n=60"]))
    first, again = build_reward_space(sampled), build_reward_space(sampled)
    np.testing.assert_array_equal(first, again)  # drawn from the run's seed
    other = build_reward_space(fig4.validate(compose_config(
        "fig4", ["reward_space=sampled", "reward_space.n=60", "seed=1"])))
    assert not np.allclose(first, other)
    np.testing.assert_allclose(np.linalg.norm(first, axis=1), 1.0)


def test_a_multirun_over_a_group_gives_one_job_per_option():
    from pipelines.framework.overrides import job_configs

    configs = job_configs(CONF_DIR, "fig4", ["-m", "selection=hard_volume_removal,random,"
                                             "information_gain", "soft=none,appendix_c"])
    targets = sorted({cfg.selection._target_ for cfg in configs})
    assert len(configs) == 6 and targets == ["rrc.selection.HardVolumeRemoval",
                                            "rrc.selection.InformationGain",
                                            "rrc.selection.RandomScorer"]
    assert sum(1 for cfg in configs if not cfg.soft) == 3


@pytest.mark.parametrize("group", ["reward_space", "selection", "human"])
def test_every_option_of_a_group_builds_its_rrc_object(group):
    import functools

    from pipelines.groups import build_human, build_scorer

    for path in sorted((CONF_DIR / group).glob("*.yaml")):
        node = OmegaConf.create({"option": OmegaConf.load(path)}).option  # placed, as composed
        assert node._target_.startswith("rrc."), path
        rng = np.random.default_rng(0)
        if group == "selection":
            scorer = build_scorer(node, rng)
            assert type(scorer).__name__ == node._target_.rsplit(".", 1)[1]
        elif group == "human":
            human = build_human(node, np.array([1.0, 0.0]), rng)
            assert np.array_equal(human.reward, [1.0, 0.0])
        else:
            built = instantiate(node)
            if isinstance(built, functools.partial):
                built = built(rng=rng)
            assert built.shape[0] == node.n


@pytest.mark.parametrize(("name", "old", "new"), [
    ("fig2", "+reward_space.count=5", "reward_space.n"),
    ("fig4", "+ground_truth_count=5", "n_ground_truths"),
    ("fig4", "+soft.ground_truth_count=5", "soft.n_ground_truths"),
    ("fig6", "+n_true_rewards=5", "n_ground_truths"),
    ("fig6_adaptive", "+n_true_rewards=5", "n_ground_truths"),
    ("fig5", "+beta0_grid.num=5", "robot.beta0_grid"),
    ("fig4", "+selection.max_candidates=5", "max_candidates"),
    ("fig3", "+env.pairs_per_world=5", "env.n_pairs"),
    ("fig5", "+decision_rule=map", "robot.decision_rule"),
    ("fig6_scenes", "+n_true_rewards=5", "n_ground_truths"),
    ("fig4_kinds", "+ground_truth_count=5", "n_ground_truths"),
    ("fig6", "+lava.horizon=12", "env=lava_paper"),
])
def test_an_old_name_is_one_line_naming_the_new_one(name, old, new):
    from pipelines.framework import ConfigError

    module = importlib.import_module(f"pipelines.{name}")
    cfg = compose_config(name, [old, f"paths.outputs={OUTPUTS}"])
    with pytest.raises(ConfigError) as caught:
        module.validate(cfg)
    from pipelines.framework.validation import RENAMED

    key = old.lstrip("+").split("=")[0]
    key = next(name for name in RENAMED if key == name or key.startswith(f"{name}."))
    message = str(caught.value)
    assert message.startswith(f"{key}: renamed; allowed: {new}")
    assert message.endswith("(docs/CONFIG.md)") and "\n" not in message
    with pytest.raises(ConfigError, match=f"^{key}: renamed; allowed: {new}"):
        from pipelines.framework.overrides import check_overrides

        check_overrides(CONF_DIR, name, [old.lstrip("+")])


@pytest.mark.parametrize("name", PRIMARY_CONFIGS)
def test_every_pipeline_schema_mirrors_its_config(name):
    """Each pipeline's ``Config`` (a pydantic model extending Base) has exactly the keys of its
    composed YAML: every composed key is declared, every required field is composed."""
    from pipelines.framework import Base

    schema = importlib.import_module(f"pipelines.{name}").Config
    assert issubclass(schema, Base)
    keys = set(composed(name, ())) - {"hydra"}
    fields = {field.alias or field_name: field for field_name, field in
              schema.model_fields.items()}
    assert keys <= set(fields), keys - set(fields)
    assert {key for key, field in fields.items() if field.is_required()} <= keys


@pytest.mark.parametrize("name", ["fig5", "fig6", "fig6_adaptive", "fig6_scenes"])
def test_the_old_lava_group_names_the_env_option(name):
    from pipelines.framework import ConfigError
    from pipelines.framework.overrides import check_overrides

    with pytest.raises(ConfigError, match="^lava: renamed; allowed: env=lava_paper"):
        check_overrides(CONF_DIR, name, ["lava=paper"])
    assert composed(name, ()).env._target_ == "rrc.envs.gridworld.lava.make_lava"



def test_the_group_schemas_take_their_defaults_from_the_library_s_signatures():
    import inspect

    from pipelines import groups
    from rrc import selection

    for schema, key, target in [(groups.HardVolumeRemoval, "worst_case_kinds",
                                 selection.HardVolumeRemoval),
                                (groups.SoftScorer, "min_weight", selection.InformationGain),
                                (groups.SoftScorer, "min_weight", selection.SoftVolumeRemoval),
                                (groups.RandomScorer, "per", selection.RandomScorer)]:
        library = inspect.signature(target).parameters[key].default
        default = schema.model_fields[key].default
        assert default == (list(library) if isinstance(library, tuple) else library), key


def test_a_library_default_is_one_the_functions_share():
    from pipelines.framework import library_default

    def first(scale=1.0, kinds=("a", "b"), needed=None): ...
    def second(scale=2.0, needed=None): ...
    def third(scale): ...

    assert library_default("kinds", first) == ["a", "b"]
    assert library_default("needed", first, second) is None
    with pytest.raises(TypeError, match=r"^scale: got the defaults \[1.0, 2.0\]"):
        library_default("scale", first, second)
    with pytest.raises(TypeError, match="^scale: got no default in .*third"):
        library_default("scale", third)
    with pytest.raises(TypeError, match="^kinds: got no default in .*second"):
        library_default("kinds", first, second)


def test_the_lava_robot_s_decision_rule_defaults_to_the_library_s():
    import inspect

    from pipelines.lava_scenes import Robot
    from rrc import misspecification

    for function in (misspecification.expected_regret_under_rule,
                     misspecification.misspecification_curves,
                     misspecification.event_sequence_curves):
        library = inspect.signature(function).parameters["rule"].default
        assert Robot.model_fields["decision_rule"].default == library, function.__name__


@pytest.mark.parametrize("mass", [0.5, 0.999, 0.0, 1.0, -0.2])
def test_a_credible_mass_is_checked_by_the_library(mass):
    """The schema's range is the library's: a value passes exactly when rrc.metrics takes it,
    and a refusal is the library's one line, naming the key."""
    from pipelines.framework import Schema, check
    from pipelines.groups import CredibleMass
    from rrc.metrics import credible_set

    class Probe(Schema):
        credible_mass: CredibleMass

    config = OmegaConf.create({"credible_mass": mass})
    try:
        credible_set(np.ones(1), mass)
    except ValueError as error:
        with pytest.raises(ConfigError) as refused:
            check(config, Probe)
        assert str(refused.value) == str(error).replace("mass:", "credible_mass:", 1)
    else:
        assert check(config, Probe).credible_mass == mass


@pytest.mark.parametrize("count", [0, 1, 2, 7])
def test_max_candidates_is_checked_by_the_library(count):
    from pipelines.framework import Schema, check
    from pipelines.groups import MaxCandidates
    from rrc.selection import comparison_candidates

    class Probe(Schema):
        max_candidates: MaxCandidates

    config = OmegaConf.create({"max_candidates": count})
    try:
        comparison_candidates(np.zeros((1, 3)), count)
    except ValueError as error:
        with pytest.raises(ConfigError, match="^max_candidates: got ") as refused:
            check(config, Probe)
        assert str(refused.value) == str(error)
    else:
        assert check(config, Probe).max_candidates == count


def test_a_library_checked_field_names_its_key_where_the_library_names_its_argument():
    from typing import Annotated

    from pydantic import AfterValidator

    from pipelines.framework import Schema, check, library_checked

    def library(width):
        if width < 3:
            raise ValueError(f"width: got {width}; allowed: an integer >= 3")

    class Node(Schema):
        size: Annotated[int, AfterValidator(library_checked(library))]

    class Probe(Schema):
        node: Node

    assert check(OmegaConf.create({"node": {"size": 3}}), Probe).node.size == 3
    with pytest.raises(ConfigError, match=r"^node\.size: got 2; allowed: an integer >= 3$"):
        check(OmegaConf.create({"node": {"size": 2}}), Probe)


@pytest.mark.parametrize(("key", "value"), [("n_corrections", 1), ("n_corrections", 2),
                                            ("segment_length", 0), ("segment_length", 3)])
def test_a_grounding_s_ranges_are_the_grid_feedback_environment_s(key, value):
    from pipelines.framework import Schema, check
    from pipelines.groups import Grounding
    from rrc.envs.gridworld.feedback import GridFeedbackEnvironment

    values = {"n_corrections": 8, "segment_length": 4, "proxy_count": 2, key: value}
    config = OmegaConf.create({"grounding": values})

    class Probe(Schema):
        grounding: Grounding

    try:
        GridFeedbackEnvironment((), **{key: value})
    except ValueError as error:
        with pytest.raises(ConfigError) as refused:
            check(config, Probe)
        assert str(refused.value) == f"grounding.{error}"
    else:
        assert getattr(check(config, Probe).grounding, key) == value
