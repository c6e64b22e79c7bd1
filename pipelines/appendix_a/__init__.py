"""Appendix A: beta as a function of the satisficing error eps, and Theorem A.1 checked.

For every configured choice set (values of each choice under one reward): the curve
beta(eps) = ``rrc.choice.beta_from_epsilon`` over the whole range [0, max - min], with the three
regimes of Corollary A.1 (eps -> 0: beta -> +inf; eps = max - mean: beta = 0;
eps -> max - min: beta -> -inf); and, at several eps, a constrained optimizer (scipy SLSQP or
trust-constr) maximizing the entropy subject to the satisficing constraint (8)
``sum p = 1, p >= 0, E_p[r] = max - eps``, compared with the Boltzmann distribution at
beta(eps): Theorem A.1 says no distribution meeting the constraint has more entropy.

Choice sets (config ``choice_sets``, one task each): ``random`` values, the returns of every
monotone path through a small random grid (``lattice_paths``), and a gridworld's trajectory
returns (``gridworld``, the trajectory sets of Figure 4 scored by one reward).

Tables: ``curve`` (set, eps, beta), ``maxent`` (set, eps, both entropies, KL), ``choices``
(set, choice, value) and ``results`` (one row per choice set: the three regimes and the largest
KL and entropy gap found).

The package is the figure: :mod:`~pipelines.appendix_a.config` (its schema and resource
estimate), :mod:`~pipelines.appendix_a.choice_sets` (a builder per kind of choice set),
:mod:`~pipelines.appendix_a.tasks` (one task per choice set: ``run``),
:mod:`~pipelines.appendix_a.figures` (``plot``) and :mod:`~pipelines.appendix_a.checks`
(``claims``).
"""

from pipelines.appendix_a.checks import claims
from pipelines.appendix_a.config import FIGURE, Config, estimate, validate
from pipelines.appendix_a.figures import plot
from pipelines.appendix_a.tasks import run
from pipelines.framework import hydra_entry

GROUP = "reproduce"

__all__ = ["FIGURE", "GROUP", "Config", "claims", "estimate", "main", "plot", "run", "validate"]

main = hydra_entry(__name__, config_name="appendix_a")

if __name__ == "__main__":
    main()
