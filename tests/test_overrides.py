"""Command-line overrides are checked before Hydra runs: one line, exit code 2, nothing written."""

from __future__ import annotations

import pytest
from conftest import CONF_DIR, files_under

from pipelines._overrides import check_overrides
from pipelines._validation import ConfigError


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


def test_the_allowed_part_lists_the_real_alternatives():
    with pytest.raises(ConfigError) as caught:
        check_overrides(CONF_DIR, "appendix_a", ["experiment=no_such_preset"])
    presets = sorted(path.stem for path in (CONF_DIR / "experiment").glob("*.yaml"))
    assert presets and all(name in str(caught.value) for name in presets)
    with pytest.raises(ConfigError) as caught:
        check_overrides(CONF_DIR, "appendix_a", ["epsilon_grid.cout=3"])
    assert "count" in str(caught.value)


def test_valid_overrides_and_hydra_flags_pass():
    check_overrides(CONF_DIR, "appendix_a", ["seed=3", "experiment=appendix_a_smoke"])
    check_overrides(CONF_DIR, "appendix_a", ["hydra/launcher=joblib", "hydra.job.chdir=false"])
    check_overrides(CONF_DIR, "appendix_a", ["-m", "seed=1,2"])  # sweeps are Hydra's to check


def test_a_typo_on_the_command_line_exits_2_and_writes_nothing(run_module, outputs_dir):
    finished = run_module("pipelines.appendix_a", "experiment=appendix_a_smoke", "sed=3")
    assert finished.returncode == 2
    lines = finished.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: sed: not a key")
    assert files_under(outputs_dir) == []
