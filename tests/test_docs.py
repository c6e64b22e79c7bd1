"""The documentation site's code runs: every snippet file and every Python block of its pages.

- Each file of ``docs/snippets/`` runs in a fresh interpreter, as a module rather than as
  ``__main__`` (so a pipeline module shown there defines its Hydra entry without starting it).
- The Python blocks of each page run in order in one namespace, as a reader would type them.
- A block that includes code (``--8<-- "path"`` or ``"path:section"``, pymdownx.snippets) is
  run through its file instead: that file must be one a test runs (``docs/snippets/`` here,
  ``examples/`` in tests/test_examples.py), and the section must exist in it.

``make docs`` (``mkdocs build --strict``) checks the rest: links, references, the navigation.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
SNIPPETS = sorted((DOCS / "snippets").glob("*.py"))
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))
PAGES = sorted(path for path in DOCS.rglob("*.md") if DOCS / "snippets" not in path.parents)
# Pages kept as they are, whose Python blocks are outlines of an interface (``...`` bodies),
# not examples to run.
OUTLINES = {DOCS / "ARCHITECTURE.md"}
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)
INCLUDE = re.compile(r'^--8<-- "([^":]+)(?::([\w-]+))?"$')
PUBLIC_FACADES = {"rrc.envs", "rrc.envs.gridworld", "rrc.envs.arm"}  # re-exports only, no page
# These start the pipelines' imports (Hydra, pandas, pydantic, matplotlib): seconds each.
SLOW = {"my_figure.py", "my_figure_check.py"}


def blocks(page: Path) -> list[str]:
    return BLOCK.findall(page.read_text(encoding="utf-8"))


def includes(block: str) -> list[tuple[str, str | None]] | None:
    """The ``(path, section)`` a block includes, or None for a block of code written inline."""
    lines = [line.strip() for line in block.strip().splitlines()]
    found = [INCLUDE.match(line) for line in lines]
    if not any(found):
        return None
    assert all(found), f"a block mixes includes and inline code:\n{block}"
    return [(match.group(1), match.group(2)) for match in found]


INLINE = [page for page in PAGES if page not in OUTLINES
          and any(includes(block) is None for block in blocks(page))]
INCLUDED = sorted({(page.relative_to(DOCS).as_posix(), path, section)
                   for page in PAGES for block in blocks(page)
                   for path, section in (includes(block) or [])})


def test_the_site_has_its_examples():
    assert {"add_a_feedback_kind.py", "add_a_scorer.py", "add_an_environment.py",
            "my_figure.py", "my_figure_check.py"} <= {path.name for path in SNIPPETS}
    assert INLINE and INCLUDED


@pytest.mark.parametrize("path", [
    pytest.param(path, id=path.name, marks=[pytest.mark.slow] if path.name in SLOW else [])
    for path in SNIPPETS
])
def test_every_snippet_file_runs(path):
    code = "import runpy, sys; runpy.run_path(sys.argv[1], run_name='docs_snippet')"
    result = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                            text=True, cwd=ROOT, timeout=300,
                            env={**os.environ, "MPLBACKEND": "Agg"})
    assert result.returncode == 0, f"{path.name} failed:\n{result.stderr}"


@pytest.mark.parametrize("page", INLINE, ids=[page.relative_to(DOCS).as_posix() for page in INLINE])
def test_every_python_block_of_a_page_runs(page, monkeypatch):
    monkeypatch.chdir(ROOT)
    namespace: dict = {"__name__": "docs_page"}
    for index, block in enumerate(blocks(page)):
        if includes(block) is None:
            exec(compile(block, f"{page.relative_to(DOCS)} block {index}", "exec"), namespace)


@pytest.mark.parametrize(("page", "path", "section"), INCLUDED,
                         ids=[f"{page}:{path}:{section}" for page, path, section in INCLUDED])
def test_every_included_block_is_code_a_test_runs(page, path, section):
    source = ROOT / path
    # the YAML of docs/snippets/conf/ is what my_figure_check.py composes
    run = SNIPPETS + EXAMPLES + sorted((DOCS / "snippets" / "conf").rglob("*.yaml"))
    assert source in run, f"{page} includes {path}, which no test runs"
    if section is not None:
        text = source.read_text(encoding="utf-8")
        assert f"--8<-- [start:{section}]" in text and f"--8<-- [end:{section}]" in text


def test_every_public_module_has_a_reference_page():
    modules = {path.relative_to(ROOT).with_suffix("").as_posix().replace("/", ".")
               .removesuffix(".__init__") for path in (ROOT / "rrc").rglob("*.py")
               if not any(part.startswith("_") and part != "__init__.py"
                          for part in path.relative_to(ROOT).parts)}
    pages = {path.stem: path.read_text(encoding="utf-8")
             for path in (DOCS / "reference").glob("*.md")}
    assert set(pages) == modules - PUBLIC_FACADES
    for name, text in pages.items():
        assert text.startswith(f"::: {name}\n"), f"docs/reference/{name}.md"


def test_the_report_shows_every_committed_figure():
    report = (DOCS / "report-claims.md").read_text(encoding="utf-8")
    for figure in sorted((DOCS / "figures").glob("*.png")):
        assert f"](figures/{figure.name})" in report, f"{figure.name}: run `make gallery`"


# The guide (concepts, tutorial, how-tos) shows, in code a test runs, every kind beyond Table 1
# and what the library does besides Table 1's kinds. A name counts when it is in a Python block
# of a guide page, or in the file such a block includes (run by the tests above).
GUIDE = [DOCS / "concepts.md", DOCS / "tutorial.md", *sorted((DOCS / "howto").glob("*.md"))]
BEYOND_TABLE_1_TOPICS = {
    "custom likelihoods": ["register_model", "register_kind", "log_probabilities"],
    "candidate generators": ["SampledCandidates", "FixedCandidates", "OptimizedCandidates"],
    "batches": ["QueryBatch", "best_queries", "batch_information_gain"],
    "the feedback file": ["write_feedback", "read_feedback", "FEEDBACK_VERSION", '"version"'],
}


def guide_code() -> str:
    code = []
    for page in GUIDE:
        for block in blocks(page):
            included = includes(block)
            code.append(block if included is None else "\n".join(
                (ROOT / path).read_text(encoding="utf-8") for path, _ in included))
    return "\n".join(code)


def test_the_guide_runs_every_kind_beyond_table_1():
    import rrc

    code = guide_code()
    beyond = [kind for kind in rrc.KINDS if kind not in rrc.kinds.TABLE_1]
    missing = [kind for kind in beyond
               if f'"{kind}"' not in code
               and f".{rrc.kinds.kind_spec(kind).constructor}(" not in code]
    assert not missing, f"no guide page runs code of the kinds {missing}"


@pytest.mark.parametrize("topic", sorted(BEYOND_TABLE_1_TOPICS))
def test_the_guide_runs_each_topic(topic):
    code = guide_code()
    missing = [name for name in BEYOND_TABLE_1_TOPICS[topic] if name not in code]
    assert not missing, f"{topic}: no guide page runs {missing}"


def test_every_guide_page_is_in_the_navigation():
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    for page in GUIDE:
        assert f": {page.relative_to(DOCS).as_posix()}\n" in nav, page.name
