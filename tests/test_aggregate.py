"""Merging a Hydra multirun: job folders into one table, each job's overrides as columns.

This module doubles as a tiny pipeline (FIGURE, plot, claims) so the command line can be run
on the fake sweep end to end.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
import yaml
from conftest import files_under, run_python_module

from pipelines import aggregate
from pipelines.framework import Claim, read_csv, write_csv_atomic
from pipelines.plots.style import new_figure

FIGURE = "aggregate_test"


def plot(tables):
    fig, ax = new_figure()
    ax.plot(tables["results"]["beta"], tables["results"]["value"])
    return {FIGURE: fig}


def claims(tables):
    results = tables["results"]
    return [Claim(FIGURE, "one row per job", len(results) == results["job"].nunique(),
                  f"{len(results)} rows")]


def make_job(sweep: Path, number: int, overrides: list[str], tables: dict[str, pd.DataFrame],
             outputs: Path | None = None):
    """A job folder as Hydra leaves it: .hydra/{overrides,config}.yaml and the job's tables."""
    folder = sweep / str(number)
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
    config = {"paths": {"outputs": str(outputs or sweep / "outputs")}}
    (folder / ".hydra" / "config.yaml").write_text(yaml.safe_dump(config))
    for name, table in tables.items():
        write_csv_atomic(table, folder / f"{name}.csv")
    return folder


@pytest.fixture
def sweep(tmp_path) -> Path:
    sweep = tmp_path / "multiruns" / "x" / "2026-01-01"
    sweep.mkdir(parents=True)
    (sweep / "multirun.yaml").write_text("hydra: {}\n")
    (sweep / "not_a_job").mkdir()
    for number in range(11):
        tables = {"results": pd.DataFrame({"value": [number * 0.1]})}
        if number % 2 == 0:
            tables["extra"] = pd.DataFrame({"step": [0, 1], "value": [number, number + 1]})
        make_job(sweep, number, [f"beta={number / 2}", "+tag=run", "experiment=x_smoke",
                                 "env.sizes=[1,2]"], tables, outputs=tmp_path / "outputs")
    return sweep


def test_jobs_are_read_in_numeric_order(sweep):
    assert [folder.name for folder in aggregate.job_folders(sweep)] == [str(n) for n in range(11)]


def test_overrides_become_columns(sweep):
    tables = aggregate.aggregate_multirun(sweep)
    results = tables["results"]
    assert list(results.columns[:5]) == ["job", "beta", "tag", "experiment", "env.sizes"]
    assert results["beta"].tolist() == [n / 2 for n in range(11)]
    assert results["value"].tolist() == [n * 0.1 for n in range(11)]
    assert set(results["tag"]) == {"run"} and set(results["env.sizes"]) == {"[1, 2]"}


def test_a_table_missing_from_some_jobs_merges_the_others(sweep):
    extra = aggregate.aggregate_multirun(sweep)["extra"]
    assert extra["job"].drop_duplicates().astype(int).tolist() == list(range(0, 11, 2))
    assert len(extra) == 2 * 6


def test_a_column_the_table_has_is_kept(tmp_path):
    sweep = tmp_path / "sweep"
    make_job(sweep, 0, ["beta=1.0"], {"results": pd.DataFrame({"beta": [0.25]})})
    assert aggregate.aggregate_multirun(sweep)["results"]["beta"].tolist() == [0.25]


def test_a_folder_without_jobs_is_an_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="no job folders"):
        aggregate.aggregate_multirun(tmp_path)


def test_wrong_folders_and_pipelines_are_one_line_errors(sweep, tmp_path, capsys):
    run_folder = tmp_path / "runs" / "x" / "2026-01-01"
    make_job(run_folder.parent, 0, [], {"results": pd.DataFrame({"value": [0.0]})})
    (sweep / "0" / "pipeline.json").write_text('{"module": "pipelines.fig6", "figure": "fig6"}')
    cases = [
        ([str(tmp_path / "missing")], "no such folder; allowed: a multirun folder"),
        ([str(run_folder.parent)], "not a multirun folder (no multirun.yaml); allowed: "),
        ([str(sweep), "--pipeline", "no_such_pipeline"], "--pipeline: no module"),
        ([str(sweep), "--pipeline", "fig5"], "job 0 ran 'pipelines.fig6'; allowed: "),
    ]
    for arguments, message in cases:
        assert aggregate.main(arguments) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0]
    assert not (tmp_path / "outputs").exists() and not (sweep / "results.csv").exists()


def test_command_line_writes_merged_tables_figure_and_claims(sweep, tmp_path):
    outputs = tmp_path / "outputs"
    assert aggregate.main([str(sweep), "--pipeline", __name__]) == 0
    merged = read_csv(sweep / "results.csv")
    assert len(merged) == 11
    pd.testing.assert_frame_equal(read_csv(outputs / "results" / FIGURE / "results.csv"), merged)
    assert {path.name for path in files_under(outputs / "figures")} == {
        f"{FIGURE}.png", f"{FIGURE}.pdf"}
    claims_table = read_csv(outputs / "report" / "claims.csv")
    assert claims_table[["figure", "passed"]].values.tolist() == [[FIGURE, True]]
    assert (outputs / "report" / "index.html").exists()
    # the merged result's provenance names every job's config
    provenance = json.loads((outputs / "results" / FIGURE / "provenance.json").read_text())
    assert len(provenance["configs"]) == len(aggregate.job_folders(sweep))


@pytest.mark.slow
def test_a_real_multirun_is_merged_by_the_command_line(tmp_path):
    outputs = tmp_path / "outputs"
    # the joblib launcher runs the jobs in other processes: they must find the pipeline module
    swept = run_python_module("pipelines.appendix_a", "-m", "hydra/launcher=joblib",
                              "hydra.launcher.n_jobs=2", "experiment=appendix_a_smoke",
                              "seed=0,1", "n_jobs=1", f"paths.outputs={outputs}")
    assert swept.returncode == 0, swept.stderr
    # a multirun job writes its tables only; figures and claims wait for the aggregate
    assert not (outputs / "figures").exists() and not (outputs / "report").exists()
    (sweep,) = (outputs / "multiruns" / "appendix_a").iterdir()

    merged = run_python_module("pipelines.aggregate", str(sweep))
    assert merged.returncode == 0, merged.stderr
    results = read_csv(sweep / "results.csv")
    assert sorted(set(zip(results["job"], results["seed"], strict=True))) == [(0, 0), (1, 1)]
    pd.testing.assert_frame_equal(read_csv(outputs / "results" / "appendix_a" / "results.csv"),
                                  results)
    claims_table = read_csv(outputs / "report" / "claims.csv")
    assert len(claims_table) == 4 and claims_table["passed"].all()
    assert (outputs / "figures" / "appendix_a.png").exists()
