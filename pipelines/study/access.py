"""Who may use a study server: a token per participant link, and one for the experimenter.

The tokens live in ``<study folder>/access.json`` (mode 0600: only the account that runs the
study reads it): ``{"format": "rrc.study-access", "version": 1, "experimenter": <token>,
"participants": {<participant>: <token>}}``. A token is 32 random bytes
(``secrets.token_urlsafe``), compared in constant time. A participant's link is
``/session/<participant>?token=<token>``; the page sends the token with every request
(``Authorization: Bearer <token>``), and a participant's token opens that participant's session
alone. The experimenter's token lists the participants and makes new links
(``POST /api/links``); ``python -m pipelines.study links n=<count>`` makes them from the shell.
"""

from __future__ import annotations

import contextlib
import fcntl
import hmac
import json
import os
import secrets
import threading
from pathlib import Path

from pipelines.study.config import PARTICIPANT_RULE, valid_participant
from pipelines.study.learner import StudyFileError, file_kind, read_bytes, session_folders
from rrc.io import atomic_path

ACCESS_FILE = "access.json"
ACCESS_FORMAT = "rrc.study-access"
MAX_LINKS = 1000
"""Links made in one request (``n``)."""


def link(participant: str, token: str, base: str = "") -> str:
    """The participant's link: ``<base>/session/<participant>?token=<token>``."""
    return f"{base}/session/{participant}?token={token}"


class Access:
    """The tokens of a study folder (``access.json``), read again whenever the file changes
    (``links`` run from the shell while the server runs)."""

    def __init__(self, study_dir: Path):
        self.path = Path(study_dir) / ACCESS_FILE
        self._lock = threading.Lock()
        self._stamp: tuple | None = None
        self._data = {"experimenter": "", "participants": {}}

    def _read(self) -> dict:
        kind = file_kind(self.path)
        if kind or not self.path.exists():
            if kind:
                raise StudyFileError(f"{self.path}: {kind}; allowed: the {ACCESS_FILE} "
                                     "pipelines.study writes (or nothing: it is created)")
            return {"experimenter": "", "participants": {}}
        stat = self.path.stat()
        stamp = (stat.st_mtime_ns, stat.st_size, stat.st_ino)
        if stamp == self._stamp:
            return self._data
        what = f"the {ACCESS_FILE} pipelines.study writes"
        try:
            data = json.loads(read_bytes(self.path, what))
        except (ValueError, RecursionError):
            data = None
        if not (isinstance(data, dict) and data.get("format") == ACCESS_FORMAT
                and isinstance(data.get("experimenter"), str)
                and isinstance(data.get("participants"), dict)
                and all(valid_participant(key) and isinstance(value, str)
                        for key, value in data["participants"].items())):
            raise StudyFileError(f"{self.path}: not the study's tokens; allowed: {what} (remove "
                                 "it to make new ones: every link given out then stops working)")
        self._stamp, self._data = stamp, data
        return data

    @contextlib.contextmanager
    def _changing(self):
        """The tokens, to change under a lock (of this process and of others), then written."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self._lock, open(self.path.with_name(f".{ACCESS_FILE}.lock"), "a") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            data = {"format": ACCESS_FORMAT, "version": 1, **self._read()}
            data["participants"] = dict(data["participants"])
            before = json.dumps(data, sort_keys=True)
            yield data
            if json.dumps(data, sort_keys=True) != before:
                with atomic_path(self.path) as temporary:
                    descriptor = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
                    with os.fdopen(descriptor, "w") as handle:
                        handle.write(json.dumps(data, indent=1) + "\n")
                        handle.flush()
                        os.fsync(handle.fileno())
                self._stamp = None

    def experimenter(self) -> str:
        """The experimenter's token (made, and written, the first time)."""
        with self._changing() as data:
            if not data["experimenter"]:
                data["experimenter"] = secrets.token_urlsafe(32)
            return data["experimenter"]

    def links(self, participants: list[str] = (), n: int = 0) -> dict[str, str]:
        """``{participant: token}`` for ``participants`` (one keeps the token it has) and ``n``
        new participants (``p1``, ``p2``, ...: the first ids without a token or a session)."""
        for participant in participants:
            if not valid_participant(participant):
                raise ValueError(f"participants: got {str(participant)[:70]!r}; allowed: "
                                 f"{PARTICIPANT_RULE}")
        if not isinstance(n, int) or isinstance(n, bool) or not 0 <= n <= MAX_LINKS:
            raise ValueError(f"n: got {str(n)[:20]!r}; allowed: an integer 0..{MAX_LINKS}")
        with self._changing() as data:
            tokens = data["participants"]
            taken = set(tokens) | {folder.name for folder in session_folders(self.path.parent)}
            chosen = list(dict.fromkeys(participants))
            number = 0
            while len(chosen) < len(dict.fromkeys(participants)) + n:
                number += 1
                if f"p{number}" not in taken and f"p{number}" not in chosen:
                    chosen.append(f"p{number}")
            for participant in chosen:
                tokens.setdefault(participant, secrets.token_urlsafe(32))
            return {participant: tokens[participant] for participant in chosen}

    def participants(self) -> list[str]:
        """The participants given a link, sorted."""
        return sorted(self._read()["participants"])

    def is_experimenter(self, token: str | None) -> bool:
        expected = self._read()["experimenter"]
        return bool(token and expected) and hmac.compare_digest(token.encode(), expected.encode())

    def is_participant(self, participant: str, token: str | None) -> bool:
        expected = self._read()["participants"].get(participant, "")
        return bool(token and expected) and hmac.compare_digest(token.encode(), expected.encode())
