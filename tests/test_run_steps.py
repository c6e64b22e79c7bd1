"""pipelines.run_steps: several pipeline command lines in one process (make reproduce)."""

from __future__ import annotations

import pandas as pd
import pytest

from pipelines import run_steps


@pytest.mark.slow
def test_two_hydra_runs_and_a_plain_main_in_one_process(tmp_path, capsys):
    outputs = tmp_path / "outputs"
    code = run_steps.main([
        f"fig3 paths.outputs={outputs}",
        f"fig3 paths.outputs={outputs} env.seed=1",
        f"verify --outputs {outputs}",
    ])
    assert code == 0
    runs = list((outputs / "runs" / "fig3").iterdir())
    assert len(runs) == 2 and all((run / ".hydra" / "config.yaml").exists() for run in runs)
    claims = pd.read_csv(outputs / "report" / "claims.csv")
    assert set(claims["figure"]) == {"fig3"} and claims["passed"].all()
    assert "all 3 steps" in capsys.readouterr().out


def test_a_failing_step_stops_the_run_with_its_exit_code(tmp_path, capsys):
    outputs = tmp_path / "outputs"
    code = run_steps.main([f"fig3 paths.outputs={outputs} reward_space.count=3",
                           f"fig3 paths.outputs={outputs}"])
    assert code == 2
    error = capsys.readouterr().err
    assert "reward_space" in error and "later steps not run" in error
    assert not (outputs / "runs").exists()


def test_unknown_modules_and_empty_steps_are_errors(capsys):
    assert run_steps.main(["no_such_figure"]) == 2
    assert "pipelines.no_such_figure" in capsys.readouterr().err
    assert run_steps.main([""]) == 2
    assert run_steps.main([]) == 2
