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


def test_figures_drawn_in_the_background_are_the_ones_drawn_in_process(tmp_path):
    """run_steps draws each figure in a child process while the next step computes: the same
    PNG bytes as a run that draws them itself, and a report that shows every figure."""
    background, inline = tmp_path / "background", tmp_path / "inline"
    assert run_steps.main([f"fig3 paths.outputs={background} progress=false",
                           f"fig3 paths.outputs={background} progress=false env.seed=1"]) == 0
    assert run_steps.run_step(f"fig3 paths.outputs={inline} progress=false env.seed=1") == 0
    png = "figures/fig3.png"
    assert (background / png).read_bytes() == (inline / png).read_bytes()
    assert (background / "figures" / "fig3.pdf").stat().st_size > 0
    assert 'src="../figures/fig3.png"' in (background / "report" / "index.html").read_text()


def test_a_figure_that_cannot_be_drawn_stops_the_steps(tmp_path, monkeypatch, capfd):
    import pipelines.fig3

    def broken(tables):
        raise RuntimeError("no canvas")

    monkeypatch.setattr(pipelines.fig3, "plot", broken)
    outputs = tmp_path / "outputs"
    code = run_steps.main([f"fig3 paths.outputs={outputs} progress=false",
                           f"fig3 paths.outputs={outputs} progress=false env.seed=1",
                           f"fig3 paths.outputs={outputs} progress=false env.seed=2"])
    error = capfd.readouterr().err
    assert code == 1
    assert "no canvas" in error and "drawing the figures of fig3 failed" in error
    assert len(list((outputs / "runs" / "fig3").iterdir())) == 2   # the third never ran
    claims = pd.read_csv(outputs / "report" / "claims.csv")
    assert set(claims["figure"]) == {"fig3"}                        # the claims were saved


def test_a_child_drawing_is_stopped_at_once_when_the_run_is(tmp_path):
    """An interrupted run does not wait for its drawing: stop() ends the child now."""
    import os
    import time
    import types

    from pipelines.framework.outputs import BackgroundFigures

    def slow_plot(tables):
        time.sleep(60)
        return {}

    background = BackgroundFigures()
    background.start(types.SimpleNamespace(FIGURE="slow", plot=slow_plot), {}, tmp_path)
    pid = background._child[0]
    started = time.monotonic()
    background.stop()
    assert time.monotonic() - started < 10
    assert background.failure() is not None and background.failure()[0] == "the figures of slow"
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)   # reaped: no child left
