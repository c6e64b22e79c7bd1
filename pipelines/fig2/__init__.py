"""Figure 2: the robot-arm case study combining a proxy reward, an improvement and a comparison.

The package is the figure: :mod:`~pipelines.fig2.config` (its schema and resource estimate),
:mod:`~pipelines.fig2.tasks` (its pools, stages and tables: ``run``),
:mod:`~pipelines.fig2.figures` (``plot``), :mod:`~pipelines.fig2.checks` (``claims``), and
the study itself, :mod:`~pipelines.fig2.study` and :mod:`~pipelines.fig2.scenes`.

Appendix B, in the constraint interpretation. Four environments (``conf/env/arm/``, two for
training and two for testing) each get a pool of locally optimal trajectories: the optimizer of
``rrc.envs.arm.planning`` (standing in for TrajOpt) run for the first ``optimizer.pool_thetas``
thetas of a fixed nested design on the octant (``planning.pool_design``) from the straight
line and every detour. The pools are cached on disk under
``<paths.outputs>/cache/arm/<hash>.npz``, keyed by the environment and the optimizer settings,
and built in joblib workers when missing. Every theta of the octant then plans by an argmin over
the pool (one matrix product), and ``pipelines.fig2.study`` runs the stages:

- D-4: the proxy [0.55, 0.55, 0.55] is normalized; it gives F_proxy in the training envs.
- D-1: theta* is searched for (``study.search_true_theta``): its training trajectories are
  the proxy's, its trajectory differs from the proxy's in a test environment, each stage shrinks
  the set and after the comparison every feasible theta plans theta*'s trajectory everywhere.
- D-5: the nominal trajectory to improve and the pair to compare are the queries, in the
  training environments, that best split the current feasible set; the simulated human answers
  for theta* (its improvement is the nearest pooled trajectory it prefers to the nominal).

Tables: ``results`` (stage x environment: feasible count, distinct trajectories of the feasible
thetas, their regret under theta*), ``trajectories`` (stage x environment x distinct
trajectory), ``queries`` (what each feedback showed and the answer), ``octant`` (the thetas and
the feasible masks), ``paths`` (end-effector paths of every trajectory drawn), ``environments``,
``search`` (the D-1 candidates) and ``pools`` (pool sizes).
"""

from pipelines.fig2.checks import claims
from pipelines.fig2.config import FIGURE, Config, estimate, validate
from pipelines.fig2.figures import plot
from pipelines.fig2.tasks import run
from pipelines.framework import hydra_entry

GROUP = "reproduce"

__all__ = ["FIGURE", "GROUP", "Config", "claims", "estimate", "main", "plot", "run", "validate"]

main = hydra_entry(__name__, config_name="fig2")

if __name__ == "__main__":
    main()
