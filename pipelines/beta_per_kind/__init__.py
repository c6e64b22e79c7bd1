"""Beyond the paper: a beta per kind of feedback, inferred jointly with the reward (D-31).

A human answers comparisons of two random trajectories with one rationality and demonstrations
among twenty with a rationality four times larger (``kinds`` in conf/beta_per_kind.yaml). The
robot does not know either: it holds a :class:`rrc.RationalityBelief`, the joint posterior over
the reward and one beta per kind on a grid (uniform priors), the same machinery as
fig6_adaptive's beta_0. One task per ground truth r* draws the trajectories and the answers from
its own stream and records, after every event, each kind's posterior mean beta and the angle
between the posterior-mean reward and r*.

Table ``results``: one row per (r*, event), the events interleaved kind by kind (event 0 is the
prior): ``true_index``, ``event``, ``kind`` (asked at that event, ``none`` for the prior),
``beta_mean_<kind>`` for each kind, ``angle_deg``. The claim (D-31) was fixed before the run.

The package is the figure: :mod:`~pipelines.beta_per_kind.config` (its schema and resource
estimate), :mod:`~pipelines.beta_per_kind.tasks` (one task per r*: ``run``),
:mod:`~pipelines.beta_per_kind.figures` (``plot``) and :mod:`~pipelines.beta_per_kind.checks`
(``claims``).
"""

from pipelines.beta_per_kind.checks import claims
from pipelines.beta_per_kind.config import FIGURE, Config, estimate, validate
from pipelines.beta_per_kind.figures import plot
from pipelines.beta_per_kind.tasks import run
from pipelines.framework import hydra_entry

GROUP = "beyond"

__all__ = ["FIGURE", "GROUP", "Config", "claims", "estimate", "main", "plot", "run", "validate"]

main = hydra_entry(__name__, config_name="beta_per_kind")

if __name__ == "__main__":
    main()
