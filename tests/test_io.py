"""rrc.io: atomic_path replaces the target whole or not at all; feedback files of the former
model names read."""

from __future__ import annotations

import pytest

from rrc.io import atomic_path


def test_success_replaces_the_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "deep" / "table.csv"
    with atomic_path(target) as temporary:
        assert temporary.parent == target.parent and temporary != target
        temporary.write_text("new")
    assert target.read_text() == "new"
    assert sorted(p.name for p in target.parent.iterdir()) == ["table.csv"]


def test_a_failing_writer_keeps_the_old_file(tmp_path):
    target = tmp_path / "table.csv"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(target) as temporary:
        temporary.write_text("partial")
        raise RuntimeError("interrupted")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table.csv"]


def test_concurrent_writers_get_distinct_temporaries(tmp_path):
    target = tmp_path / "table.csv"
    with atomic_path(target) as first, atomic_path(target) as second:
        assert first != second
        first.write_text("a")
        second.write_text("b")
    assert target.read_text() == "a"  # the outer writer finishes last


def test_files_written_with_the_former_model_names_read_as_the_kinds_models(tmp_path):
    """weak_comparison's model was written "indifferent", set_valued's "grouped"."""
    import json

    import numpy as np

    from rrc import Feedback, answers
    from rrc.io import read_feedback, write_feedback

    shown = np.array([[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]])
    written = [Feedback("weak_comparison", shown[:2], answer=2, beta=2.0,
                        model=answers.WeakComparison(0.25)),
               Feedback("set_valued", shown, answer=1, beta=3.0,
                        model=answers.SetValued([[0], [1, 2]]))]
    path = tmp_path / "feedback.jsonl"
    write_feedback(path, written)
    records = [json.loads(line) for line in path.read_text().splitlines()]
    assert [record["model"]["name"] for record in records] == ["weak_comparison", "set_valued"]
    for record, former in zip(records, ("indifferent", "grouped"), strict=True):
        record["model"]["name"] = former
    old = tmp_path / "old.jsonl"
    old.write_text("".join(json.dumps(record) + "\n" for record in records))
    for read, original in zip(read_feedback(old), written, strict=True):
        assert read.feedback.kind == original.kind and read.feedback.model == original.model
        assert type(read.feedback.model) is type(original.model)
        assert read.feedback.answer == original.answer
        rewards = np.array([[1.0, 0.0], [0.0, 1.0], [0.6, 0.8]])
        assert np.allclose(read.feedback.log_likelihood(rewards),
                           original.log_likelihood(rewards))
    assert answers.Indifferent is answers.WeakComparison
    assert answers.Grouped is answers.SetValued
