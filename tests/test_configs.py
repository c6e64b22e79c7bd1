"""Every primary config composes (with and without its smoke preset), passes its pipeline's
validation, and every ``_target_`` node in it instantiates."""

from __future__ import annotations

import importlib
from functools import cache
from pathlib import Path

import pytest
from conftest import CONF_DIR, REPO_ROOT, compose_config
from hydra.utils import instantiate
from omegaconf import DictConfig, ListConfig, OmegaConf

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
    if not (REPO_ROOT / "pipelines" / f"{name}.py").exists():
        pytest.skip(f"no pipelines/{name}.py")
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
