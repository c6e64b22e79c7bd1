"""``python -m pipelines.study_aggregate <study folder>``: every session of a study, one table.

Replays each participant's session folder (``<study folder>/<participant>/``, as
:mod:`pipelines.replay` does) and merges them into ``<study folder>/sessions.csv``: a row per
participant and answer (row ``answered = 0``: the prior), columns
:data:`pipelines.study.tables.COLUMNS`. The sessions must be of one study (one config hash);
a bad file or a mixed folder is one line ``error: ...``, exit 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

from pipelines.framework import write_csv_atomic
from pipelines.study.learner import (
    SESSION_FILE,
    StudyFileError,
    build_learner,
    file_kind,
    read_session,
    refused_as_study_error,
    session_folders,
    warn_dropped,
)
from pipelines.study.tables import replayed


def aggregate(study_dir: str | Path) -> pd.DataFrame:
    """The merged table of every session in ``study_dir``; also written as sessions.csv."""
    study_dir = Path(study_dir)
    if not study_dir.is_dir():
        raise StudyFileError(f"{study_dir}: {file_kind(study_dir) or 'missing'}; allowed: a "
                             "study folder of pipelines.study")
    folders = session_folders(study_dir)
    if not folders:
        raise StudyFileError(f"{study_dir}: no session folder (*/{SESSION_FILE}); allowed: a "
                             "study folder of pipelines.study")
    target = study_dir / "sessions.csv"
    if file_kind(target) or target.is_symlink() and not target.exists():
        raise StudyFileError(f"{target}: {file_kind(target) or 'a broken link'}; allowed: a "
                             "regular file (or nothing: it is written)")
    sessions = [read_session(folder) for folder in folders]
    for session in sessions:
        warn_dropped(session)
    hashes = sorted({session.config_hash for session in sessions})
    if len(hashes) > 1:
        raise StudyFileError(f"{study_dir}: sessions of {len(hashes)} configs ({', '.join(hashes)}"
                             "); allowed: the sessions of one study (one config hash)")
    learner = build_learner(sessions[0].config)
    table = pd.concat([replayed(learner, session)[1] for session in sessions],
                      ignore_index=True)
    with refused_as_study_error():
        write_csv_atomic(table, target)
    return table


def main(arguments: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m pipelines.study_aggregate",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("study", help="a study folder (one folder per participant)")
    study_dir = parser.parse_args(arguments).study
    try:
        table = aggregate(study_dir)
    except StudyFileError as error:
        print(f"error: {error}", file=sys.stderr, flush=True)
        raise SystemExit(2) from None
    answers = table[table["answered"] > 0]
    for participant, rows in answers.groupby("participant"):
        print(f"{participant}: {len(rows)} answers ({', '.join(sorted(set(rows['kind'])))})")
    print(f"written: {Path(study_dir) / 'sessions.csv'} ({len(table)} rows)")


if __name__ == "__main__":
    main()
