"""Beyond the paper: a robot that infers the human's beta_0 instead of assuming it.

Appendix D.3 concludes that a robot should not assume metareasoning when the human is poor at
it, but a robot does not know beta_0*. This robot treats beta_0 as one more unknown of the
human: from a sequence of one simulated human's independent feedback events (each scene of
Figure 5 visited ``feedback_rounds`` times, the human answering by Eq. 10-12 with r* and
beta_0*), it keeps a joint posterior over (beta_0, reward) on the grid, uniform prior on both
(``rrc.misspecification.joint_log_posterior``), and plans with its reward marginal.

For each (beta_0*, r*) the pipeline draws ``n_sequences`` answer sequences (the expectation over
sequences is too large to enumerate: |answers|^events) and scores, on the same sequences, the
inferring robot and every fixed-beta_0 robot of the grid by the expected regret of Appendix D.3
on the held-out lava layouts, ``sum_r regret(r*, r) P(r | a_1..a_K)``.

Tables: ``results`` (beta0_star, true_index, robot = fixed | inferred, beta0 (empty for the
inferred robot), n_events, expected_regret: means over the sequences) and ``concentration``
(beta0_star, true_index, n_events, beta0_posterior_mean, beta0_posterior_sd, window_mass: the
posterior mass within ``WINDOW_HALF_WIDTH`` of beta_0*, beta0_posterior_error: the posterior's
expected |beta_0 - beta_0*|; means over the sequences, after each prefix of a longer sequence of
the same human, ``concentration_rounds`` rounds, whose first ``feedback_rounds`` rounds are the
answers the robots' regret uses).

The claims compare curves paired over r*, beyond 2 standard errors (``rrc.stats``; D-19): the
margin claim against the fixed beta_0 chosen on the other half of the r*, the concentration
claim by stated factors from the first to the last event.

The package is the figure: :mod:`~pipelines.fig6_adaptive.config` (its schema and resource
estimate), :mod:`~pipelines.fig6_adaptive.tasks` (one task per r*, and the regret summary:
``run``), :mod:`~pipelines.fig6_adaptive.figures` (``plot``) and
:mod:`~pipelines.fig6_adaptive.checks` (``claims``).
"""

from pipelines.fig6_adaptive.checks import claims
from pipelines.fig6_adaptive.config import FIGURE, Config, estimate, validate
from pipelines.fig6_adaptive.figures import plot
from pipelines.fig6_adaptive.tasks import run
from pipelines.framework import hydra_entry

GROUP = "reproduce"
KNOWN_FAILURES = ("the posterior over beta_0 concentrates",)  # docs/DECISIONS.md

__all__ = [
    "FIGURE", "GROUP", "KNOWN_FAILURES", "Config", "claims", "estimate", "main", "plot", "run",
    "validate"
]

main = hydra_entry(__name__, config_name="fig6_adaptive")

if __name__ == "__main__":
    main()
