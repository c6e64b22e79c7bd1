"""A session folder replayed into rows: what :mod:`pipelines.replay` and
:mod:`pipelines.study_aggregate` write.

One row per state of the session: row 0 the prior, row k after the k-th answer (its kind,
answer, score, response time and who answered), each with the belief's entropy and the regret
of the robot's plan (nan where no true reward is known).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipelines.study.learner import FEEDBACK_FILE, Learner, SessionFolder

COLUMNS = ("participant", "answered", "kind", "answer", "answer_label", "score",
           "response_seconds", "timestamp", "answered_by", "entropy", "regret", "config_hash")


def replayed(learner: Learner, stored: SessionFolder) -> tuple[list, pd.DataFrame]:
    """The beliefs of the session (prior first) and its table (:data:`COLUMNS`); each record
    checked to be the answer to the query asked (:meth:`Learner.replay`)."""
    beliefs = learner.replay(stored.records, stored.participant, stored.folder / FEEDBACK_FILE,
                             stored.skips, stored.design)
    measures = [learner.measure(belief, stored.true_reward) for belief in beliefs]
    # attention checks, practice, undone answers: not learned from, not rows
    return beliefs, session_table(stored.participant, stored.answers, measures,
                                  stored.config_hash)


def session_table(participant: str, records: list, measures: list[dict],
                  config_hash: str) -> pd.DataFrame:
    """The table (:data:`COLUMNS`) of a session's answers ``records`` (status "answered") and
    the ``measures`` (entropy, regret) of its beliefs, the prior's first (a live session's own
    curve, or a replay's)."""
    rows = []
    for answered, measured in enumerate(measures):
        record = records[answered - 1] if answered else None
        metadata = record.metadata if record else {}
        rows.append({
            "participant": participant, "answered": answered,
            "kind": record.feedback.kind if record else "none",
            "answer": record.feedback.answer if record else -1,
            "answer_label": metadata.get("answer_label", ""),
            "score": record.score if record and record.score is not None else np.nan,
            "response_seconds": (record.response_seconds if record and
                                 record.response_seconds is not None else np.nan),
            "timestamp": record.timestamp if record else "",
            "answered_by": metadata.get("answered_by", ""),
            **measured,
            "config_hash": config_hash,
        })
    return pd.DataFrame(rows, columns=list(COLUMNS))
