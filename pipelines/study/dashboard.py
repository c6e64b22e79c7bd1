"""The experimenter's side of a study server: a dashboard page and its data, and the export.

Routes (each ``/api/experimenter/...`` request needs the experimenter's token, as
``Authorization: Bearer <token>``; the page ``/experimenter`` takes it from its link,
``/experimenter?token=<token>``, as a participant's page does):

- ``GET /experimenter``: the dashboard (``static/experimenter.html``, its script and style);
- ``GET /api/experimenter/overview``: every participant with a link or a session: progress
  (the queries' places filled), completion (the debrief reached), the flags (``incomplete``:
  started, not finished; ``failed_attention``: an attention check answered wrongly or
  skipped), the records by status (answered, attention, practice, undone; skipped and can't
  tell from ``events.jsonl``), the kinds answered, the learned reward (the posterior mean) and
  the learning curve; and the curves across participants (mean entropy, and mean regret where
  a true reward is known) per number of answers;
- ``GET /api/experimenter/export``: one zip archive of the study (:func:`export_archive`).

An attention check is a record of status "attention" whose ``metadata.attention`` is
``{"expected": choice, "passed": bool}``, or a skip of one (its event's ``attention``): the
dashboard counts them and flags a session with one that did not pass. An answer taken back
(status "undone") counts for nothing but its own number.
"""

from __future__ import annotations

import io
import json
import math
import zipfile
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
from fastapi import FastAPI
from fastapi.responses import FileResponse, Response

from pipelines.study.config import design
from pipelines.study.learner import (
    EVENTS_FILE,
    FEEDBACK_FILE,
    SESSION_FILE,
    SKIPS,
    STATUSES,
    Learner,
    record_status,
)
from pipelines.study.session import Sessions

STATIC = Path(__file__).resolve().parent / "static"
PAGE_HEADERS = {"Cache-Control": "no-store", "Referrer-Policy": "no-referrer"}


def _finite(value: float) -> float | None:
    """JSON has no nan: a measure that is not known is null."""
    return None if value is None or not math.isfinite(value) else float(value)


def attention(records, events=()) -> tuple[int, int]:
    """``(asked, failed)``: the attention checks (records of status "attention", and skip
    events of one), and those not passed (an undone check counts for neither)."""
    asked = failed = 0
    checks = [record.metadata.get("attention") for record in records
              if record.metadata and record_status(record) == "attention"]
    checks += [event.get("attention") for event in events if event.get("event") in SKIPS]
    for check in checks:
        if check is None:
            continue
        passed = check.get("passed") if isinstance(check, dict) else check
        asked += 1
        failed += passed is not True
    return asked, failed


def participant_summary(learner: Learner, sessions: Sessions, participant: str,
                        linked: bool) -> dict:
    """One participant's row of the overview (a session not started: its link alone)."""
    n_queries = learner.config.n_queries
    row = {"participant": participant, "linked": linked, "started": False, "answered": 0,
           "n_queries": n_queries, "done": False, "completed": False, "phase": None,
           "incomplete": False, "failed_attention": False, "attention_checks": 0,
           "statuses": {}, "kinds": {}, "last_answer": None, "learned_reward": None,
           "curve": []}
    if participant not in sessions.existing():
        return row
    session = sessions.get(participant)
    with session.lock:
        records, curve, belief = list(session.records), list(session.curve), session.belief
        events, phase, done = list(session.events), session.phase, session.done
    asked, failed = attention(records, events)
    statuses = {status: 0 for status in (*STATUSES, *SKIPS)}
    kinds: dict[str, int] = {}
    for record in records:
        statuses[record_status(record)] += 1
        if record_status(record) == "answered":
            kinds[record.feedback.kind] = kinds.get(record.feedback.kind, 0) + 1
    for event in events:
        if event.get("event") in SKIPS:
            statuses[event["event"]] += 1
    completed = phase == "debrief"
    row.update(started=True, answered=statuses["answered"] + statuses["attention"]
               + statuses["skip"] + statuses["cant_tell"], done=done, completed=completed,
               phase=phase, incomplete=not completed, statuses=statuses,
               failed_attention=failed > 0, attention_checks=asked, kinds=kinds,
               last_answer=records[-1].timestamp if records else None,
               learned_reward=np.round(belief.mean(), 6).tolist(),
               curve=[{"answered": i, "entropy": _finite(point["entropy"]),
                       "regret": _finite(point["regret"])} for i, point in enumerate(curve)])
    return row


def across(rows: list[dict]) -> list[dict]:
    """Per number of answers: how many sessions reached it, their mean entropy and regret."""
    points = []
    longest = max((len(row["curve"]) for row in rows), default=0)
    for answered in range(longest):
        reached = [row["curve"][answered] for row in rows if len(row["curve"]) > answered]
        mean = {}
        for measure in ("entropy", "regret"):
            values = [point[measure] for point in reached if point[measure] is not None]
            mean[measure] = float(np.mean(values)) if values else None
        points.append({"answered": answered, "sessions": len(reached), **mean})
    return points


def overview(learner: Learner, sessions: Sessions, access) -> dict:
    """The JSON of ``GET /api/experimenter/overview``."""
    linked = set(access.participants())
    everyone = sorted(linked | set(sessions.existing()))
    rows = [participant_summary(learner, sessions, participant, participant in linked)
            for participant in everyone]
    config = learner.config
    return {
        "study": {"env": config.env.target, "kinds": list(config.kinds),
                  "n_queries": config.n_queries, "config_hash": learner.hash,
                  "answered_by": sessions.answered_by, "known_reward": learner.known_reward,
                  "features": list(getattr(learner.world, "feature_names",
                                           [f"w{i}" for i in range(learner.rewards.shape[1])]))},
        "participants": rows, "across": across(rows),
        "counts": {"linked": len(linked), "started": sum(row["started"] for row in rows),
                   "done": sum(row["done"] for row in rows),
                   "incomplete": sum(row["incomplete"] for row in rows),
                   "failed_attention": sum(row["failed_attention"] for row in rows)},
    }


def export_archive(learner: Learner, sessions: Sessions, access) -> bytes:
    """The study as one zip archive:

    - ``design.json``: the design (the config without where and for whom it runs), its hash;
    - ``participants.csv``: a row per participant of the overview (flags, kinds, progress);
    - ``sessions.csv``: a row per participant and answer, as ``pipelines.study_aggregate``
      writes it (``pipelines.study.tables.COLUMNS``), from the live sessions' beliefs (which a
      replay of the files gives again, exactly: tests/test_study.py);
    - ``feedback.jsonl``: every record of every session, one per line, in participant order;
    - ``sessions/<participant>/session.json``, ``feedback.jsonl`` and ``events.jsonl``: each
      session's files as they are on the disk (``pipelines.replay`` reads such a folder).
    """
    import pandas as pd

    from pipelines.study.tables import session_table

    summary = overview(learner, sessions, access)
    study_dir = sessions.study_dir
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("design.json", json.dumps({
            "format": "rrc.study-design", "config_hash": learner.hash,
            "exported": datetime.now(UTC).isoformat(), "design": design(learner.config)},
            indent=1) + "\n")
        columns = ["participant", "linked", "started", "answered", "n_queries", "done",
                   "completed", "phase", "incomplete", "failed_attention", "attention_checks",
                   "statuses", "kinds", "last_answer", "learned_reward"]
        table = pd.DataFrame([{**row, "kinds": json.dumps(row["kinds"], sort_keys=True),
                               "statuses": json.dumps(row["statuses"], sort_keys=True),
                               "learned_reward": json.dumps(row["learned_reward"])}
                              for row in summary["participants"]], columns=columns)
        archive.writestr("participants.csv", table.to_csv(index=False))
        tables, lines = [], []
        for participant in sessions.existing():
            session = sessions.get(participant)
            with session.lock:  # the files as of one answer, not half of the next
                folder = study_dir / participant
                files = {name: (folder / name).read_bytes() for name in
                         (SESSION_FILE, FEEDBACK_FILE, EVENTS_FILE) if (folder / name).exists()}
                records, curve = list(session.records), list(session.curve)
            answers = [record for record in records if record_status(record) == "answered"]
            for name, data in files.items():
                archive.writestr(f"sessions/{participant}/{name}", data)
            lines.append(files.get(FEEDBACK_FILE, b""))
            tables.append(session_table(participant, answers, curve, learner.hash))
        archive.writestr("feedback.jsonl", b"".join(lines))
        if tables:
            archive.writestr("sessions.csv", pd.concat(tables, ignore_index=True).to_csv(
                index=False))
    return buffer.getvalue()


def add_routes(app: FastAPI, learner: Learner, sessions: Sessions, access) -> None:
    """The experimenter's routes on ``app`` (the server's Guard checks their token)."""

    @app.get("/experimenter", include_in_schema=False)
    def dashboard_page() -> FileResponse:
        return FileResponse(STATIC / "experimenter.html", headers=PAGE_HEADERS)

    @app.get("/api/experimenter/overview")
    def dashboard_overview() -> dict:
        return overview(learner, sessions, access)

    @app.get("/api/experimenter/export")
    def dashboard_export() -> Response:
        stamp = datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
        return Response(export_archive(learner, sessions, access),
                        media_type="application/zip", headers={
                            "Content-Disposition": f'attachment; filename="study-{learner.hash}'
                                                   f'-{stamp}.zip"', "Cache-Control": "no-store"})
