"""Atomic file writes: a reader sees the old file or the complete new one, never a partial file.

Every result, cache entry and figure of the project is written through :func:`atomic_path`, so
an interrupted run leaves no truncated file behind for a rerun to trust. :func:`refused_write`
and :func:`unwritable` say in a few words why the file system refuses a write (read-only, no
permission, full, a file where a folder should be), and :func:`not_a_regular_file` why a file
is not to be read back (not a regular file, or too large).

Feedback sessions (a user study's answers) are JSON Lines files of versioned records:
:func:`write_feedback` appends and flushes them, :func:`read_feedback` reads and validates them.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import numbers
import os
import stat
import uuid
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from rrc._checks import is_integer
from rrc.answers import model_from_json, model_to_json
from rrc.feedback import Feedback
from rrc.kinds import check_kind_model, known_kinds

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


def not_a_regular_file(path: str | os.PathLike, max_bytes: int, what: str = "a file") -> str:
    """Why ``path`` is not to be read (not a regular file, or larger than ``max_bytes``); ""
    when it is. ``what`` names the file in the size's reason ("an entry", "a pool file").

    A cache or a saved result is read only from a regular file of a bounded size: a FIFO blocks
    an open for ever, a symbolic link may point anywhere (``/dev/zero`` has no end), and a huge
    file in a small file's place is not what was written there. The status is the path's own
    (``lstat``: a link is not followed).

    Raises
    ------
    FileNotFoundError
        When there is nothing at ``path``.

    Examples
    --------
    >>> import os, tempfile
    >>> folder = tempfile.mkdtemp()
    >>> not_a_regular_file(folder, 2**30)
    'a directory, not a regular file'
    >>> path = os.path.join(folder, "entry.csv")
    >>> with open(path, "w") as handle:
    ...     _ = handle.write("8 bytes.")
    >>> not_a_regular_file(path, 2**30), not_a_regular_file(path, 4, "an entry")
    ('', '8 bytes, more than the 4 an entry may have')
    """
    status = os.lstat(path)
    if stat.S_ISLNK(status.st_mode):
        return "a symbolic link, not a regular file (this code writes none)"
    if not stat.S_ISREG(status.st_mode):
        kind = ("a directory" if stat.S_ISDIR(status.st_mode) else
                "a FIFO" if stat.S_ISFIFO(status.st_mode) else
                "a device" if stat.S_ISCHR(status.st_mode) or stat.S_ISBLK(status.st_mode)
                else "a socket" if stat.S_ISSOCK(status.st_mode) else "a special file")
        return f"{kind}, not a regular file"
    if status.st_size > max_bytes:
        return f"{status.st_size} bytes, more than the {max_bytes} {what} may have"
    return ""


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
    problem = None if error.errno is None else _REFUSALS.get(error.errno)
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


# --- feedback sessions as JSON Lines ----------------------------------------------------------

FEEDBACK_FORMAT = "rrc.feedback"
"""The ``format`` member of every feedback record."""
FEEDBACK_VERSION = 2
"""The version of the record schema that :func:`write_feedback` writes; :func:`read_feedback`
reads it and version 1 (the same members without ``model``: every answer one pick)."""
RECORD_KEYS = ("format", "version", "kind", "choice_features", "answer", "beta", "labels",
               "source", "shown", "model", "grounding", "score", "timestamp",
               "response_seconds", "config_hash", "metadata")
"""The members of a version-2 record, every one present (``null`` where a member allows it);
version 1 has all but ``model``."""
_VERSIONS = (1, 2)


class FeedbackFileError(ValueError):
    """A bad feedback record: ``"<path>:<line>: <key>: got <value>; allowed: <what>"``."""


def _now() -> str:
    return datetime.now(UTC).isoformat()


@dataclass(frozen=True, eq=False)
class FeedbackRecord:
    """One line of a feedback file: an answered :class:`rrc.feedback.Feedback` and what was
    recorded with it.

    Attributes
    ----------
    feedback : Feedback
        Answered (``answer`` set): its kind, ``choice_features[choice, feature]`` (the shown
        choices' features), answer, beta, labels, source and shown rows.
    grounding : dict
        How the choices ground in the world: ``grounding["description"]`` (a sentence) and any
        other JSON members (the cells each choice's trajectory visits, say).
    score : float or None
        The query's score by the learner's scorer when it was chosen.
    timestamp : str
        When the answer arrived, ISO 8601 (UTC by default).
    response_seconds : float or None
        The time from showing the query to the answer, >= 0.
    config_hash : str or None
        A digest of the configuration the session ran with.
    metadata : dict
        Anything else (JSON): who answered, the participant, the query's number...
    """

    feedback: Feedback
    grounding: dict = field(default_factory=lambda: {"description": ""})
    score: float | None = None
    timestamp: str = field(default_factory=_now)
    response_seconds: float | None = None
    config_hash: str | None = None
    metadata: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """The JSON object of the record's line; a ValueError (one line, naming the member)
        for what :func:`read_feedback` would refuse (an unanswered feedback, say)."""
        feedback = self.feedback
        record = {
            "format": FEEDBACK_FORMAT, "version": FEEDBACK_VERSION, "kind": feedback.kind,
            "choice_features": feedback.choice_features.tolist(), "answer": feedback.answer,
            "beta": _beta_out(feedback.beta),
            "labels": None if feedback.labels is None else list(feedback.labels),
            "source": feedback.source,
            "shown": None if feedback.shown is None else [int(i) for i in feedback.shown],
            "model": model_to_json(feedback.model),
            "grounding": self.grounding, "score": self.score, "timestamp": self.timestamp,
            "response_seconds": self.response_seconds, "config_hash": self.config_hash,
            "metadata": self.metadata,
        }
        try:
            _record_from_json(record)
        except _Bad as bad:
            raise ValueError(str(bad)) from None
        return record


def _beta_out(beta: float) -> float | str:
    """JSON has no infinity: beta = +inf (the constraint) is written as the string "inf"."""
    return beta if math.isfinite(beta) else ("inf" if beta > 0 else "-inf")


class _Bad(Exception):
    """A record's member and what is wrong with it (the reader adds the path and line)."""

    def __init__(self, key: str, got: Any, allowed: str):
        super().__init__(f"{key}: got {_brief(got)}; allowed: {allowed}")


def _brief(value: Any) -> str:
    try:
        text = json.dumps(value)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _index(value: Any) -> bool:
    return is_integer(value)


def _optional_number(record: Mapping, key: str, least: float | None = None) -> float | None:
    value = record[key]
    if value is None:
        return None
    if not _real(value) or not math.isfinite(value) or least is not None and value < least:
        bound = "" if least is None else f" >= {least:g}"
        raise _Bad(key, value, f"a finite number{bound}, or null")
    return float(value)


def _beta_in(value: Any) -> float:
    if value in ("inf", "-inf"):
        return float(value)
    if not _real(value) or not math.isfinite(value):
        raise _Bad("beta", value, 'a finite number, or "inf" / "-inf" (the constraint limits)')
    return float(value)


def _check_envelope(record: Any) -> None:
    if not isinstance(record, dict):
        raise _Bad("record", record, "a JSON object")
    if record.get("format") != FEEDBACK_FORMAT:
        raise _Bad("format", record.get("format"), f"{FEEDBACK_FORMAT!r}")
    if not _index(record.get("version")) or record["version"] not in _VERSIONS:
        raise _Bad("version", record.get("version"),
                   f"{' or '.join(map(str, _VERSIONS))} (the versions this rrc reads)")
    keys = RECORD_KEYS if record["version"] == 2 else tuple(k for k in RECORD_KEYS
                                                              if k != "model")
    for key in keys:
        if key not in record:
            raise _Bad(key, "nothing", "the member must be present (null where it allows it)")
    unknown = sorted(set(record) - set(keys))
    if unknown:
        raise _Bad(unknown[0], record[unknown[0]], f"only the members {', '.join(keys)}")


def _model_of(record: dict):
    try:
        return model_from_json(record.get("model", {"name": "choice"}))
    except ValueError as error:
        raise _Bad("model", record.get("model"), str(error).split("allowed: ", 1)[-1]) from None


def _check_choices(record: dict) -> None:
    if record["kind"] not in known_kinds():
        raise _Bad("kind", record["kind"], f"one of {', '.join(known_kinds())} (a kind of your "
                   "own is known once rrc.register_kind has run, as in the process that wrote it)")
    features = record["choice_features"]
    if not (isinstance(features, list) and features and all(
            isinstance(row, list) and row and len(row) == len(features[0])
            and all(_real(x) and math.isfinite(x) for x in row) for row in features)):
        raise _Bad("choice_features", features, "a non-empty list of equally long lists of "
                   "finite numbers (choice, feature)")
    try:
        model = _model_of(record)
        n_answers = model.n_answers(len(features))
        check_kind_model(record["kind"], model, len(features))
    except ValueError as error:
        raise _Bad("model", record.get("model"), str(error)) from None
    if not _index(record["answer"]) or not 0 <= record["answer"] < n_answers:
        raise _Bad("answer", record["answer"], f"an answer index 0..{n_answers - 1}")
    labels, shown, source = record["labels"], record["shown"], record["source"]
    if labels is not None and not (isinstance(labels, list) and len(labels) == len(features)
                                   and all(isinstance(label, str) for label in labels)):
        raise _Bad("labels", labels, f"null, or {len(features)} strings (one per choice)")
    if shown is not None and not (isinstance(shown, list)
                                  and all(_index(i) and i >= 0 for i in shown)):
        raise _Bad("shown", shown, "null, or a list of integers >= 0")
    if source is not None and not (_index(source) or isinstance(source, str)):
        raise _Bad("source", source, "null, an integer or a string")


def _check_context(record: dict) -> None:
    grounding = record["grounding"]
    if not isinstance(grounding, dict) or not isinstance(grounding.get("description"), str):
        raise _Bad("grounding", grounding, 'a JSON object with a "description" string')
    if not isinstance(record["metadata"], dict):
        raise _Bad("metadata", record["metadata"], "a JSON object")
    if record["config_hash"] is not None and not isinstance(record["config_hash"], str):
        raise _Bad("config_hash", record["config_hash"], "a string, or null")
    try:
        datetime.fromisoformat(record["timestamp"])
    except (TypeError, ValueError):
        raise _Bad("timestamp", record["timestamp"], "an ISO 8601 date and time") from None


def _record_from_json(record: Any) -> FeedbackRecord:
    """The :class:`FeedbackRecord` of one decoded line, or :class:`_Bad` naming the member."""
    _check_envelope(record)
    _check_choices(record)
    _check_context(record)
    return FeedbackRecord(
        feedback=Feedback(
            record["kind"], record["choice_features"], answer=record["answer"],
            beta=_beta_in(record["beta"]),
            labels=None if record["labels"] is None else tuple(record["labels"]),
            source=record["source"],
            shown=None if record["shown"] is None else tuple(record["shown"]),
            model=_model_of(record),
        ),
        grounding=record["grounding"],
        score=_optional_number(record, "score"),
        timestamp=record["timestamp"],
        response_seconds=_optional_number(record, "response_seconds", least=0.0),
        config_hash=record["config_hash"],
        metadata=record["metadata"],
    )


def write_feedback(path: str | os.PathLike,
                   records: FeedbackRecord | Feedback | Iterable[FeedbackRecord | Feedback]
                   ) -> None:
    """Append answered feedback to the JSON Lines file ``path``, one record a line.

    Each record is checked first (as :func:`read_feedback` checks it) and the lines are
    written in one call, then flushed to the disk (``fsync``) before this returns: once it
    has returned, a killed process has lost none of them. A bare :class:`Feedback` is written
    as ``FeedbackRecord(feedback)`` (the time now, nothing else recorded).

    Parameters
    ----------
    path : path
        Created, with its folder, when missing.
    records : FeedbackRecord, Feedback, or an iterable of them

    Raises
    ------
    ValueError
        One line naming the member (``"answer: got null; allowed: an answer index 0..1"``);
        nothing is written then.

    Examples
    --------
    >>> import tempfile
    >>> import numpy as np
    >>> from rrc import Feedback
    >>> from rrc.io import FeedbackRecord, read_feedback, write_feedback
    >>> path = f"{tempfile.mkdtemp()}/feedback.jsonl"
    >>> answered = Feedback("comparison", np.eye(2), answer=1, beta=5.0)
    >>> write_feedback(path, FeedbackRecord(answered, score=0.3, metadata={"participant": "p1"}))
    >>> [(record.feedback.answer, record.score) for record in read_feedback(path)]
    [(1, 0.3)]
    """
    if isinstance(records, FeedbackRecord | Feedback):
        records = [records]
    lines = []
    for record in records:
        record = record if isinstance(record, FeedbackRecord) else FeedbackRecord(record)
        lines.append(json.dumps(record.to_json(), allow_nan=False, separators=(",", ":")))
    if not lines:
        return
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = ("\n".join(lines) + "\n").encode("utf-8")
    descriptor = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        written = 0
        while written < len(data):  # a regular file takes it in one write; loop on a short one
            written += os.write(descriptor, data[written:])
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def read_feedback(path: str | os.PathLike) -> list[FeedbackRecord]:
    """The records of the JSON Lines file ``path`` (:func:`write_feedback`), each validated.

    A record (schema ``rrc.feedback``, version 2; version 1 lacks ``model``) is a JSON object
    with the members of
    :data:`RECORD_KEYS`: ``format``, ``version``, ``kind`` (one of
    :data:`rrc.feedback.KINDS`), ``choice_features`` (choice, feature), ``answer`` (a choice
    index), ``beta`` (a number, or ``"inf"``), ``labels``, ``source``, ``shown``,
    ``grounding`` (an object with a ``description`` string), ``score``, ``timestamp`` (ISO
    8601), ``response_seconds``, ``config_hash`` and ``metadata`` (an object).

    Raises
    ------
    FeedbackFileError
        For the first bad line, in one line: ``"<path>:<line>: <member>: got <value>;
        allowed: <what>"`` (a line that is not JSON, one cut short without its end of line,
        a missing or unknown member, a value out of range, another version).
    FileNotFoundError
        When there is no such file.
    """
    path = Path(path)
    data = path.read_bytes()
    records = []
    lines = data.split(b"\n")
    for number, line in enumerate(lines, 1):
        if number == len(lines) and not line:
            break  # the end of the last line
        try:
            if number == len(lines):
                raise _Bad("record", line.decode("utf-8", "replace"),
                           "a complete line (this one has no end of line: its writer stopped "
                           "while writing it)")
            try:
                decoded = json.loads(line)
            except (UnicodeDecodeError, ValueError):
                raise _Bad("record", line.decode("utf-8", "replace"), "one JSON object per "
                           "line") from None
            records.append(_record_from_json(decoded))
        except _Bad as bad:
            raise FeedbackFileError(f"{path}:{number}: {bad}") from None
        except ValueError as error:  # what Feedback itself refuses (beyond the schema)
            reason = str(error).splitlines()[0]
            raise FeedbackFileError(f"{path}:{number}: record: {reason}") from None
    return records
