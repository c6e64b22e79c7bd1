"""Issue 30's comparison in INQUIRE's second domain (D-42): ``python -m
pipelines.linear_domain_inquire_lds`` on its smoke preset, its own outputs beside linear_combo's
comparison, which it leaves untouched; each comparison entry refuses the other's domain."""

from __future__ import annotations

import itertools
import shutil
import struct
import subprocess

import pytest
from conftest import REPO_ROOT, compose_config, run_python_module, smoke_config

from pipelines import linear_domain_inquire, linear_domain_inquire_lds
from pipelines.framework import ConfigError, read_csv, registry
from pipelines.linear_domain import comparison, tasks_of

LDS = linear_domain_inquire_lds.FIGURE
COMBO = linear_domain_inquire.FIGURE
QUIET = ("n_jobs=1", "progress=false")


def _files(folder):
    """``{path: (bytes, mtime_ns)}`` of every file of linear_combo's comparison."""
    paths = [*(folder / "results" / COMBO).iterdir(), *(folder / "figures").glob(f"{COMBO}.*")]
    return {path: (path.read_bytes(), path.stat().st_mtime_ns) for path in paths}


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    """One outputs folder: linear_combo's comparison (one teacher, one query), then the LDS
    comparison at its smoke size; linear_combo's files as they were before the second run."""
    folder = tmp_path_factory.mktemp("comparisons")
    first = run_python_module("pipelines.linear_domain_inquire",
                              "experiment=linear_domain_inquire_smoke", f"paths.outputs={folder}",
                              "teachers=[optimal]", "readings=[pairwise]", "candidate_sets=null",
                              "true_rewards=1", "queries=1", *QUIET)
    assert first.returncode == 0, first.stderr[-2000:]
    before = _files(folder)
    second = run_python_module("pipelines.linear_domain_inquire_lds",
                               "experiment=linear_domain_inquire_lds_smoke",
                               f"paths.outputs={folder}", *QUIET, timeout=300)
    assert second.returncode == 0, second.stderr[-2000:]
    return folder, before


def test_the_lds_run_has_both_learners_x_readings_x_teachers_in_its_domain(outputs):
    folder, _ = outputs
    config = linear_domain_inquire_lds.validate(smoke_config(LDS, folder))
    results = read_csv(folder / "results" / LDS / "results.csv")
    assert list(results.columns)[0] == "domain"
    assert set(results["domain"]) == {"linear_dynamical_system"} == {config.domain}
    rows = comparison.cells(results)
    found = set(rows[["learner", "teacher", "reading"]].itertuples(index=False, name=None))
    assert found == set(itertools.product(comparison.LEARNERS.values(), config.teachers,
                                          config.readings))
    runs = rows.groupby(["learner", "teacher", "reading", "candidates", "reward_index", "run"])
    assert (runs["query"].nunique() == config.queries + 1).all()
    assert results["distance"].between(0, 1).all()


def test_the_figure_file_has_one_panel_per_teacher(outputs):
    folder, _ = outputs
    config = linear_domain_inquire_lds.validate(smoke_config(LDS, folder))
    results = read_csv(folder / "results" / LDS / "results.csv")
    [(name, fig)] = linear_domain_inquire_lds.plot({"results": results}).items()
    assert name == LDS
    assert [ax.get_title() for ax in fig.axes] == [
        f"teacher: {teacher}" for teacher in sorted(config.teachers)]
    png = (folder / "figures" / f"{LDS}.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and (folder / "figures" / f"{LDS}.pdf").is_file()
    width, height = struct.unpack(">II", png[16:24])  # the IHDR chunk
    inches = fig.get_size_inches()
    assert width / height == pytest.approx(inches[0] / inches[1], rel=0.01)  # that figure


def test_the_claims_are_d37s_under_the_lds_figure_and_linear_combo_keeps_its_own(outputs):
    folder, _ = outputs
    claims = read_csv(folder / "report" / "claims.csv")
    mine, theirs = claims[claims["figure"] == LDS], claims[claims["figure"] == COMBO]
    assert len(mine) == len(theirs) == 3
    assert list(mine["claim"]) == list(theirs["claim"])  # D-37's, the same words
    assert mine["evidence"].str.len().gt(0).all()


def test_the_lds_run_leaves_linear_combo_s_comparison_untouched(outputs):
    folder, before = outputs
    assert any(path.name == "results.csv" for path in before)
    assert any(path.suffix == ".png" for path in before)
    assert _files(folder) == before  # the same files, bytes and modification times


@pytest.mark.parametrize(("module", "domain", "other"), [
    (linear_domain_inquire, "linear_dynamical_system", "pipelines.linear_domain_inquire_lds"),
    (linear_domain_inquire_lds, "linear_combo", "pipelines.linear_domain_inquire"),
])
def test_each_comparison_refuses_the_other_domain_in_one_line(tmp_path, module, domain, other):
    with pytest.raises(ConfigError) as error:
        module.validate(smoke_config(module.FIGURE, tmp_path, f"domain={domain}"))
    message = str(error.value)
    assert message.startswith(f"domain: got {domain}; allowed:") and "\n" not in message
    assert other in message
    assert not (tmp_path / "results").exists()


def test_the_lds_figure_is_registered_as_linear_combo_s_comparison_is():
    mine, theirs = registry.figure(LDS), registry.figure(COMBO)
    assert mine.group == theirs.group == ""  # in no make group
    assert mine.known_failures == theirs.known_failures
    assert mine.steps == (f"{LDS} n_jobs={{n_jobs}}",)
    assert comparison.ENTRIES == {"linear_combo": COMBO, "linear_dynamical_system": LDS}


@pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")
def test_make_linear_domain_inquire_draws_both_domains_in_that_order():
    def dry_run(*targets):
        done = subprocess.run(["make", "-n", *targets], cwd=REPO_ROOT, capture_output=True,
                              text=True, check=True, timeout=60)
        return [line for line in done.stdout.splitlines() if "pipelines.run_steps" in line]

    both = f"--figure {COMBO} --figure {LDS}"
    [line] = dry_run("linear_domain_inquire")
    assert line.endswith(both)
    assert dry_run("linear_domain_inquire", "linear_domain_inquire_lds") == [line]  # once each
    [alone] = dry_run("linear_domain_inquire_lds")
    assert alone.endswith(f"--figure {LDS}") and COMBO + " " not in alone


@pytest.mark.parametrize("entry", [linear_domain_inquire, linear_domain_inquire_lds])
def test_the_full_preset_is_the_comparison_with_ten_runs_on_every_reward(entry, tmp_path):
    """``experiment=linear_domain_inquire_full`` (the README's tables) differs from the
    comparison's config in ``runs`` and ``runs_per_other_reward`` alone, in both domains, so
    its tasks hold the default run's tasks as their run 0 (D-41's keys leave the runs out)."""
    name = entry.__name__.rsplit(".", 1)[-1]
    common = [f"paths.outputs={tmp_path}", "n_jobs=1", "progress=false"]
    default = entry.validate(compose_config(name, common))
    full = entry.validate(compose_config(name, ["experiment=linear_domain_inquire_full",
                                                *common]))
    before, after = default.model_dump(), full.model_dump()
    changed = {key for key in before if before[key] != after[key]}
    assert changed == {"runs", "runs_per_other_reward"}
    assert (full.runs, full.runs_per_other_reward, full.true_rewards) == (10, 10, 10)
    def pairs(config):  # (reward, run) pairs: the runs on the first reward, then the others'
        return config.runs + (config.true_rewards - 1) * config.runs_per_other_reward

    def in_default(task):
        return task["run"] < (default.runs if task["reward_index"] == 0
                              else default.runs_per_other_reward)

    tasks, ours = tasks_of(full), tasks_of(default)
    assert len(tasks) * pairs(default) == len(ours) * pairs(full)  # the same cells per pair
    assert [task for task in tasks if in_default(task)] == ours
