"""Files every run writes: atomically, floats exactly, and one line when a write is refused.

A reader never sees a partial file: every writer goes through a temporary file and a rename
(:func:`rrc.io.atomic_path`). Floats are written with 17 significant digits and read back
exactly, so a table read from its CSV is the table that was written. A write the file system
refuses (read-only, no permission, a full disk, a folder where a file should be) ends a command
with one line and exit code 2 (:func:`refused_writes_exit`).
"""

from __future__ import annotations

import contextlib
import errno
import os
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

from pipelines.framework.lazymodule import lazy
from rrc.io import atomic_path, refused_write

pd = lazy("pandas")

FLOAT_FORMAT = "%.17g"


def write_csv_atomic(frame: pd.DataFrame, path: str | os.PathLike) -> Path:
    """Write ``frame`` to ``path`` through a temporary file and a rename, floats round-tripping.

    A reader never sees a partial file: either the old file or the complete new one.
    """
    path = Path(path)
    with atomic_path(path) as temporary:
        frame.to_csv(temporary, index=False, float_format=FLOAT_FORMAT)
    return path


def write_text_atomic(text: str, path: str | os.PathLike) -> Path:
    """Write ``text`` to ``path`` through a temporary file and a rename."""
    path = Path(path)
    with atomic_path(path) as temporary:
        temporary.write_text(text, encoding="utf-8")
    return path


def read_csv(path: str | os.PathLike) -> pd.DataFrame:
    """Read a CSV written by :func:`write_csv_atomic`, floats exactly as written."""
    # pandas >= 3 parses floats exactly by default (and deprecates the option); older ones need it.
    round_trip = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    return pd.read_csv(path, **round_trip)



WRITABLE = "an outputs folder (paths.outputs, hydra.run.dir) that can be written, with free space"


def write_refusal(error: OSError) -> str:
    """``"<path>: <what is wrong>"`` for a write the file system refused
    (:func:`rrc.io.refused_write`) or one onto a folder standing where a file should be
    (EISDIR; EEXIST and ENOTEMPTY of a rename onto a folder); "" for any other error."""
    if error.errno in (errno.EISDIR, errno.EEXIST, errno.ENOTEMPTY) and error.filename:
        return f"{error.filename}: a folder stands where a file should be"
    return refused_write(error)


@contextlib.contextmanager
def refused_writes_exit(cleanup: Callable[[], None] | None = None) -> Iterator[None]:
    """End the process with one line and exit code 2 when the file system refuses a write.

    ``error: <path>: <what is wrong>; allowed: ...`` for a read-only file system, a missing
    permission, a full disk, a file where a folder should be or a folder where a file should
    be (:func:`write_refusal`);
    ``cleanup`` runs first (the run removes its half-written run folder). Any other error
    passes through.
    """
    try:
        yield
    except OSError as error:
        problem = write_refusal(error)
        if not problem:
            raise
        if cleanup is not None:
            cleanup()
        print(f"error: {problem}; allowed: {WRITABLE}", file=sys.stderr, flush=True)
        raise SystemExit(2) from None

