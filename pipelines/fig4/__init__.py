"""Figure 4: active demonstrations vs comparisons vs both, on the RGB gridworlds of Figure 3.

The package is the figure: :mod:`~pipelines.fig4.config` (its schema and resource estimate),
:mod:`~pipelines.fig4.tasks` (its tasks and ``run``), :mod:`~pipelines.fig4.figures` (its
``plot``), :mod:`~pipelines.fig4.checks` (its ``claims``) and :mod:`~pipelines.fig4.methods`
(the selections); the modules are not named ``run``, ``plot`` and ``claims``, as the package's
functions of those names would hide them.

``run`` builds the worlds, plans every reward of the sphere in every (world, start, goal) once
(the trajectory sets Xi of the training worlds, the optimal trajectories of the held-out ones)
and hands these to one task per (variant, method, ground-truth reward). A hard task queries
``iterations`` times with greedy volume removal and a perfectly rational human; a soft task
(Appendix C) with greedy information gain, a Boltzmann belief and a Boltzmann human.

The table ``results`` has one row per (variant, method, true reward, iteration), iteration 0
being the prior: volume (fraction of the sphere kept), diameter, max and average regret on the
held-out worlds (``r*(xi_{r*}) - r*(xi_r)`` over the held-out (world, start, goal) and the kept
rewards r; PAPER.md fixes the paper's typo), the type asked and its score. Soft rows take these
metrics on the smallest set of rewards holding ``soft.credible_mass`` of the belief, the
average regret as the belief's expectation.

Speed (the whole figure at the paper's sizes takes about 20-30 s on two cores):
planning is batched over the sphere (:mod:`rrc.envs.gridworld.planning`), one job per world; the
hard selection works on the rows of Xi that can matter to it
(:func:`pipelines.fig4.methods.hard_query_features`, exact for demonstrations) and is
memoized per worker by feasible mask, since the query depends on the feasible set alone and
many r* share their first sets; the soft selection is memoized the same way by belief (every
r* starts from the uniform prior), computes one query set's values at a time over the
belief's support from the trajectory features (:func:`pipelines.fig4.methods.select_soft`: no
``values[reward, trajectory]`` of every set is held, which at 10^4 rewards would be
gigabytes), counts comparison candidates on each set's
:func:`rrc.selection.candidate_pool`, leaves out rewards lighter than ``soft.min_weight``
(the default 1e-9 drops at most n * 1e-9 of the mass, changing a gain by about that mass
times log |C|; 0 is exact and slower) and searches pairs among ``soft.max_candidates``
trajectories per set. Diameters (quadratic in the kept set) are memoized by mask.
"""

from pipelines.fig4.checks import claims
from pipelines.fig4.config import FIGURE, Config, estimate, validate
from pipelines.fig4.figures import plot
from pipelines.fig4.tasks import run
from pipelines.framework import hydra_entry

GROUP = "reproduce"

__all__ = ["FIGURE", "GROUP", "Config", "claims", "estimate", "main", "plot", "run", "validate"]

main = hydra_entry(__name__, config_name="fig4")

if __name__ == "__main__":
    main()
