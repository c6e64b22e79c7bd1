"""Bad command lines are one line, exit code 2, and leave nothing behind.

Sweeps are expanded (globs included) and every job validated before the first one runs; a
group given no option, or removed, names the group and its options; a dict-valued key is
either accepted or refused without contradicting itself; a missing ``--outputs`` folder is a
wrong argument (2), not a failed claim (1).
"""

from __future__ import annotations

import pytest
from conftest import CONF_DIR, files_under

from pipelines import fig4_kinds, verify
from pipelines.framework import ConfigError
from pipelines.framework.overrides import job_configs


def _composition_error(config_name: str, overrides: list[str]) -> str:
    """The one-line message of the ConfigError the overrides raise."""
    with pytest.raises(ConfigError) as caught:
        job_configs(CONF_DIR, config_name, overrides)
    assert "\n" not in str(caught.value)
    return str(caught.value)


def _one_error_line(finished) -> str:
    lines = finished.stderr.strip().splitlines()
    assert finished.returncode == 2, finished.stderr[-2000:]
    assert len(lines) == 1, finished.stderr[-2000:]
    assert lines[0].startswith("error: ") and "; allowed: " in lines[0]
    return lines[0]


# --- glob sweeps -------------------------------------------------------------------------------


def test_a_glob_sweep_expands_to_every_option_of_its_group():
    configs = job_configs(CONF_DIR, "fig6", ["-m", "experiment=fig6_smoke", "env=glob(*)"])
    targets = sorted(cfg.env._target_ for cfg in configs)
    options = sorted(CONF_DIR.glob("env/*.yaml"))  # every option of the group, the study's too
    assert len(configs) == len(options) >= 3
    assert "rrc.envs.gridworld.lava.make_lava" in targets
    assert "rrc.envs.gridworld.world.make_gridworlds" in targets
    only_lava = job_configs(CONF_DIR, "fig6",
                            ["-m", "env=glob(*,exclude=[rgb*,flights])", "seed=1,2"])
    assert [(cfg.env._target_, cfg.seed) for cfg in only_lava] == [
        ("rrc.envs.gridworld.lava.make_lava", 1), ("rrc.envs.gridworld.lava.make_lava", 2)]


def test_a_glob_over_presets_composes_each_of_them():
    configs = job_configs(CONF_DIR, "fig6", ["-m", "experiment=glob(fig6_*smoke)"])
    assert len(configs) == len(list(CONF_DIR.glob("experiment/fig6_*smoke.yaml"))) == 3


@pytest.mark.slow
def test_a_glob_sweep_with_a_bad_option_stops_before_any_job(run_module, outputs_dir):
    finished = run_module("pipelines.fig6", "-m", "experiment=fig6_smoke", "env=glob(*)",
                          "n_jobs=1")
    line = _one_error_line(finished)
    # the first option of the glob (by name) that Figure 6 cannot take, named in one line
    assert line.startswith("error: env._target_: got '") and "make_lava" in line
    assert "make_lava'" not in line.split(";")[0]
    assert "#0 :" not in finished.stdout + finished.stderr  # Hydra launched no job
    assert files_under(outputs_dir) == []  # no sweep folder


# --- groups without an option --------------------------------------------------------------------


def test_an_empty_group_option_names_the_group_and_its_options():
    assert _composition_error("fig4", ["reward_space="]) == (
        "reward_space: no option given; allowed: one of circle, octant, sampled, sphere")


@pytest.mark.slow
def test_a_removed_group_is_one_line_naming_the_group_and_its_options(run_module, outputs_dir):
    line = _one_error_line(run_module("pipelines.fig4", "~reward_space"))
    assert line.startswith("error: reward_space: no option of the group (no _target_); allowed: "
                           "one of rrc.reward_space.fibonacci_sphere")
    assert "reward_space=octant,sampled,sphere" in line and "discriminator" not in line
    assert files_under(outputs_dir) == []


@pytest.mark.slow
def test_an_empty_group_option_on_the_command_line_is_one_line(run_module, outputs_dir):
    line = _one_error_line(run_module("pipelines.fig4", "reward_space="))
    assert "overrides:" not in line and "search path" not in line
    assert files_under(outputs_dir) == []


# --- a dict-valued key ---------------------------------------------------------------------------


def test_a_new_key_inside_a_dict_value_names_that_key_and_how_to_add_it():
    assert _composition_error("fig4_kinds", ["costs={off:1.0}"]) == (
        "costs.off: not a key of the fig4_kinds config; allowed: one of the keys under 'costs': "
        "none yet (prefix a new key with +: +costs={off:1.0})")


def test_the_dict_value_its_message_suggests_is_accepted():
    for override, costs in (("+costs={off:1.0}", {"off": 1.0}), ("+costs.off=0.5", {"off": 0.5})):
        [cfg] = job_configs(CONF_DIR, "fig4_kinds", [override])
        assert fig4_kinds.validate(cfg).costs == costs


def test_removing_a_key_that_is_no_group_names_the_groups():
    assert _composition_error("fig6", ["~human"]).startswith(
        "~human: not in the defaults list of conf/fig6.yaml; allowed: one of the config groups ")


# --- verify's --outputs --------------------------------------------------------------------------


def test_verify_of_a_missing_outputs_folder_is_exit_2_and_one_line(tmp_path, capsys):
    missing = tmp_path / "no_such_outputs"
    assert verify.main(["--outputs", str(missing)]) == 2
    assert capsys.readouterr().err.strip() == (
        f"error: --outputs: {missing}: no such folder; allowed: the paths.outputs folder of "
        "earlier runs")
    assert not missing.exists()


def test_verify_of_an_outputs_folder_without_results_still_fails_the_check(tmp_path, capsys):
    assert verify.main(["--outputs", str(tmp_path)]) == 1
    assert "no saved results" in capsys.readouterr().err
