"""The study's web server (FastAPI, served by uvicorn on the config's ``host``).

Routes (``{participant}``: letters, digits, ``_`` and ``-``; every error is JSON
``{"error": "<key>: <what is wrong>; allowed: <what is allowed>"}`` with a 4xx status):

- ``GET /``: the page of the config's participant; ``GET /session/{participant}``: any
  participant's page (``static/index.html``, its script and style under ``/static/``); the
  page needs the token of the participant's link (``?token=...``);
- ``GET /api/study``: the study (kinds, number of queries, who answers); with the
  experimenter's token also the participants;
- ``POST /api/links`` ``{"n": count, "participants": [id, ...]}`` (the experimenter's token):
  new participants' links (``/session/<id>?token=<token>``);
- ``POST /api/sessions/{participant}/open`` ``{"tab": token or null, "take_over": bool}``:
  the tab's token (409 when another tab holds the session, unless it takes over); the only
  request that starts a session;
- ``GET /api/sessions/{participant}/state?tab=...``: the query, the world, the robot's plan,
  the posterior, the learning curve;
- ``POST /api/sessions/{participant}/answer`` ``{"tab", "query_id", "choice" | "cells" |
  "text"}``: a person's answer (``text``: words, in a world that reads them, env=flights), then
  the new state;
- ``POST /api/sessions/{participant}/simulate`` ``{"tab", "query_id"}``: the simulated human
  answers (a study with ``human`` set), then the new state;
- ``GET /api/sessions/{participant}/posterior``: the belief's rewards and probabilities, exact.
- ``GET /experimenter``, ``GET /api/experimenter/overview``, ``GET /api/experimenter/export``
  (the experimenter's token): the dashboard, its data and the study as one archive
  (:mod:`pipelines.study.dashboard`).

Every ``/api/sessions/{participant}/...`` request needs that participant's token
(``Authorization: Bearer <token>``; the experimenter's token reads ``state`` and
``posterior``): 401 without one, 403 with another. Before any of it, :class:`Guard` refuses a
``Host`` header that is not the server's (a page of another site reaching it through DNS
rebinding: 421) and a body over :data:`MAX_BODY` bytes (413, before it is parsed: by its
``Content-Length``, and by counting what arrives).

Handlers are plain functions: FastAPI runs them in its thread pool, and each session's lock
keeps its answers in order.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Literal

from fastapi import FastAPI, Query, Request
from fastapi import Path as PathParameter
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, RedirectResponse
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ConfigDict, Field

from pipelines.study.access import MAX_LINKS, Access, link
from pipelines.study.config import PARTICIPANT_PATTERN, PARTICIPANT_RULE, valid_participant
from pipelines.study.dashboard import add_routes as add_experimenter_routes
from pipelines.study.flight import MAX_TEXT
from pipelines.study.learner import Learner
from pipelines.study.session import SessionError, Sessions

STATIC = Path(__file__).resolve().parent / "static"
Participant = Annotated[str, PathParameter(pattern=PARTICIPANT_PATTERN)]
MAX_BODY = 2**18
"""The largest request body taken, in bytes (a drawn path of 10,000 cells is about 60 KB)."""
LOOPBACK = ("127.0.0.1", "localhost", "::1")
READS = ("state", "posterior")
"""What the experimenter's token may read of a participant's session."""


def host_name(header: str) -> str:
    """The name of a ``Host`` header without its port (``[::1]:80`` -> ``::1``), lower case."""
    header = header.strip().lower()
    if header.startswith("["):
        return header[1:header.find("]")] if "]" in header else header
    return header.rsplit(":", 1)[0] if header.count(":") == 1 else header


def allowed_hosts(host: str, extra=()) -> frozenset[str]:
    """The ``Host`` names a server on ``host`` answers: ``host`` itself, the loopback names
    when it is a loopback address, and ``extra`` (a proxy's public name, ``allowed_hosts``)."""
    names = {host.lower(), *(name.lower() for name in extra)}
    if host.lower() in LOOPBACK:
        names.update(LOOPBACK)
    return frozenset(names)


class _TooLarge(Exception):
    pass


class Guard:
    """ASGI middleware: the ``Host`` check, the body limit and the tokens (module docstring).

    ``scope["state"]["experimenter"]`` tells the routes whether the experimenter asks."""

    def __init__(self, app, hosts: frozenset[str], access: Access, limit: int = MAX_BODY):
        self.app, self.hosts, self.access, self.limit = app, hosts, access, limit

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        headers = {key.lower(): value.decode("latin-1") for key, value in scope["headers"]}
        host = headers.get(b"host", "")
        if host_name(host) not in self.hosts:
            return await _send_error(send, 421, f"host: got {host[:80]!r}; allowed: "
                                     f"{', '.join(sorted(self.hosts))} (the host this server "
                                     "runs on, or allowed_hosts)")
        length = headers.get(b"content-length")
        if length is not None and (not length.strip().isdigit() or int(length) > self.limit):
            return await _send_error(send, 413, self._too_large(length))
        refusal = self._refusal(scope, headers.get(b"authorization", ""))
        if refusal:
            return await _send_error(send, *refusal)
        received, refused = 0, False

        async def limited():
            nonlocal received, refused
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.limit:
                    refused = True
                    raise _TooLarge
            return message

        async def guarded_send(message):
            if not refused:
                await send(message)

        try:
            await self.app(scope, limited, guarded_send)
        except _TooLarge:
            pass
        if refused:
            await _send_error(send, 413, self._too_large(f"more than {self.limit}"))

    def _too_large(self, length: str) -> str:
        return (f"request: got a body of {length[:20]} bytes; allowed: at most {self.limit} "
                "bytes")

    def _refusal(self, scope, authorization: str) -> tuple[int, str] | None:
        """(status, message) when the request lacks the token it needs; None when it may go."""
        parts = scope["path"].strip("/").split("/")
        bearer = authorization[:7].lower() == "bearer "
        token = (authorization[7:].strip() or None) if bearer else None
        experimenter = self.access.is_experimenter(token)
        scope.setdefault("state", {})["experimenter"] = experimenter
        needed = None
        if parts[:2] in (["api", "links"], ["api", "experimenter"]):
            needed = "the experimenter's token (printed when the server starts)"
            allowed = experimenter
        elif parts[:2] == ["api", "sessions"] and len(parts) == 4 and valid_participant(
                parts[2]):
            needed = f"the token of {parts[2]}'s link"
            allowed = self.access.is_participant(parts[2], token) or (
                experimenter and parts[3] in READS and scope["method"] == "GET")
        if needed is None or allowed:
            return None
        if token is None:
            return 401, (f"token: missing; allowed: {needed}, as Authorization: Bearer <token> "
                         "(the page takes it from the link, ?token=...)")
        return 403, f"token: not one that opens this; allowed: {needed}"


async def _send_error(send, status: int, message: str) -> None:
    body = json.dumps({"error": message}).encode()
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", b"application/json"),
                            (b"content-length", str(len(body)).encode())]})
    await send({"type": "http.response.body", "body": body})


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
    order: list[int] | None = Field(None, max_length=64)
    text: str | None = Field(None, max_length=MAX_TEXT)  # words, in a world that reads them


class ConsentRequest(Strict):
    tab: str = Field(max_length=64)
    agree: bool


class SkipRequest(Strict):
    tab: str = Field(max_length=64)
    query_id: str = Field(max_length=64)
    reason: Literal["skip", "cant_tell"] = "skip"


class UndoRequest(Strict):
    tab: str = Field(max_length=64)


class QuestionnaireRequest(Strict):
    tab: str = Field(max_length=64)
    answers: dict[Annotated[str, Field(max_length=64)], str] = Field(max_length=64)


class SimulateRequest(Strict):
    tab: str = Field(max_length=64)
    query_id: str = Field(max_length=64)


class LinksRequest(Strict):
    n: int = Field(0, ge=0, le=MAX_LINKS)
    participants: list[Annotated[str, Field(pattern=PARTICIPANT_PATTERN)]] = Field(
        [], max_length=MAX_LINKS)


MEMBERS = {"open": OpenRequest, "answer": AnswerRequest, "simulate": SimulateRequest,
           "links": LinksRequest, "consent": ConsentRequest, "skip": SkipRequest,
           "undo": UndoRequest, "questionnaire": QuestionnaireRequest}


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


def world_scripts(world) -> list[str]:
    """The scripts that draw the study's world on the page (``world.page_scripts``, paths
    under ``/static/``, :class:`pipelines.study.worlds.StudyWorld`): each calls
    ``RRC.registerWorld``."""
    return list(world.page_scripts)


def add_participant_path(app: FastAPI, sessions: Sessions) -> None:
    """The participant's steps besides answering: ``consent`` ``{"tab", "agree": true}``,
    ``skip`` ``{"tab", "query_id", "reason": "skip" | "cant_tell"}``, ``undo`` ``{"tab"}``
    (the last answer taken back), ``questionnaire`` ``{"tab", "answers": {id: text}}``; each
    returns the new state."""

    @app.post("/api/sessions/{participant}/consent")
    def consent(participant: Participant, body: ConsentRequest) -> dict:
        return sessions.get(participant).consent(body.tab, body.agree)

    @app.post("/api/sessions/{participant}/skip")
    def skip(participant: Participant, body: SkipRequest) -> dict:
        return sessions.get(participant).skip(body.tab, body.query_id, body.reason)

    @app.post("/api/sessions/{participant}/undo")
    def undo(participant: Participant, body: UndoRequest) -> dict:
        return sessions.get(participant).undo(body.tab)

    @app.post("/api/sessions/{participant}/questionnaire")
    def questionnaire(participant: Participant, body: QuestionnaireRequest) -> dict:
        return sessions.get(participant).questionnaire(body.tab, body.answers)


def create_app(learner: Learner, study_dir: Path) -> Guard:
    """The study's ASGI application over the sessions of ``study_dir``, behind its
    :class:`Guard` (``.app``: the FastAPI application)."""
    app = FastAPI(title="rrc study", docs_url=None, redoc_url=None, openapi_url=None)
    sessions = Sessions(learner, study_dir)
    access = Access(study_dir)
    app.state.sessions, app.state.access = sessions, access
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
        return FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-store",
                                                            "Referrer-Policy": "no-referrer"})

    @app.get("/api/study")
    def study(request: Request) -> dict:
        config = learner.config
        shown = {"kinds": list(config.kinds), "n_queries": config.n_queries,
                 "answered_by": sessions.answered_by, "env": config.env.target,
                 "world_scripts": world_scripts(learner.world)}
        if request.scope.get("state", {}).get("experimenter"):
            shown.update(config_hash=learner.hash, participants=sessions.existing())
        return shown

    @app.post("/api/links")
    def links(body: LinksRequest) -> dict:
        made = access.links(body.participants, body.n)
        return {"links": {participant: link(participant, token)
                          for participant, token in made.items()}}

    @app.post("/api/sessions/{participant}/open")
    def open_session(participant: Participant, body: OpenRequest) -> dict:
        session = sessions.get(participant, create=True)
        tab = session.open(body.tab, body.take_over)
        return {"tab": tab, "state": session.state(tab)}

    @app.get("/api/sessions/{participant}/state")
    def state(participant: Participant, tab: Annotated[str, Query(max_length=64)],
              request: Request) -> dict:
        experimenter = bool(request.scope.get("state", {}).get("experimenter"))
        return sessions.get(participant).state(tab, internals=experimenter)

    @app.post("/api/sessions/{participant}/answer")
    def answer(participant: Participant, body: AnswerRequest) -> dict:
        return sessions.get(participant).answer(body.tab, body.query_id, body.choice,
                                                body.cells, body.order, body.text)

    @app.post("/api/sessions/{participant}/simulate")
    def simulate(participant: Participant, body: SimulateRequest) -> dict:
        return sessions.get(participant).simulate(body.tab, body.query_id)

    @app.get("/api/sessions/{participant}/posterior")
    def posterior(participant: Participant, request: Request) -> dict:
        session = sessions.get(participant)
        if not (session.internals or request.scope.get("state", {}).get("experimenter")):
            raise SessionError(403, "posterior: hidden from participants in this study; "
                               "allowed: the experimenter's token, or pages.show_internals=true")
        return session.posterior()

    add_participant_path(app, sessions)

    add_experimenter_routes(app, learner, sessions, access)
    config = learner.config
    guard = Guard(app, allowed_hosts(config.host, config.allowed_hosts), access)
    guard.state = app.state
    return guard
