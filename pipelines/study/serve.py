"""``python -m pipelines.study [key=value ...]``: check the config, plan the world, serve.

The command line is composed and validated as the figures' entries do (Hydra's compose API,
:func:`pipelines.framework.overrides.job_configs`, then the schema): a bad key or value ends with
one line ``error: <key>: ...; allowed: ...``, exit code 2, and nothing written. So does a study
too large for the machine (its :func:`pipelines.study.config.estimate`, checked as the figures'
are, before anything is planned), a ``study_dir`` that cannot be written, and a session in it
that cannot be read back. The server listens on ``host`` (127.0.0.1 unless set) and prints the
experimenter's token and the link of the config's participant; the study folder holds the
tokens (``access.json``, :mod:`pipelines.study.access`) and a folder per session opened.

``python -m pipelines.study links n=<count> [participants=[id,...]] [key=value ...]`` makes
participants' links in the config's ``study_dir`` (the server need not run) and prints them.
"""

from __future__ import annotations

import ipaddress
import os
import socket
import sys
import uuid
from pathlib import Path

from pipelines.framework import CONF_DIR, ConfigError, check_resources
from pipelines.framework.overrides import job_configs
from pipelines.framework.resources import paths_only
from pipelines.study.access import Access, link
from pipelines.study.config import Config, estimate, validate
from pipelines.study.learner import Learner, StudyFileError, build_learner
from pipelines.study.session import SessionError, Sessions
from rrc.io import unwritable

HOST = "127.0.0.1"
USAGE = """usage: python -m pipelines.study [key=value ...]   (conf/study.yaml; docs/study.md)
  env=rgb_worlds | env=lava_paper   belief=grid | belief=particles   selection=<scorer>
  human=null (a person answers) | human=rational | human=boltzmann (a simulated human)
  participant=<id>  port=<port, 0: any free one>  host=<address, 127.0.0.1 unless set>
  study_dir=<folder, an existing one resumes>
usage: python -m pipelines.study links n=<count> [participants=[id,...]] study_dir=<folder>"""
GROUPS = ("env", "belief")
"""The groups whose option the paper config of a study's estimate shares (a particle study is
measured against the particle study of conf/study.yaml)."""


def check_sessions(learner: Learner, study_dir: Path) -> list[str]:
    """Open every session already in ``study_dir`` (replaying its answers), so a folder of
    another study or a bad file stops the server before it serves; returns the participants."""
    sessions = Sessions(learner, study_dir)
    participants = sessions.existing()
    for participant in participants:
        try:
            sessions.get(participant)
        except SessionError as error:  # a bad file, or a session of another config
            raise ConfigError(f"study_dir: {error.message}") from None
    return participants


def check_study_dir(study_dir: Path) -> None:
    """Stop (one line) before serving when ``study_dir`` cannot hold sessions: a file there or
    above it, a read-only file system, no permission, or a folder where a test file cannot be
    written (the deepest existing part is tried; nothing is left behind)."""
    problem = unwritable(study_dir)
    existing = study_dir.absolute()
    while not problem and not existing.exists():
        existing = existing.parent
    if not problem:
        probe = existing / f".rrc-study-probe-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        try:
            probe.write_bytes(b"")
            probe.unlink()
        except OSError as error:
            problem = f"{existing}: cannot be written ({error.strerror})"
    if problem:
        raise ConfigError(f"study_dir: got '{study_dir}' ({problem}); allowed: a folder the "
                          "server can create and write")


def check_size(config: Config, arguments: list[str]) -> None:
    """Stop (one line) a study too large for the machine or the bound, before any work:
    :func:`pipelines.framework.resources.check_resources` with the study's estimate, against
    conf/study.yaml with the same ``env`` and ``belief`` options."""
    chosen = [argument for argument in arguments if argument.split("=", 1)[0] in GROUPS]
    (paper,) = job_configs(CONF_DIR, "study", [*paths_only(arguments), *chosen])
    check_resources(config, estimate, validate(paper))


def bind(port: int, host: str = HOST) -> socket.socket:
    """A listening socket on ``host`` (``port`` 0: a free one)."""
    try:
        family = (socket.AF_INET6 if isinstance(ipaddress.ip_address(host),
                                                ipaddress.IPv6Address) else socket.AF_INET)
    except ValueError:
        family = socket.AF_INET
    listener = socket.socket(family, socket.SOCK_STREAM)
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        listener.bind((host, port))
    except OSError as error:
        listener.close()
        key = "port" if error.errno == 98 else "host"
        raise ConfigError(f"{key}: {host} port {port} cannot be used ({error.strerror}); "
                          "allowed: an address of this machine and a free port, or port=0 (the "
                          "system picks one)") from None
    listener.listen(64)
    return listener


def serve(config: Config) -> None:
    """Check the study folder, plan the world, check its sessions, then serve until
    interrupted."""
    import uvicorn

    from pipelines.study.server import create_app

    study_dir = Path(config.study_dir)
    check_study_dir(study_dir)
    learner = build_learner(config)
    resumed = check_sessions(learner, study_dir)
    listener = bind(config.port, config.host)
    access = Access(study_dir)
    experimenter = access.experimenter()
    (token,) = access.links([config.participant]).values()
    app = create_app(learner, study_dir)
    host = f"[{config.host}]" if ":" in config.host else config.host
    address = f"http://{host}:{listener.getsockname()[1]}"
    who = "a person answers" if config.human is None else "a simulated human answers"
    print(f"experimenter: token {experimenter} (dashboard: {address}/experimenter?token="
          f"{experimenter}; links: python -m pipelines.study links n=<count> study_dir="
          f"{study_dir}, or POST {address}/api/links)", flush=True)
    print(f"study: {link(config.participant, token, address)} ({who}; sessions in {study_dir}"
          + (f", resuming {', '.join(resumed)}" if resumed else "") + "; Ctrl-C stops)",
          flush=True)
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning",
                                           lifespan="off"))
    server.run(sockets=[listener])


def make_links(arguments: list[str]) -> None:
    """``links n=<count> [participants=[id,...]] [key=value ...]``: print new links."""
    count, named, rest = 0, [], []
    for argument in arguments:
        key, _, value = argument.partition("=")
        if key == "n":
            if not value.isdigit():
                raise ConfigError(f"n: got {value!r}; allowed: a count of links, 0 or more")
            count = int(value)
        elif key == "participants":
            named = [name.strip() for name in value.strip("[]").split(",") if name.strip()]
        else:
            rest.append(argument)
    if not count and not named:
        raise ConfigError("n: missing; allowed: n=<count> and/or participants=[id,...]")
    (cfg,) = job_configs(CONF_DIR, "study", rest)
    config = validate(cfg)
    study_dir = Path(config.study_dir)
    check_study_dir(study_dir)
    try:
        made = Access(study_dir).links(named, count)
    except ValueError as error:
        raise ConfigError(str(error)) from None
    host = f"[{config.host}]" if ":" in config.host else config.host
    for participant, token in made.items():
        print(f"{participant} {link(participant, token, f'http://{host}:{config.port}')}")
    print(f"links: {len(made)} in {study_dir / 'access.json'} (mode 0600)", flush=True)


def main(arguments: list[str] | None = None) -> None:
    arguments = sys.argv[1:] if arguments is None else arguments
    if any(argument in ("-h", "--help") for argument in arguments):
        print(USAGE)
        return
    try:
        if any(argument in ("-m", "--multirun") for argument in arguments):
            raise ConfigError("-m: a study serves one config; allowed: key=value overrides "
                              "without -m")
        if arguments[:1] == ["links"]:
            make_links(arguments[1:])
            return
        (cfg,) = job_configs(CONF_DIR, "study", arguments)
        config = validate(cfg)
        check_size(config, arguments)
        serve(config)
    except (ConfigError, StudyFileError) as error:
        print(f"error: {error}", file=sys.stderr, flush=True)
        raise SystemExit(2) from None
    except KeyboardInterrupt:
        pass
