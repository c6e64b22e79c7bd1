"""Beyond the paper: active selection among every feedback kind the RGB gridworlds ground.

Figure 4's soft setting (a Boltzmann belief over the Fibonacci sphere, a Boltzmann human,
greedy information gain, Appendix C), with candidate queries of every kind of Table 1 that a
query set grounds (:mod:`rrc.envs.gridworld.feedback`, D-21): "all_kinds" chooses among the kinds
of ``all_kinds``, against Figure 4's demonstrations, comparisons and both, all four on the same
trajectory libraries and through the same :func:`rrc.selection.best_query` (``costs`` per kind
subtracted from the gain, for every method). A fifth method, "all_kinds_decision" (D-30), asks
among the same kinds by the expected reduction in the regret of the robot's plan
(:class:`rrc.selection.ExpectedRegretReduction`) in place of information gain, the plans being
every reward's optimal trajectory in the held-out (world, start, goal) of the regret
(``decision_plans: held_out``) or in the training query sets (``training``).

``run`` plans one trajectory library per training (world, start, goal) of the first
``query_sets_per_world`` pairs of each training world, and the optimal trajectory of every
reward in the first ``held_out_sets_per_world`` pairs of each held-out world; then one task per
(method, r*) asks ``iterations`` queries.

The table ``results`` has one row per (method, true reward, iteration), iteration 0 being the
prior: the kind asked, its query set and gain, the volume of the credible set (the smallest
set of rewards holding ``credible_mass`` of the belief, as a fraction of the sphere),
the max held-out regret over it, the average held-out regret (the belief's expectation) and
the belief's entropy. Regret is ``r*(xi_{r*}) - r*(xi_r)`` on the held-out (world, start, goal).

The claims (D-22, and D-30 for all_kinds_decision) were written down before the numbers were
seen; they compare all_kinds with both, and all_kinds_decision with all_kinds and both, paired
over the same r*. D-22's claims keep their four methods.

The package is the figure: :mod:`~pipelines.fig4_kinds.config` (its schema and resource
estimate), :mod:`~pipelines.fig4_kinds.tasks` (the worlds' context, one task per (method, r*),
and the curves over r*: ``run``), :mod:`~pipelines.fig4_kinds.figures` (``plot``) and
:mod:`~pipelines.fig4_kinds.checks` (``claims``).
"""

from pipelines.fig4_kinds.checks import claims
from pipelines.fig4_kinds.config import FIGURE, Config, estimate, validate
from pipelines.fig4_kinds.figures import plot
from pipelines.fig4_kinds.tasks import run
from pipelines.framework import hydra_entry

GROUP = "beyond"
KNOWN_FAILURES = (  # D-22, D-30
    "all kinds reaches both",
    "at the last iteration all_kinds_decision's average regret is not above both's",
    "all_kinds_decision reaches both",
)

__all__ = [
    "FIGURE", "GROUP", "KNOWN_FAILURES", "Config", "claims", "estimate", "main", "plot", "run",
    "validate"
]

main = hydra_entry(__name__, config_name="fig4_kinds")

if __name__ == "__main__":
    main()
