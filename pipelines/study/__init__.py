"""The study pipeline: a person gives feedback of every kind in a browser (docs/study.md).

``python -m pipelines.study`` serves the page (:mod:`pipelines.study.serve`); the learner and
its session folders are :mod:`pipelines.study.learner`, a live session
:mod:`pipelines.study.session`, the routes :mod:`pipelines.study.server`, the participants'
and the experimenter's tokens :mod:`pipelines.study.access`, the worlds as a person sees them
:mod:`pipelines.study.worlds` (their protocol, :class:`pipelines.study.worlds.StudyWorld`; the
flight world of FlightPref, :mod:`pipelines.study.flight`), the experimenter's dashboard and
export :mod:`pipelines.study.dashboard`. ``python -m pipelines.replay <session folder>`` rebuilds a
session from its files; ``python -m pipelines.study_aggregate <study folder>`` merges its
sessions into one table.
"""

from pipelines.study.config import Config, validate

FIGURE = "study"


def run(config: Config) -> None:
    """Serve the study of the validated ``config`` until interrupted."""
    from pipelines.study.serve import serve

    serve(config)


__all__ = ["Config", "FIGURE", "run", "validate"]
