"""The study's web server (FastAPI, served by uvicorn on 127.0.0.1).

Routes (``{participant}``: letters, digits, ``_`` and ``-``; every error is JSON
``{"error": "<key>: <what is wrong>; allowed: <what is allowed>"}`` with a 4xx status):

- ``GET /``: the page of the config's participant; ``GET /session/{participant}``: any
  participant's page (``static/index.html``, its script and style under ``/static/``);
- ``GET /api/study``: the study (kinds, number of queries, who answers, the sessions so far);
- ``POST /api/sessions/{participant}/open`` ``{"tab": token or null, "take_over": bool}``:
  the tab's token (409 when another tab holds the session, unless it takes over);
- ``GET /api/sessions/{participant}/state?tab=...``: the query, the world, the robot's plan,
  the posterior, the learning curve;
- ``POST /api/sessions/{participant}/answer`` ``{"tab", "query_id", "choice" | "cells"}``: a
  person's answer, then the new state;
- ``POST /api/sessions/{participant}/simulate`` ``{"tab", "query_id"}``: the simulated human
  answers (a study with ``human`` set), then the new state;
- ``GET /api/sessions/{participant}/posterior``: the belief's rewards and probabilities, exact.

Handlers are plain functions: FastAPI runs them in its thread pool, and each session's lock
keeps its answers in order.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from fastapi import FastAPI, Query, Request
from fastapi import Path as PathParameter
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, RedirectResponse
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ConfigDict, Field

from pipelines.study.config import PARTICIPANT_PATTERN, PARTICIPANT_RULE
from pipelines.study.learner import Learner
from pipelines.study.session import SessionError, Sessions

STATIC = Path(__file__).resolve().parent / "static"
Participant = Annotated[str, PathParameter(pattern=PARTICIPANT_PATTERN)]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)


class OpenRequest(Strict):
    tab: str | None = Field(None, max_length=64)
    take_over: bool = False


class AnswerRequest(Strict):
    tab: str = Field(max_length=64)
    query_id: str = Field(max_length=64)
    choice: int | None = None
    cells: list[int] | None = Field(None, max_length=10_000)


class SimulateRequest(Strict):
    tab: str = Field(max_length=64)
    query_id: str = Field(max_length=64)


MEMBERS = {"open": OpenRequest, "answer": AnswerRequest, "simulate": SimulateRequest}


def _one_line(error: RequestValidationError, route: str) -> str:
    """FastAPI's list of validation errors as the project's one line (the first error)."""
    first = error.errors()[0]
    kind = first.get("type")
    location = [str(part) for part in first.get("loc", ()) if part not in ("body", "query",
                                                                          "path")]
    key = ".".join(location) or "request"
    if kind == "json_invalid":
        return "request: not JSON; allowed: a JSON object"
    if kind == "missing":
        return f"{key}: missing; allowed: a value must be given"
    if kind == "extra_forbidden":
        members = ", ".join(MEMBERS[route].model_fields) if route in MEMBERS else "none"
        return f"{key}: not a member of this request; allowed: {members}"
    allowed = (PARTICIPANT_RULE if key == "participant"
               else str(first.get("msg")).removeprefix("Input should be "))
    return f"{key}: got {str(first.get('input'))[:60]!r}; allowed: {allowed}"


def create_app(learner: Learner, study_dir: Path) -> FastAPI:
    """The study's ASGI application over the sessions of ``study_dir``."""
    app = FastAPI(title="rrc study", docs_url=None, redoc_url=None, openapi_url=None)
    sessions = Sessions(learner, study_dir)
    app.state.sessions = sessions
    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    @app.exception_handler(SessionError)
    def refused(request: Request, error: SessionError) -> JSONResponse:
        return JSONResponse({"error": error.message}, status_code=error.status)

    @app.exception_handler(RequestValidationError)
    def malformed(request: Request, error: RequestValidationError) -> JSONResponse:
        route = request.url.path.rstrip("/").rsplit("/", 1)[-1]
        return JSONResponse({"error": _one_line(error, route)}, status_code=422)

    @app.get("/", include_in_schema=False)
    def home() -> RedirectResponse:
        return RedirectResponse(f"/session/{learner.config.participant}")

    @app.get("/session/{participant}", include_in_schema=False)
    def page(participant: Participant) -> FileResponse:
        return FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-store"})

    @app.get("/api/study")
    def study() -> dict:
        config = learner.config
        return {"kinds": list(config.kinds), "n_queries": config.n_queries,
                "answered_by": sessions.answered_by, "config_hash": learner.hash,
                "participants": sessions.existing(), "env": config.env.target}

    @app.post("/api/sessions/{participant}/open")
    def open_session(participant: Participant, body: OpenRequest) -> dict:
        session = sessions.get(participant)
        tab = session.open(body.tab, body.take_over)
        return {"tab": tab, "state": session.state(tab)}

    @app.get("/api/sessions/{participant}/state")
    def state(participant: Participant, tab: Annotated[str, Query(max_length=64)]) -> dict:
        return sessions.get(participant).state(tab)

    @app.post("/api/sessions/{participant}/answer")
    def answer(participant: Participant, body: AnswerRequest) -> dict:
        return sessions.get(participant).answer(body.tab, body.query_id, body.choice,
                                                body.cells)

    @app.post("/api/sessions/{participant}/simulate")
    def simulate(participant: Participant, body: SimulateRequest) -> dict:
        return sessions.get(participant).simulate(body.tab, body.query_id)

    @app.get("/api/sessions/{participant}/posterior")
    def posterior(participant: Participant) -> dict:
        return sessions.get(participant).posterior()

    return app
