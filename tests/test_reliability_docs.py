"""docs/RELIABILITY.md stays in step with the tests: every test it names exists."""

from __future__ import annotations

import re

from conftest import REPO_ROOT

TABLE = (REPO_ROOT / "docs" / "RELIABILITY.md").read_text(encoding="utf-8")


def test_every_test_the_reliability_table_names_exists():
    named = re.findall(r"`(test_\w+\.py)::(test_\w+)", TABLE)
    assert len(named) > 30
    missing = [f"{file}::{test}" for file, test in named
               if not re.search(rf"^def {test}\(", (REPO_ROOT / "tests" / file).read_text(),
                                re.MULTILINE)]
    assert not missing, f"docs/RELIABILITY.md names tests that do not exist: {missing}"


def test_every_reliability_test_file_is_in_the_table():
    files = sorted(path.name for path in (REPO_ROOT / "tests").glob("test_reliability_*.py"))
    unnamed = [name for name in files if name != "test_reliability_docs.py" and name not in TABLE]
    assert not unnamed, f"docs/RELIABILITY.md does not mention {unnamed}"
