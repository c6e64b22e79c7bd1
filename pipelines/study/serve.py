"""``python -m pipelines.study [key=value ...]``: check the config, plan the world, serve.

The command line is composed and validated as the figures' entries do (Hydra's compose API,
:func:`pipelines._overrides.job_configs`, then the schema): a bad key or value ends with one
line ``error: <key>: ...; allowed: ...``, exit code 2, and nothing written. The server listens
on 127.0.0.1 only and prints its address; the study folder is written when a session opens.
"""

from __future__ import annotations

import socket
import sys
from pathlib import Path

from pipelines._overrides import job_configs
from pipelines._validation import CONF_DIR, ConfigError
from pipelines.study.config import Config, validate
from pipelines.study.learner import Learner, StudyFileError, build_learner
from pipelines.study.session import SessionError, Sessions

HOST = "127.0.0.1"
USAGE = """usage: python -m pipelines.study [key=value ...]   (conf/study.yaml; docs/study.md)
  env=rgb_worlds | env=lava_paper   belief=grid | belief=particles   selection=<scorer>
  human=null (a person answers) | human=rational | human=boltzmann (a simulated human)
  participant=<id>  port=<port, 0: any free one>  study_dir=<folder, an existing one resumes>"""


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


def bind(port: int) -> socket.socket:
    """A listening socket on 127.0.0.1 (``port`` 0: a free one)."""
    listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        listener.bind((HOST, port))
    except OSError as error:
        listener.close()
        raise ConfigError(f"port: {port} cannot be used ({error.strerror}); allowed: a free "
                          "port, or port=0 (the system picks one)") from None
    listener.listen(64)
    return listener


def serve(config: Config) -> None:
    """Plan the world, check the study folder, then serve until interrupted."""
    import uvicorn

    from pipelines.study.server import create_app

    learner = build_learner(config)
    study_dir = Path(config.study_dir)
    resumed = check_sessions(learner, study_dir)
    app = create_app(learner, study_dir)
    listener = bind(config.port)
    address = f"http://{HOST}:{listener.getsockname()[1]}"
    who = "a person answers" if config.human is None else "a simulated human answers"
    print(f"study: {address}/session/{config.participant} ({who}; sessions in {study_dir}"
          + (f", resuming {', '.join(resumed)}" if resumed else "") + "; Ctrl-C stops)",
          flush=True)
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning",
                                           lifespan="off"))
    server.run(sockets=[listener])


def main(arguments: list[str] | None = None) -> None:
    arguments = sys.argv[1:] if arguments is None else arguments
    if any(argument in ("-h", "--help") for argument in arguments):
        print(USAGE)
        return
    try:
        if any(argument in ("-m", "--multirun") for argument in arguments):
            raise ConfigError("-m: a study serves one config; allowed: key=value overrides "
                              "without -m")
        (cfg,) = job_configs(CONF_DIR, "study", arguments)
        serve(validate(cfg))
    except (ConfigError, StudyFileError) as error:
        print(f"error: {error}", file=sys.stderr, flush=True)
        raise SystemExit(2) from None
    except KeyboardInterrupt:
        pass
