"""Atomic file writes: a reader sees the old file or the complete new one, never a partial file.

Every result, cache entry and figure of the project is written through :func:`atomic_path`, so
an interrupted run leaves no truncated file behind for a rerun to trust. :func:`refused_write`
and :func:`unwritable` say in a few words why the file system refuses a write (read-only, no
permission, full, a file where a folder should be).
"""

from __future__ import annotations

import contextlib
import errno
import os
import uuid
from collections.abc import Iterator
from pathlib import Path

_REFUSALS = {
    errno.EROFS: "read-only file system",
    errno.EACCES: "permission denied",
    errno.EPERM: "permission denied",
    errno.ENOSPC: "no space left on the device (disk full)",
    errno.EDQUOT: "disk quota exceeded",
    errno.ENOTDIR: "a file stands where a folder should be",
}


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
    except OSError as error:
        if error.errno is None or error.filename not in (None, str(temporary), temporary):
            raise
        # the file that could not be written, not its temporary name
        raise OSError(error.errno, error.strerror, str(path)) from error
    finally:
        with contextlib.suppress(FileNotFoundError):
            temporary.unlink()


def refused_write(error: OSError) -> str:
    """``"<path>: <what is wrong>"`` when ``error`` is a write the file system refused
    (read-only, no permission, disk full or over quota, a file where a folder should be); ""
    for any other error.

    Examples
    --------
    >>> import errno
    >>> refused_write(OSError(errno.ENOSPC, "No space left on device", "out/results.csv"))
    'out/results.csv: no space left on the device (disk full)'
    >>> refused_write(FileNotFoundError(errno.ENOENT, "No such file", "in.csv"))
    ''
    """
    problem = _REFUSALS.get(error.errno)
    if problem is None:
        return ""
    return f"{error.filename}: {problem}" if error.filename else problem


def unwritable(path: str | os.PathLike) -> str:
    """Why a folder could not be created and written at ``path``; "" when it can.

    Looks at the deepest part of ``path`` that exists: a file there, a read-only file system or
    a folder this process may not write is the reason.

    Examples
    --------
    >>> import tempfile
    >>> unwritable(tempfile.gettempdir() + "/a/new/folder")
    ''
    """
    existing = Path(path).absolute()
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        return f"{existing} is a file, not a folder"
    if os.statvfs(existing).f_flag & os.ST_RDONLY:
        return f"{existing} is on a read-only file system"
    if not os.access(existing, os.W_OK | os.X_OK):
        return f"{existing}: permission denied"
    return ""
