"""Concurrent runs on one outputs folder leave a complete claims.csv and report."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pandas as pd
import pytest

from pipelines import report
from pipelines.framework import Claim, read_csv
from pipelines.framework.outputs import collect_claims, load_results, publish

ROOT = Path(__file__).resolve().parent.parent


def _fake_pipeline(index: int):
    """A module-like object with one claim, publishing figure ``fake<index>``."""

    class Fake:
        FIGURE = f"fake{index}"
        __spec__ = None
        __name__ = f"fake_pipeline_{index}"

        @staticmethod
        def plot(tables):
            return {}

        @staticmethod
        def claims(tables):
            return [Claim(f"fake{index}", f"claim of run {index}", True, str(index))]

    return Fake


def test_a_slow_report_build_does_not_overwrite_a_newer_report(tmp_path, monkeypatch):
    # The first run reads claims.csv and is slow to render its report; the other runs publish
    # meanwhile. Its report, built from the older claims.csv, must not be the last one written.
    render = report.render_report
    first_is_rendering = threading.Event()

    def render_slowly_the_first_time(*arguments):
        if not first_is_rendering.is_set():
            first_is_rendering.set()
            time.sleep(0.5)
        return render(*arguments)

    monkeypatch.setattr(report, "render_report", render_slowly_the_first_time)
    tables = {"results": pd.DataFrame({"x": [1.0]})}

    def run(index):
        if index > 0:
            first_is_rendering.wait(timeout=30)
        publish(_fake_pipeline(index), tables, tmp_path)

    with ThreadPoolExecutor(4) as pool:
        list(pool.map(run, range(4)))
    claims = read_csv(tmp_path / "report" / "claims.csv")
    assert sorted(claims["figure"]) == [f"fake{i}" for i in range(4)]
    page = (tmp_path / "report" / "index.html").read_text()
    for i in range(4):
        assert f"claim of run {i}" in page


def _start(*arguments: str) -> subprocess.Popen:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.Popen([sys.executable, *arguments], cwd=ROOT, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)


def _wait(process: subprocess.Popen) -> None:
    output, _ = process.communicate(timeout=600)
    assert process.returncode == 0, output[-2000:]


@pytest.mark.slow
def test_fig4_and_fig5_during_a_fig6_multirun_leave_complete_claims_and_report(tmp_path):
    outputs = tmp_path / "outputs"
    sweep = tmp_path / "sweep"
    common = [f"paths.outputs={outputs}", "n_jobs=1", "progress=false"]
    multirun = _start("-m", "pipelines.fig6", "-m", "experiment=fig6_smoke",
                      "human.beta0_star=0,5", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2",
                      f"hydra.sweep.dir={sweep}", *common)
    others = [_start("-m", f"pipelines.{name}", f"experiment={name}_smoke",
                     f"hydra.run.dir={tmp_path / name}", *common) for name in ("fig4", "fig5")]
    _wait(multirun)
    aggregate = _start("-m", "pipelines.aggregate", str(sweep), "--pipeline", "fig6")
    for process in [*others, aggregate]:
        _wait(process)

    claims = read_csv(outputs / "report" / "claims.csv")
    assert set(claims["figure"]) == {"fig4", "fig5", "fig6"}
    assert not claims.duplicated(["figure", "claim"]).any()
    # Each figure's rows are exactly the claims of its saved results.
    for figure in ("fig4", "fig5", "fig6"):
        module_name, tables = load_results(outputs / "results" / figure)
        module = __import__(module_name, fromlist=["claims"])
        expected = sorted(claim.claim for claim in collect_claims(module, tables))
        assert sorted(claims.loc[claims["figure"] == figure, "claim"]) == expected
    # The report is the one built from the final claims and figures.
    figures = sorted(path.stem for path in (outputs / "figures").glob("*.png"))
    assert {"fig4", "fig5", "fig6"} <= set(figures)
    page = (outputs / "report" / "index.html").read_text()
    assert page == report.render_report(figures, claims, None, report.load_provenance(outputs))
