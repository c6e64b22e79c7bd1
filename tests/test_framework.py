"""The pipeline framework: seeded parallel tasks, resume, atomic writes, validation, claims."""

from __future__ import annotations

import os
import uuid
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
import pandas as pd
import pytest
from conftest import files_under
from hypothesis import given, settings
from hypothesis import strategies as st
from omegaconf import OmegaConf
from pydantic import AfterValidator, Field

from pipelines import report
from pipelines.framework import (
    Base,
    Claim,
    ConfigError,
    Schema,
    at_most,
    cache,
    check,
    distinct,
    ordered,
    read_csv,
    run_tasks,
    runner,
    task_hash,
    write_csv_atomic,
)
from pipelines.framework.outputs import collect_claims, merge_claims, publish
from pipelines.framework.registry import report_order
from pipelines.plots.style import COLORS, mean_and_band, new_figure, save_figure
from pipelines.report import render_report

FIGURE = "framework_test"


def config(outputs: Path, **overrides) -> OmegaConf:
    values = {"seed": 7, "n_jobs": 1, "progress": False, "paths": {"outputs": str(outputs)},
              "size": 4}
    return OmegaConf.create({**values, **overrides})


def record_call(folder: str, index: int) -> None:
    """A file per call: counts calls across processes without shared memory."""
    Path(folder, f"{index}-{uuid.uuid4().hex}").touch()


def calls(folder: Path) -> list[int]:
    return sorted(int(path.name.split("-")[0]) for path in folder.iterdir())


def noisy_task(task: dict, rng: np.random.Generator, context: dict) -> pd.DataFrame:
    """Random floats (to test exact round trips) and a call record; raises on request."""
    record_call(context["calls"], task["index"])
    if task["index"] in context.get("fail_on", ()):
        raise RuntimeError(f"task {task['index']} interrupted")
    return pd.DataFrame({"draw": rng.normal(size=context["rows"]) * 10.0 ** task["index"],
                         "row": np.arange(context["rows"])})


def make_tasks(n: int) -> list[dict]:
    return [{"index": i, "label": f"task-{i}", "weights": [i, i + 1]} for i in range(n)]


@pytest.fixture
def call_dir(tmp_path):
    folder = tmp_path / "calls"
    folder.mkdir()
    return folder


# --- run_tasks ---------------------------------------------------------------------------------

def test_each_task_gets_its_own_spawned_stream(tmp_path, call_dir):
    cfg = config(tmp_path / "out")
    table = run_tasks(noisy_task, make_tasks(3), cfg=cfg, context={"calls": str(call_dir),
                                                                  "rows": 5})
    children = np.random.SeedSequence(7).spawn(3)
    for i, child in enumerate(children):
        expected = np.random.default_rng(child).normal(size=5) * 10.0 ** i
        # exact equality: the cache CSV must round-trip every float
        np.testing.assert_array_equal(table.loc[table["index"] == i, "draw"], expected)


def test_results_do_not_depend_on_n_jobs(tmp_path, call_dir):
    context = {"calls": str(call_dir), "rows": 3}
    serial = run_tasks(noisy_task, make_tasks(6), cfg=config(tmp_path / "a"), context=context)
    parallel = run_tasks(noisy_task, make_tasks(6), cfg=config(tmp_path / "b", n_jobs=2),
                         context=context)
    pd.testing.assert_frame_equal(serial, parallel)
    assert list(serial["index"].drop_duplicates()) == list(range(6))


def appending_task(task: dict, rng: np.random.Generator, context: dict) -> pd.DataFrame:
    """Changes its context (which no task should): the next task must not see the change."""
    context["seen"].append(task["index"])
    return pd.DataFrame({"seen": [len(context["seen"])], "pid": [os.getpid()]})


def test_workers_give_each_task_its_own_copy_of_the_context_and_remove_its_file(
        tmp_path, monkeypatch):
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))  # where the context's file goes
    table = run_tasks(appending_task, make_tasks(8), cfg=config(tmp_path / "out", n_jobs=2),
                      context={"seen": [], "rows": np.arange(10 ** 6)})
    assert table["pid"].nunique() >= 1 and os.getpid() not in set(table["pid"])
    assert (table["seen"] == 1).all()  # as a context sent with each task: a fresh copy
    assert not [path for path in tmp_path.iterdir() if path.name.startswith("rrc-task-context")]


def test_scalar_task_items_become_columns_and_never_overwrite(tmp_path, call_dir):
    table = run_tasks(noisy_task, [{"index": 0, "row": "kept from the frame", "label": "x",
                                    "weights": [1, 2]}],
                      cfg=config(tmp_path), context={"calls": str(call_dir), "rows": 2})
    assert list(table["label"]) == ["x", "x"]
    assert list(table["row"]) == [0, 1]
    assert "weights" not in table.columns


def test_interrupted_run_is_finished_by_a_rerun_without_recomputing(tmp_path, call_dir):
    tasks = make_tasks(6)
    cfg = config(tmp_path / "out")
    with pytest.raises(RuntimeError, match="task 3 interrupted"):
        run_tasks(noisy_task, tasks, cfg=cfg,
                  context={"calls": str(call_dir), "rows": 2, "fail_on": {3}})
    assert calls(call_dir) == [0, 1, 2, 3]
    for path in call_dir.iterdir():
        path.unlink()

    resumed = run_tasks(noisy_task, tasks, cfg=cfg, context={"calls": str(call_dir), "rows": 2})
    assert calls(call_dir) == [3, 4, 5]

    clean_calls = call_dir.parent / "clean_calls"
    clean_calls.mkdir()
    clean = run_tasks(noisy_task, tasks, cfg=config(tmp_path / "clean"),
                      context={"calls": str(clean_calls), "rows": 2})
    pd.testing.assert_frame_equal(resumed, clean)


def test_parallel_rerun_after_interruption_keeps_finished_tasks(tmp_path, call_dir):
    tasks = make_tasks(5)
    cfg = config(tmp_path / "out", n_jobs=2)
    with pytest.raises(RuntimeError):
        run_tasks(noisy_task, tasks, cfg=cfg,
                  context={"calls": str(call_dir), "rows": 2, "fail_on": {0}})
    finished = set(calls(call_dir)) - {0}
    for path in call_dir.iterdir():
        path.unlink()
    run_tasks(noisy_task, tasks, cfg=cfg, context={"calls": str(call_dir), "rows": 2})
    assert set(calls(call_dir)) == set(range(5)) - finished
    assert 0 in calls(call_dir)


def test_cache_ignores_n_jobs_but_not_the_config(tmp_path, call_dir):
    context = {"calls": str(call_dir), "rows": 2}
    run_tasks(noisy_task, make_tasks(3), cfg=config(tmp_path), context=context)
    run_tasks(noisy_task, make_tasks(3), cfg=config(tmp_path, n_jobs=2, progress=True),
              context=context)
    assert calls(call_dir) == [0, 1, 2]
    run_tasks(noisy_task, make_tasks(3), cfg=config(tmp_path, size=5), context=context)
    assert calls(call_dir) == [0, 0, 1, 1, 2, 2]


def test_a_library_change_invalidates_the_cache(tmp_path, call_dir, monkeypatch):
    context = {"calls": str(call_dir), "rows": 1}
    run_tasks(noisy_task, make_tasks(2), cfg=config(tmp_path), context=context)
    assert len(cache.library_digest()) == 16
    monkeypatch.setattr(cache, "library_digest", lambda: "edited-library")
    run_tasks(noisy_task, make_tasks(2), cfg=config(tmp_path), context=context)
    assert calls(call_dir) == [0, 0, 1, 1]


def _figure_package(root: Path) -> dict[str, Path]:
    """A package ``pkg``: a figure ``pkg.fig`` whose task imports a sibling (inside the
    function), a relative module, a shared module (through the sibling) and the framework."""
    files = {
        "pkg/__init__.py": "",
        "pkg/shared.py": "SCALE = 2\n",
        "pkg/framework/__init__.py": "RUNNER = 1\n",
        "pkg/fig/__init__.py": ("from pkg.framework import RUNNER\n"
                                "from .other import OFFSET\n\n\n"
                                "def task(x):\n"
                                "    from pkg.fig import helper\n"
                                "    return helper.scaled(x) + OFFSET + RUNNER\n"),
        "pkg/fig/other.py": "OFFSET = 1\n",
        "pkg/fig/helper.py": ("from pkg import shared\n\n\n"
                              "def scaled(x):\n    return shared.SCALE * x\n"),
        "pkg/unused.py": "",
    }
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    return {name: root / name for name in files}


def test_pipeline_sources_follow_the_task_modules_imports_but_the_unkeyed(tmp_path):
    files = _figure_package(tmp_path)
    found = cache.pipeline_sources(files["pkg/fig/__init__.py"], "pkg.fig", tmp_path, "pkg",
                                   unkeyed=("pkg.framework",))
    assert found == sorted(files[name].resolve() for name in (
        "pkg/__init__.py", "pkg/fig/__init__.py", "pkg/fig/helper.py", "pkg/fig/other.py",
        "pkg/shared.py"))


def test_editing_a_module_the_task_imports_invalidates_its_key(tmp_path, monkeypatch):
    import importlib
    import sys

    files = _figure_package(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    for name in [name for name in sys.modules if name == "pkg" or name.startswith("pkg.")]:
        monkeypatch.delitem(sys.modules, name)
    task = importlib.import_module("pkg.fig").task
    assert task(1) == 4

    def key():
        return cache.function_name(task)

    before = key()
    files["pkg/unused.py"].write_text("X = 1\n")        # imported by nothing: the same key
    assert key() == before
    files["pkg/shared.py"].write_text("SCALE = 3\n")    # reached through the helper
    edited = key()
    assert edited != before
    files["pkg/fig/helper.py"].write_text(files["pkg/fig/helper.py"].read_text() + "# note\n")
    assert key() not in (before, edited)
    for name in [name for name in sys.modules if name == "pkg" or name.startswith("pkg.")]:
        del sys.modules[name]


def test_a_figures_helper_modules_are_in_its_tasks_key():
    import inspect

    import pipelines
    from pipelines import linear_domain
    from pipelines.fig4 import tasks as fig4_tasks

    root = Path(pipelines.__file__).resolve().parent.parent

    def sources(fn):
        return {path.relative_to(root).as_posix() for path in cache.pipeline_sources(
            Path(inspect.getsourcefile(fn)).resolve(), fn.__module__, root)}

    linear = sources(linear_domain.learn)
    assert {"pipelines/linear_domain/inquire_learner.py", "pipelines/linear_domain/domain.py",
            "pipelines/linear_domain/teachers.py"} <= linear
    assert "pipelines/fig4/methods.py" in sources(fig4_tasks.run_one)
    assert not any(path.startswith(("pipelines/framework/", "pipelines/plots/"))
                   for path in linear | sources(fig4_tasks.run_one))


def test_cache_files_live_under_the_figure(tmp_path, call_dir):
    run_tasks(noisy_task, make_tasks(2), cfg=config(tmp_path), context={"calls": str(call_dir),
                                                                       "rows": 1})
    cached = files_under(tmp_path / "cache" / "tasks" / FIGURE)
    assert len(cached) == 2
    assert all(len(path.stem) == 64 and path.suffix == ".csv" for path in cached)


def test_task_hash_depends_on_task_index_and_config_only():
    base = {"seed": 1, "n_jobs": 1, "paths": {"outputs": "a"}, "size": 3}
    key = task_hash(base, {"x": 1}, 0)
    assert key == task_hash({**base, "n_jobs": 2, "paths": {"outputs": "b"}}, {"x": 1}, 0)
    assert key != task_hash(base, {"x": 2}, 0)
    assert key != task_hash(base, {"x": 1}, 1)
    assert key != task_hash({**base, "seed": 2}, {"x": 1}, 0)


def test_task_list_keys_leave_the_key_and_every_other_key_still_changes_it():
    base = {"seed": 1, "runs": 1, "size": 3, "nested": {"count": 2, "scale": 1.0}}
    listing = ("runs", "nested.count", "absent.key")
    key = task_hash(base, {"x": 1}, 0, "f", listing)
    assert key == task_hash({**base, "runs": 5, "nested": {"count": 9, "scale": 1.0}},
                            {"x": 1}, 0, "f", listing)
    assert key != task_hash(base, {"x": 1}, 0, "f")  # undeclared, runs is part of the key
    assert key != task_hash({**base, "size": 4}, {"x": 1}, 0, "f", listing)
    assert key != task_hash({**base, "nested": {"count": 2, "scale": 2.0}}, {"x": 1}, 0, "f",
                            listing)
    assert key != task_hash(base, {"x": 1}, 1, "f", listing)  # the index: its stream
    assert base["nested"] == {"count": 2, "scale": 1.0}  # the config is not altered


def test_a_figures_task_list_keys_let_a_longer_list_reuse_its_cached_tasks(
        tmp_path, call_dir, monkeypatch):
    import sys

    monkeypatch.setattr(sys.modules[noisy_task.__module__], cache.TASK_LIST_KEYS, ("count",),
                        raising=False)
    context = {"calls": str(call_dir), "rows": 2}
    short = run_tasks(noisy_task, make_tasks(2), cfg=config(tmp_path, count=2), context=context)
    longer = run_tasks(noisy_task, make_tasks(3), cfg=config(tmp_path, count=3), context=context)
    assert calls(call_dir) == [0, 1, 2]  # the first two read back, the third computed
    pd.testing.assert_frame_equal(longer[longer["index"] < 2].reset_index(drop=True), short)
    run_tasks(noisy_task, make_tasks(3), cfg=config(tmp_path, count=3, size=5), context=context)
    assert calls(call_dir) == [0, 0, 1, 1, 2, 2]  # a key that is not declared still misses


def test_task_list_keys_must_be_a_tuple_of_keys(monkeypatch):
    import sys

    monkeypatch.setattr(sys.modules[noisy_task.__module__], cache.TASK_LIST_KEYS, "count",
                        raising=False)
    with pytest.raises(ValueError, match=r"TASK_LIST_KEYS: got 'count'; allowed: a tuple"):
        cache.task_list_keys(noisy_task)


def test_a_failing_task_leaves_no_file(tmp_path, call_dir):
    with pytest.raises(RuntimeError):
        run_tasks(noisy_task, make_tasks(1), cfg=config(tmp_path),
                  context={"calls": str(call_dir), "rows": 1, "fail_on": {0}})
    assert files_under(tmp_path / "cache") == []


def test_atomic_write_keeps_the_old_file_when_writing_fails(tmp_path, monkeypatch):
    path = tmp_path / "table.csv"
    write_csv_atomic(pd.DataFrame({"a": [1.5]}), path)

    def write_half_then_fail(frame, target, **kwargs):
        Path(target).write_text("a\n2.")
        raise OSError("disk full")

    monkeypatch.setattr(pd.DataFrame, "to_csv", write_half_then_fail)
    with pytest.raises(OSError, match="disk full"):
        write_csv_atomic(pd.DataFrame({"a": [2.5]}), path)
    monkeypatch.undo()
    assert files_under(tmp_path) == [path]
    assert read_csv(path)["a"].tolist() == [1.5]


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(allow_nan=False, width=64), min_size=1, max_size=20))
def test_csv_round_trips_every_float(tmp_path_factory, values):
    path = tmp_path_factory.mktemp("roundtrip") / "t.csv"
    write_csv_atomic(pd.DataFrame({"v": values}), path)
    assert read_csv(path)["v"].tolist() == values


def test_progress_bar_only_on_a_terminal(tmp_path, monkeypatch):
    monkeypatch.setattr(runner.sys.stderr, "isatty", lambda: False, raising=False)
    assert not runner._show_progress(config(tmp_path, progress=True))
    monkeypatch.setattr(runner.sys.stderr, "isatty", lambda: True, raising=False)
    assert runner._show_progress(config(tmp_path, progress=True))
    assert not runner._show_progress(config(tmp_path, progress=False))


# --- validation --------------------------------------------------------------------------------

class Grid(Schema):
    kind: Literal["grid"]
    rows: int = Field(ge=2)


class Lattice(Schema):
    kind: Literal["lattice"]
    count: int = Field(ge=1)
    name: str | None = None


class Section(Schema):
    output: str = "out"


class Option(Schema):
    target: Literal["a.b", "a.c"] = Field(alias="_target_")


class Example(Base):
    count: int = Field(ge=5)
    rate: float = Field(ge=1.0, le=2.0)
    betas: list[float] = Field(min_length=1)
    kind: Literal["random", "lattice"]
    sets: list[Annotated[Lattice | Grid, Field(discriminator="kind")]]
    section: Section = Section()
    flag: bool = False
    names: Annotated[list[str], AfterValidator(distinct)] = []
    option: Option | None = None
    limit: int = 10
    low: float = 0.0
    high: float = 1.0

    sizes = at_most(("count", "limit"), ("option.size", "limit"))  # no option.size: skipped
    order = ordered("low", "high", strict=True)


VALID = {
    "seed": 0, "n_jobs": 2, "paths": {"outputs": "out"},
    "count": 6, "rate": 1.5, "betas": [0.0, 1.0], "kind": "random",
    "sets": [{"kind": "lattice", "count": 2}, {"kind": "grid", "rows": 3}],
}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"sets": [{"kind": "lattice", "count": -1}]},
         "sets[0].count: got -1; allowed: an integer >= 1"),
        ({"count": 0.5}, "count: got 0.5; allowed: an integer"),
        ({"count": 3}, "count: got 3; allowed: an integer >= 5"),
        ({"rate": [0.0, 1.0]}, "rate: got [0.0, 1.0]; allowed: a number"),
        ({"betas": []}, "betas: got []; allowed: at least 1 entry"),
        ({"kind": "grid"}, "kind: got 'grid'; allowed: one of random, lattice"),
        ({"sets": [{"kind": "maze"}]}, "sets[0].kind: got 'maze'; allowed: one of lattice, grid"),
        ({"rate": 0.5}, "rate: got 0.5; allowed: a number >= 1"),
        ({"rate": 2.5}, "rate: got 2.5; allowed: a number <= 2"),
        ({"section": {"outputs": "x"}}, "section.outputs: unknown key; allowed: output"),
        ({"sets": [{"kind": "grid"}]}, "sets[0].rows: missing; allowed: a value must be given"),
        ({"betas": "random"}, "betas: got 'random'; allowed: a list"),
        ({"sets": [{"kind": "lattice", "count": 1, "size": 2}]},
         "sets[0].size: unknown key; allowed: kind, count, name"),
        ({"flag": "maybe"}, "flag: got 'maybe'; allowed: true or false"),
        ({"flag": "yes"}, "flag: got 'yes'; allowed: true or false"),
        ({"betas": [1.0, float("nan")]}, "betas[1]: got nan; allowed: a finite number"),
        ({"ground_truth_count": 3}, "ground_truth_count: renamed; allowed: n_ground_truths"),
        ({"section": "out"}, "section: got 'out'; allowed: a mapping"),
        ({"names": ["a", "b", "a"]}, "names: got ['a', 'b', 'a']; allowed: each entry at most"),
        ({"option": {"_target_": "a.d"}}, "option._target_: got 'a.d'; allowed: one of a.b, a.c"),
        ({"option": {"_target_": "a.b", "x": 1}}, "option.x: unknown key; allowed: _target_"),
        ({"limit": 5}, "count: got 6; allowed: at most limit = 5"),
        ({"n_jobs": -2}, "n_jobs: got -2; allowed: one of -1 or an integer >= 1"),
        ({"n_jobs": 0}, "n_jobs: got 0; allowed: one of -1 or an integer >= 1"),
        ({"high": 0.0}, "high: got 0.0; allowed: a number > low (0.0)"),
        ({"sets": [{"kind": "lattice", "count": 1}, {"kind": "grid", "rows": 1.0}]},
         "sets[1].rows: got 1.0; allowed: an integer"),
    ],
)
def test_validation_messages_name_key_problem_and_allowed(change, message):
    cfg = OmegaConf.merge(OmegaConf.create(VALID), change)
    if "sets" in change:  # lists are replaced, not merged
        cfg.sets = change["sets"]
    with pytest.raises(ConfigError) as raised:
        check(cfg, Example)
    text = str(raised.value)
    assert text.startswith(message)
    assert "\n" not in text


def test_a_valid_config_passes_and_comes_back_typed():
    typed = check(OmegaConf.create(VALID), Example)
    assert typed.rate == 1.5 and typed.sets[1].rows == 3 and typed.section.output == "out"
    assert check({"section": {"kind": "grid", "rows": 2}}, Wrapped).section.rows == 2


def test_booleans_are_not_counts():
    with pytest.raises(ConfigError, match="count: got True"):
        check(OmegaConf.merge(OmegaConf.create(VALID), {"count": True}), Example)


@pytest.mark.parametrize(("key", "value"), [("seed", -1), ("n_jobs", 0), ("paths", {"outputs": ""}),
                                           ("progress", "yes")])
def test_base_keys_are_validated(key, value):
    cfg = OmegaConf.merge(OmegaConf.create(VALID), {key: value})
    with pytest.raises(ConfigError, match=f"^{key}"):
        check(cfg, Example)


def test_an_outputs_path_at_or_below_a_file_is_a_config_error(tmp_path):
    (tmp_path / "a_file").write_text("")
    for outputs in (tmp_path / "a_file", tmp_path / "a_file" / "below"):
        cfg = OmegaConf.merge(OmegaConf.create(VALID), {"paths": {"outputs": str(outputs)}})
        with pytest.raises(ConfigError, match="^paths.outputs: .*; allowed: a directory path"):
            check(cfg, Example)


# --- claims and the report ---------------------------------------------------------------------

def test_a_check_that_raises_is_a_failed_claim_with_the_error():
    claim = Claim.check("figX", "holds", lambda: 1 / 0)
    expected = "check raised ZeroDivisionError: division by zero"
    assert claim == Claim("figX", "holds", False, expected)
    assert Claim.check("figX", "holds", lambda: (np.bool_(True), 3)).passed is True


class _BrokenClaims:
    FIGURE = "figX"

    @staticmethod
    def claims(tables):
        raise KeyError("results")


def test_a_claims_function_that_raises_is_reported_not_lost():
    (claim,) = collect_claims(_BrokenClaims, {})
    assert claim.figure == "figX" and not claim.passed and "KeyError" in claim.evidence


def test_merging_claims_replaces_only_the_rows_of_the_figure(tmp_path):
    merge_claims([Claim("a", "one", True, "1"), Claim("b", "two", False, "2")], tmp_path, {"a"})
    merged = merge_claims([Claim("a", "three, with a comma", False, "3")], tmp_path, {"a"})
    assert list(merged.columns) == ["figure", "claim", "passed", "evidence"]
    assert sorted(zip(merged["figure"], merged["claim"], strict=True)) == [
        ("a", "three, with a comma"), ("b", "two")]
    assert read_csv(tmp_path / "report" / "claims.csv")["passed"].tolist() == [False, False]


def test_report_orders_figures_as_the_paper_and_links_images():
    paper = ["appendix_a", "fig2", "fig3", "fig4", "fig4_soft", "fig5", "fig6", "fig6_adaptive",
             "fig6_scenes"]  # the paper's order, Figure 4's soft variant after Figure 4
    names = ["zeta", "fig4_kinds", *reversed(paper), "alpha"]
    assert report_order(names) == [*paper, "alpha", "fig4_kinds", "zeta"]
    claims = pd.DataFrame({"figure": ["fig2", "fig4"], "claim": ["x < y", "z"],
                           "passed": [True, False], "evidence": ["<b>", "e"]})
    page = render_report(["fig4", "appendix_a"], claims)
    assert page.index("appendix_a") < page.index("fig2") < page.index("fig4")
    assert 'src="../figures/fig4.png"' in page
    assert "x &lt; y" in page and "&lt;b&gt;" in page
    assert "1 of 2 claims passed" in page


def test_report_records_the_versions_that_drew_the_figures():
    from importlib import metadata

    import numpy

    versions = report.package_versions()
    assert list(versions) == ["numpy", "scipy", "pandas", "matplotlib", "joblib", "hydra-core"]
    assert versions["numpy"] == numpy.__version__
    assert versions["hydra-core"] == metadata.version("hydra-core")
    assert report.package_versions(["no-such-package-here"]) == {
        "no-such-package-here": "not installed"}
    page = render_report([], pd.DataFrame(columns=["figure", "claim", "passed", "evidence"]))
    assert f"numpy {numpy.__version__}" in page and "hydra-core " in page


def test_the_lock_pins_every_dependency_without_machine_paths():
    from conftest import REPO_ROOT

    lock = (REPO_ROOT / "requirements.lock").read_text()
    pinned = {line.split("==")[0].lower() for line in lock.splitlines() if "==" in line}
    assert {"numpy", "scipy", "pandas", "matplotlib", "joblib", "hydra-core", "omegaconf",
            "pytest", "hydra-submitit-launcher"} <= pinned
    assert "://" not in lock and "file:" not in lock and "/home" not in lock
    assert "-e " not in lock  # the package itself is installed from the tree (--no-deps)


def test_no_temporary_files_remain(tmp_path, call_dir):
    run_tasks(noisy_task, make_tasks(3), cfg=config(tmp_path, n_jobs=2),
              context={"calls": str(call_dir), "rows": 1})
    leftovers = [path for path in files_under(tmp_path) if path.name.endswith(".tmp")]
    assert leftovers == []
    assert os.listdir(tmp_path / "cache" / "tasks")


class _PlotFails:
    FIGURE = "figY"
    __spec__ = None
    __name__ = "fake_pipeline"

    @staticmethod
    def plot(tables):
        raise RuntimeError("no figure today")

    @staticmethod
    def claims(tables):
        return [Claim("figY", "rows exist", len(tables["results"]) > 0, "1 row")]


def test_a_failing_plot_still_saves_results_and_claims(tmp_path):
    tables = {"results": pd.DataFrame({"x": [1.0]})}
    with pytest.raises(RuntimeError, match="no figure today"):
        publish(_PlotFails, tables, tmp_path)
    assert read_csv(tmp_path / "results" / "figY" / "results.csv")["x"].tolist() == [1.0]
    assert read_csv(tmp_path / "report" / "claims.csv")["passed"].tolist() == [True]
    assert (tmp_path / "report" / "index.html").exists()


# --- plotting style (the framework saves every figure through it) ------------------------------

def test_new_figure_mirrors_subplots_shapes():
    fig, ax = new_figure()
    assert len(fig.axes) == 1 and ax is fig.axes[0]
    _, axes = new_figure(2, 3)
    assert axes.shape == (2, 3)
    _, axes = new_figure(1, 1, squeeze=False)
    assert axes.shape == (1, 1)
    with pytest.raises(ValueError, match="nrows, ncols"):
        new_figure(0, 2)


def test_mean_and_band_draws_the_mean_and_a_band_of_one_stderr():
    _, ax = new_figure()
    x, mean, stderr = np.arange(4.0), np.array([1.0, 2.0, 3.0, 4.0]), np.full(4, 0.5)
    mean_and_band(ax, x, mean, stderr, COLORS["both"], "both")
    (line,) = ax.get_lines()
    np.testing.assert_array_equal(line.get_ydata(), mean)
    (band,) = ax.collections
    vertices = band.get_paths()[0].vertices
    assert vertices[:, 1].min() == pytest.approx(0.5) and vertices[:, 1].max() == pytest.approx(4.5)
    with pytest.raises(ValueError, match="equal one-dimensional shapes"):
        mean_and_band(ax, x, mean[:3], stderr, "k")


def test_save_figure_writes_png_and_pdf_only(tmp_path):
    fig, ax = new_figure()
    ax.plot([0, 1], [0, 1])
    written = save_figure(fig, tmp_path / "figures" / "demo")
    assert [path.name for path in written] == ["demo.png", "demo.pdf"]
    assert files_under(tmp_path) == sorted(written)
    assert (tmp_path / "figures" / "demo.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "figures" / "demo.pdf").read_bytes()[:4] == b"%PDF"


def test_save_figure_lays_the_figure_out_once_and_keeps_its_engine(tmp_path, monkeypatch):
    fig, axes = new_figure(1, 2)
    for ax in axes:
        ax.plot([0, 1], [0, 1])
        ax.set_title("a title that takes room")
    engine = fig.get_layout_engine()
    runs = []
    execute = type(engine).execute
    monkeypatch.setattr(type(engine), "execute",
                        lambda self, figure: (runs.append(figure), execute(self, figure))[1])
    save_figure(fig, tmp_path / "demo")
    assert len(runs) == 1  # for the PNG; the PDF keeps its positions
    assert fig.get_layout_engine() is engine
    assert (tmp_path / "demo.pdf").read_bytes()[:4] == b"%PDF"


def test_concurrent_merges_keep_every_figure(tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    def merge(index):
        merge_claims([Claim(f"fig{index}", "holds", True, str(index))], tmp_path, {f"fig{index}"})

    with ThreadPoolExecutor(8) as pool:
        list(pool.map(merge, range(16)))
    merged = read_csv(tmp_path / "report" / "claims.csv")
    assert sorted(merged["figure"]) == sorted(f"fig{index}" for index in range(16))


class Wrapped(Schema):
    section: Lattice | Grid = Field(discriminator="kind")


@given(st.integers(-1000, 1000))
def test_a_lower_bound_accepts_exactly_the_counts(value):
    cfg = {"section": {"kind": "lattice", "count": value}}
    if value >= 1:
        assert check(cfg, Wrapped).section.count == value
    else:
        with pytest.raises(ConfigError, match=rf"^section\.count: got {value}; allowed: "):
            check(cfg, Wrapped)


@given(st.dictionaries(st.text(min_size=1, max_size=5), st.integers(), min_size=1, max_size=6))
def test_task_hash_ignores_key_order(task):
    reordered = dict(reversed(list(task.items())))
    assert task_hash({"seed": 0}, task, 3) == task_hash({"seed": 0}, reordered, 3)


def test_report_of_a_missing_outputs_folder_is_an_error_and_creates_nothing(tmp_path, capsys):
    assert report.main(["--outputs", str(tmp_path / "missing")]) == 2
    assert "error: --outputs: " in capsys.readouterr().err
    assert not (tmp_path / "missing").exists()
