"""Command-line overrides are checked before Hydra runs: one line, exit code 2, nothing written."""

from __future__ import annotations

import pytest
from conftest import CONF_DIR, files_under

from pipelines.framework import ConfigError
from pipelines.framework.overrides import _owner, check_overrides, job_configs, sweep_jobs


@pytest.mark.parametrize(
    ("overrides", "named"),
    [
        (["seed_typo=3"], "seed_typo: not a key of the appendix_a config"),
        (["epsilon_grid.cout=3"], "epsilon_grid.cout: not a key"),
        (["experiment=no_such_preset"], "experiment: no option 'no_such_preset'"),
    ],
)
def test_a_bad_override_is_one_line_naming_the_key(overrides, named):
    with pytest.raises(ConfigError) as caught:
        check_overrides(CONF_DIR, "appendix_a", overrides)
    message = str(caught.value)
    assert named in message
    assert "allowed:" in message
    assert "\n" not in message


@pytest.mark.parametrize("pipeline", ["appendix_a", "fig4", "fig6"])
def test_the_allowed_part_lists_the_real_alternatives(pipeline):
    with pytest.raises(ConfigError) as caught:
        check_overrides(CONF_DIR, pipeline, ["experiment=no_such_preset"])
    allowed = str(caught.value).split("; allowed: ")[1].split(", ")
    presets = sorted(path.stem for path in (CONF_DIR / "experiment").glob("*.yaml"))
    own = [name for name in presets if _owner(CONF_DIR, name) == pipeline]
    assert own and sorted(allowed) == own  # the pipeline's presets only (not fig6_adaptive's)
    assert f"{pipeline}_smoke" in allowed
    with pytest.raises(ConfigError) as caught:
        check_overrides(CONF_DIR, "appendix_a", ["epsilon_grid.cout=3"])
    assert "count" in str(caught.value)


def test_valid_overrides_and_hydra_flags_pass():
    check_overrides(CONF_DIR, "appendix_a", ["seed=3", "experiment=appendix_a_smoke"])
    check_overrides(CONF_DIR, "appendix_a", ["hydra/launcher=joblib", "hydra.job.chdir=false"])
    check_overrides(CONF_DIR, "appendix_a", ["-m", "seed=1,2"])


def test_a_typo_on_the_command_line_exits_2_and_writes_nothing(run_module, outputs_dir):
    finished = run_module("pipelines.appendix_a", "experiment=appendix_a_smoke", "sed=3")
    assert finished.returncode == 2
    lines = finished.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: sed: not a key")
    assert files_under(outputs_dir) == []


@pytest.mark.parametrize(
    ("overrides", "named"),
    [
        (["experiment=appendix_a_smoke", "choice_sets.4.kind=random"],
         "choice_sets.4.kind: list index out of range; allowed: indices 0..2"),
        (["seed=[1"], "seed=[1: not an override"),
        (["seed"], "seed: not an override"),
        (["~no_such_key"], "~no_such_key: not a key"),
        (["seed=${no_such_key}"], "seed: Interpolation key 'no_such_key' not found"),
        (["hydra.run.dirr=x"], "hydra.run.dirr: not a key of the appendix_a config; allowed: "
                               "one of the keys under 'hydra.run': dir"),
        (["-m", "seed=1,2", "sed=3"], "sed: not a key of the appendix_a config"),
        (["-m", "experiment=appendix_a_smoke,no_such_preset"],
         "experiment: no option 'no_such_preset'"),
    ],
)
def test_every_composition_error_is_one_line_with_what_is_allowed(overrides, named):
    with pytest.raises(ConfigError) as caught:
        job_configs(CONF_DIR, "appendix_a", overrides)
    message = str(caught.value)
    assert message.startswith(named)
    assert "; allowed: " in message and "\n" not in message


def test_a_multirun_gives_the_config_of_every_job():
    configs = job_configs(CONF_DIR, "appendix_a", ["-m", "seed=1,2", "n_jobs=1,2,3"])
    assert sorted((cfg.seed, cfg.n_jobs) for cfg in configs) == [
        (seed, n_jobs) for seed in (1, 2) for n_jobs in (1, 2, 3)]
    assert all("hydra" not in cfg for cfg in configs)
    assert job_configs(CONF_DIR, "appendix_a", ["--cfg", "job"]) == []  # Hydra's to check


def test_sweep_jobs_are_the_cartesian_product_in_hydra_order():
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parsed = OverridesParser.create().parse_overrides(
        ["seed=1,2", "+a=range(0,3)", "n_jobs=1", "seed=3,4"])
    jobs = sweep_jobs(parsed)
    assert jobs == [[f"seed={s}", f"+a={a}", "n_jobs=1"] for s in (3, 4) for a in (0, 1, 2)]
    glob = OverridesParser.create().parse_overrides(["experiment=glob(*)"])
    with pytest.raises(ValueError):
        sweep_jobs(glob)


def test_an_old_name_on_the_command_line_names_the_new_one():
    with pytest.raises(ConfigError) as caught:
        check_overrides(CONF_DIR, "fig4", ["reward_space.count=5"])
    assert str(caught.value) == ("reward_space.count: renamed; allowed: reward_space.n "
                                 "(docs/CONFIG.md)")


@pytest.mark.slow
def test_a_bad_value_in_one_job_of_a_sweep_stops_the_sweep_before_it_starts(run_module,
                                                                             outputs_dir):
    finished = run_module("pipelines.appendix_a", "-m", "experiment=appendix_a_smoke",
                          "epsilon_grid.count=21,-5")
    assert finished.returncode == 2
    assert finished.stderr.strip().splitlines() == [
        "error: epsilon_grid.count: got -5; allowed: an integer >= 3"]
    assert files_under(outputs_dir) == []
