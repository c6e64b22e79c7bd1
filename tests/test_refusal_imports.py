"""A refused command line is refused before pandas, matplotlib, joblib or scipy's solvers load.

Every Hydra pipeline is run as ``python -m pipelines.<name>`` would run it (``runpy``, as
``__main__``), all in one fresh interpreter, once with an unknown key and once with a bad value:
each must exit 2 with one ``error:`` line, and afterwards none of those modules may be in
``sys.modules``; they are needed once a run starts, and importing them costs about a CPU second
at every refusal. ``import rrc`` alone loads none of them either (the library never imports
pandas or matplotlib; scipy's optimizers and filters are imported where they are called).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from conftest import REPO_ROOT

PIPELINES = ("appendix_a", "beta_per_kind", "fig2", "fig3", "fig4", "fig4_kinds", "fig5", "fig6",
             "fig6_adaptive", "fig6_scenes", "flightpref", "linear_domain")
HEAVY = ("pandas", "matplotlib", "joblib", "scipy.optimize", "scipy.ndimage")

# Runs each pipeline's refusal in this interpreter, then prints the exit codes, the first line
# each wrote to stderr, and which of HEAVY were imported.
REFUSE_ALL = """
import contextlib, io, json, runpy, sys
pipelines, arguments, heavy = json.loads(sys.argv[1])
outcomes = []
for name in pipelines:
    for argument in arguments:
        sys.argv = [name, argument]
        stderr = io.StringIO()
        code = None
        with contextlib.redirect_stderr(stderr):
            try:
                runpy.run_module("pipelines." + name, run_name="__main__", alter_sys=True)
            except SystemExit as exit:
                code = exit.code
        outcomes.append([name, argument, code, stderr.getvalue()])
print(json.dumps({"outcomes": outcomes, "loaded": [m for m in heavy if m in sys.modules]}))
"""


def _run(code: str, *arguments: str) -> dict:
    done = subprocess.run([sys.executable, "-c", code, *arguments], cwd=REPO_ROOT,
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


@pytest.fixture(scope="module")
def refusals() -> dict:
    return _run(REFUSE_ALL, json.dumps([PIPELINES, ["nonsense_key=1", "seed=-1"], HEAVY]))


def test_every_pipeline_refuses_an_unknown_key_and_a_bad_value_in_one_line(refusals):
    assert len(refusals["outcomes"]) == 2 * len(PIPELINES)
    for name, argument, code, stderr in refusals["outcomes"]:
        assert code == 2, (name, argument, stderr)
        lines = stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), (name, argument, stderr)
        key = argument.split("=")[0]
        assert key in lines[0], (name, argument, stderr)


def test_a_refusal_imports_no_pandas_matplotlib_joblib_or_scipy_solver(refusals):
    assert refusals["loaded"] == []


def test_importing_rrc_loads_no_heavy_module():
    loaded = _run("import json, sys, rrc; "
                  "print(json.dumps({'loaded': [m for m in sys.argv[1:] if m in sys.modules]}))",
                  *HEAVY)["loaded"]
    assert loaded == []


def test_a_lazy_module_is_imported_at_its_first_attribute(tmp_path, monkeypatch):
    from pipelines.framework import lazy

    (tmp_path / "lazy_probe.py").write_text("VALUE = 3\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "lazy_probe", raising=False)
    probe = lazy("lazy_probe")
    assert "lazy_probe" not in sys.modules
    assert probe.VALUE == 3 and "lazy_probe" in sys.modules
    with pytest.raises(AttributeError):
        probe.MISSING  # noqa: B018
