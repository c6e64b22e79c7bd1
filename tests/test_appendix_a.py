"""Appendix A end to end: the pieces against brute force, the smoke run through the compose API
and as a real ``python -m`` subprocess, bad configs, and ``verify`` on good and tampered data."""

from __future__ import annotations

import json
import shutil
from itertools import product
from math import comb

import numpy as np
import pandas as pd
import pytest
from conftest import BLAS_THREADS, compose_config, files_under, run_python_module
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.figure import Figure

from pipelines import appendix_a
from pipelines.framework import ConfigError, read_csv, write_csv_atomic
from rrc.belief import GridBelief, kl_divergence
from rrc.choice import beta_from_epsilon, boltzmann_entropy, log_choice_probabilities

SMOKE = "experiment=appendix_a_smoke"


def brute_force_path_returns(cell_rewards: np.ndarray) -> list[float]:
    """Every right/down path from the top-left to the bottom-right cell, walked move by move."""
    rows, cols = cell_rewards.shape
    returns = []
    for moves in product("RD", repeat=rows + cols - 2):
        if moves.count("D") != rows - 1:
            continue
        row = col = 0
        total = cell_rewards[0, 0]
        for move in moves:
            row, col = (row + 1, col) if move == "D" else (row, col + 1)
            total += cell_rewards[row, col]
        returns.append(total)
    return returns


@pytest.mark.parametrize(("rows", "cols"), [(2, 2), (2, 5), (3, 4), (4, 4)])
def test_lattice_paths_are_every_monotone_path(rows, cols):
    spec = {"rows": rows, "cols": cols, "low": -1.0, "high": 1.0}
    values = appendix_a.choice_sets.lattice_path_values(spec, np.random.default_rng(3))
    cell_rewards = np.random.default_rng(3).uniform(-1.0, 1.0, size=(rows, cols))
    assert len(values) == comb(rows + cols - 2, rows - 1)
    np.testing.assert_allclose(np.sort(values), np.sort(brute_force_path_returns(cell_rewards)))


def test_random_values_are_seeded_and_in_range():
    spec = {"count": 50, "low": -2.0, "high": 3.0}
    first = appendix_a.choice_sets.random_values(spec, np.random.default_rng(1))
    assert first.shape == (50,) and first.min() >= -2.0 and first.max() <= 3.0
    np.testing.assert_array_equal(
        first, appendix_a.choice_sets.random_values(spec, np.random.default_rng(1)))


def test_gridworld_values_are_trajectory_returns_of_one_unit_reward():
    spec = {"height": 5, "width": 5, "n_regions": 4, "detour": 2, "reward_count": 32,
            "n_noisy": 1, "noise_scale": 0.5}
    values = appendix_a.choice_sets.gridworld_values(spec, np.random.default_rng(2))
    again = appendix_a.choice_sets.gridworld_values(spec, np.random.default_rng(2))
    np.testing.assert_array_equal(values, again)
    assert values.ndim == 1 and len(values) >= 2
    # a trajectory enters at most manhattan + detour cells, each scoring within [-sqrt 3, sqrt 3]
    assert np.abs(values).max() <= np.sqrt(3) * (5 + 5 - 2 + 2)


@given(st.floats(0.1, 100.0), st.integers(3, 50), st.integers(0, 6))
def test_epsilon_grid_covers_the_whole_range(span, count, log_points):
    grid = appendix_a.tasks.epsilon_grid(span, count, log_points, 1e-9)
    assert grid[0] == 0.0 and grid[-1] == span
    assert np.all(np.diff(grid) > 0)
    assert len(grid) == count + 2 * log_points


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.integers(3, 8), st.floats(0.1, 0.9))
def test_the_optimizer_finds_boltzmann(seed, n_choices, fraction):
    rng = np.random.default_rng(seed)
    values = rng.uniform(-1.0, 1.0, size=n_choices)
    span = values.max() - values.min()
    unit_values = (values - values.min()) / span
    p, _ = appendix_a.tasks.max_entropy_distribution(unit_values, 1.0 - fraction,
                                               rng.dirichlet(np.ones(n_choices)), "SLSQP")
    beta = beta_from_epsilon(values, fraction * span)
    log_boltzmann = log_choice_probabilities(values, beta)
    assert abs(p @ values - (values.max() - fraction * span)) < 1e-7 * span
    assert kl_divergence(np.log(p), log_boltzmann) < 1e-6
    assert GridBelief(np.log(p)).entropy() <= boltzmann_entropy(values, beta) + 1e-9


# --- the smoke run through the compose API -----------------------------------------------------

@pytest.fixture(scope="module")
def smoke_tables(tmp_path_factory):
    outputs = tmp_path_factory.mktemp("appendix_a")
    cfg = compose_config("appendix_a", [SMOKE, f"paths.outputs={outputs}", "n_jobs=1",
                                        "progress=false"])
    appendix_a.validate(cfg)
    return cfg, appendix_a.run(appendix_a.validate(cfg))


def test_smoke_run_tables(smoke_tables):
    cfg, tables = smoke_tables
    assert set(tables) == {"results", "curve", "maxent", "choices"}
    results, curve = tables["results"], tables["curve"]
    assert results["set"].tolist() == [spec["name"] for spec in cfg.choice_sets]
    for row in results.itertuples():
        points = curve[curve["set"] == row.set].sort_values("epsilon")
        assert points["epsilon"].iloc[0] == 0.0
        assert points["epsilon"].iloc[-1] == pytest.approx(row.max - row.min)
        assert points["beta"].iloc[0] == np.inf and points["beta"].iloc[-1] == -np.inf
    choices_per_set = tables["choices"].groupby("set", sort=False).size()
    assert results["n_choices"].tolist() == choices_per_set.tolist()


def test_smoke_run_claims_all_pass(smoke_tables):
    _, tables = smoke_tables
    claims = appendix_a.claims(tables)
    assert len(claims) == 4
    assert all(claim.passed for claim in claims), [claim.evidence for claim in claims]


def test_plot_draws_one_figure(smoke_tables):
    _, tables = smoke_tables
    figures = appendix_a.plot(tables)
    assert list(figures) == ["appendix_a"] and isinstance(figures["appendix_a"], Figure)
    assert len(figures["appendix_a"].axes) == 3


def test_rerun_reads_the_cache_and_gives_the_same_tables(smoke_tables):
    cfg, tables = smoke_tables
    cached = files_under(f"{cfg.paths.outputs}/cache/tasks/appendix_a")
    assert len(cached) == len(cfg.choice_sets)
    again = appendix_a.run(appendix_a.validate(cfg))
    for name, table in tables.items():
        pd.testing.assert_frame_equal(table, again[name])


def test_two_workers_give_the_same_tables(smoke_tables, tmp_path):
    cfg, tables = smoke_tables
    parallel = appendix_a.run(appendix_a.validate(compose_config(
        "appendix_a", [SMOKE, f"paths.outputs={tmp_path}", "n_jobs=2", "progress=false"])))
    for name, table in tables.items():
        pd.testing.assert_frame_equal(table, parallel[name])


@pytest.mark.slow
def test_the_command_line_gives_bit_identical_tables_for_one_and_two_workers(tmp_path,
                                                                            command_line_run):
    # without a BLAS thread limit in the environment, the in-process run of n_jobs=1 would use a
    # multi-threaded BLAS and differ from the single-threaded workers in the last bits: both
    # runs (the shared one has n_jobs=2) are started without the limits
    two_workers, result = command_line_run
    assert result.returncode == 0, result.stderr
    one = tmp_path / "jobs_1"
    finished = run_python_module("pipelines.appendix_a", SMOKE, "n_jobs=1", f"paths.outputs={one}",
                                 unset=BLAS_THREADS)
    assert finished.returncode == 0, finished.stderr
    paths = sorted((one / "results" / "appendix_a").glob("*.csv"))
    assert paths
    for path in paths:
        other = two_workers / "results" / "appendix_a" / path.name
        assert path.read_bytes() == other.read_bytes(), path.name


def test_a_non_monotone_curve_fails_its_claim(smoke_tables):
    _, tables = smoke_tables
    curve = tables["curve"].copy()
    finite = np.flatnonzero(np.isfinite(curve["beta"]))
    curve.loc[finite[1], "beta"] = curve.loc[finite[0], "beta"] + 1.0
    (monotone, *_) = appendix_a.claims({**tables, "curve": curve})
    assert not monotone.passed


def test_a_distribution_beating_boltzmann_fails_the_theorem_claim(smoke_tables):
    _, tables = smoke_tables
    results = tables["results"].assign(max_entropy_gap=0.1)
    *_, theorem = appendix_a.claims({**tables, "results": results})
    assert not theorem.passed and "0.1" in theorem.evidence


def test_missing_table_is_a_failed_claim_not_a_crash(smoke_tables):
    _, tables = smoke_tables
    claims = appendix_a.claims({"results": tables["results"]})
    assert not claims[0].passed and "KeyError" in claims[0].evidence


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("choice_sets.0.count=-3", "choice_sets[0].count"),
        ("choice_sets.1.kind=maze", "choice_sets[1].kind"),
        ("+choice_sets.0.size=3", "choice_sets[0].size"),
        ("choice_sets.0.low=2.0", "choice_sets[0].high"),
        ("choice_sets=[]", "choice_sets"),
        ("choice_sets.1.name=random_4", "choice_sets"),
        ("maxent_check.method=newton", "maxent_check.method"),
        ("+epsilon_grid.cout=3", "epsilon_grid.cout"),
        ("tolerances.kl=-1", "tolerances.kl"),
        ("choice_sets.2.detour=-1", "choice_sets[2].detour"),
        ("~choice_sets.2.reward_count", "choice_sets[2].reward_count"),
        ("n_jobs=0", "n_jobs"),
        ("maxent_check.low=0.96", "maxent_check.high"),
    ],
)
def test_bad_configs_name_the_key(override, key, tmp_path):
    cfg = compose_config("appendix_a", [SMOKE, f"paths.outputs={tmp_path}", override])
    with pytest.raises(ConfigError) as raised:
        appendix_a.validate(cfg)
    assert str(raised.value).startswith(f"{key}: ")
    assert "allowed: " in str(raised.value)


# --- real command lines ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def command_line_run(tmp_path_factory):
    """One command-line run with two workers and no BLAS limit in its environment, shared by
    the tests that read its outputs (a test that changes them works on a copy)."""
    outputs = tmp_path_factory.mktemp("cli") / "outputs"
    result = run_python_module("pipelines.appendix_a", SMOKE, "n_jobs=2",
                               f"paths.outputs={outputs}", unset=BLAS_THREADS)
    return outputs, result


@pytest.mark.slow
def test_command_line_run_writes_every_output(command_line_run):
    outputs, result = command_line_run
    assert result.returncode == 0, result.stderr
    assert (outputs / "figures" / "appendix_a.png").stat().st_size > 0
    assert (outputs / "figures" / "appendix_a.pdf").stat().st_size > 0
    (run_dir,) = (outputs / "runs" / "appendix_a").iterdir()
    assert (run_dir / ".hydra" / "config.yaml").exists()
    pd.testing.assert_frame_equal(read_csv(run_dir / "results.csv"),
                                  read_csv(outputs / "results" / "appendix_a" / "results.csv"))
    description = json.loads((outputs / "results" / "appendix_a" / "pipeline.json").read_text())
    assert description["module"] == "pipelines.appendix_a"
    claims = read_csv(outputs / "report" / "claims.csv")
    assert claims["figure"].tolist() == ["appendix_a"] * 4 and claims["passed"].all()
    page = (outputs / "report" / "index.html").read_text()
    assert 'src="../figures/appendix_a.png"' in page and "4 of 4 claims passed" in page


@pytest.mark.slow
def test_verify_passes_then_fails_after_tampering(command_line_run, tmp_path):
    shared, result = command_line_run
    assert result.returncode == 0, result.stderr
    outputs = tmp_path / "outputs"
    shutil.copytree(shared, outputs)
    verified = run_python_module("pipelines.verify", "--outputs", str(outputs))
    assert verified.returncode == 0, verified.stdout + verified.stderr
    assert verified.stdout.count("PASS") == 4

    results_path = outputs / "results" / "appendix_a" / "results.csv"
    write_csv_atomic(read_csv(results_path).assign(max_kl=1.0), results_path)
    tampered = run_python_module("pipelines.verify", "--outputs", str(outputs))
    assert tampered.returncode == 1
    assert tampered.stdout.count("FAIL") == 1 and "Theorem A.1" in tampered.stdout
    claims = read_csv(outputs / "report" / "claims.csv")
    assert claims["passed"].tolist().count(False) == 1

    from pipelines import verify

    failing = claims.loc[~claims["passed"], ["figure", "claim"]].iloc[0]
    known = f"{failing['figure']}: {failing['claim'][:20]}"
    assert verify.main(["--outputs", str(outputs), "--known-failure", known]) == 0
    assert verify.main(["--outputs", str(outputs), "--known-failure", "appendix_a: no such"]) == 1


@pytest.mark.slow
@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("choice_sets.0.count=-3", "error: choice_sets[0].count: got -3; allowed: an integer >= 2"),
        ("choice_sets.1.kind=maze",
         "error: choice_sets[1].kind: got 'maze'; "
         "allowed: one of random, lattice_paths, gridworld"),
    ],
)
def test_bad_config_on_the_command_line(override, message, tmp_path):
    outputs = tmp_path / "outputs"
    outputs.mkdir()
    result = run_python_module("pipelines.appendix_a", SMOKE, override, f"paths.outputs={outputs}")
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [message]
    assert files_under(outputs) == [] and list(outputs.iterdir()) == []


def test_verify_without_results_fails(tmp_path):
    from pipelines import verify

    assert verify.main(["--outputs", str(tmp_path)]) == 1


def test_verify_imports_only_pipeline_modules(tmp_path):
    from pipelines import verify

    folder = tmp_path / "results" / "figZ"
    folder.mkdir(parents=True)
    write_csv_atomic(pd.DataFrame({"x": [1]}), folder / "results.csv")
    (folder / "pipeline.json").write_text(json.dumps({"module": "os", "figure": "figZ",
                                                      "tables": ["results"]}))
    (folder / "provenance.json").write_text("{}\n")  # a complete set, but of no pipeline
    (claim,) = verify.verify(tmp_path)
    assert not claim.passed and "allowed: pipelines.<name>" in claim.evidence
    assert verify.main(["--outputs", str(tmp_path)]) == 1


@pytest.mark.slow
def test_bad_config_removes_the_folders_the_run_created(tmp_path):
    outputs = tmp_path / "new" / "outputs"
    result = run_python_module("pipelines.appendix_a", "choice_sets.0.count=0",
                               f"paths.outputs={outputs}")
    assert result.returncode == 2
    assert result.stderr.startswith("error: choice_sets[0].count: got 0;")
    assert list(tmp_path.iterdir()) == []
