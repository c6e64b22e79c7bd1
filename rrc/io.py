"""Atomic file writes: a reader sees the old file or the complete new one, never a partial file.

Every result, cache entry and figure of the project is written through :func:`atomic_path`, so
an interrupted run leaves no truncated file behind for a rerun to trust.
"""

from __future__ import annotations

import contextlib
import os
import uuid
from collections.abc import Iterator
from pathlib import Path


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success rename it onto ``path``.

    The temporary name is unique per writer (process id and a random suffix), so concurrent
    writers never share one; on an exception the temporary file is removed and ``path`` is left
    as it was.

    Examples
    --------
    >>> with atomic_path("results.csv") as temporary:  # doctest: +SKIP
    ...     frame.to_csv(temporary)
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f".{path.name}.{os.getpid()}-{uuid.uuid4().hex[:12]}.tmp")
    try:
        yield temporary
        os.replace(temporary, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            temporary.unlink()
