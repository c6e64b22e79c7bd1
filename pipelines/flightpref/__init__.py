"""Beyond the paper: real people's words, FlightPref (Lin, Fried, Klein & Dragan, ACL 2022; D-35).

People were given a reward over 8 flight features, saw 3 flights, and wrote what they wanted in
their own words; the reward behind every sentence is known. The data (data/flightpref/, MIT, as
released) is loaded with its checksums checked (:func:`~pipelines.flightpref.data.load`).

**The grounding**, fitted on train.json's rounds only (CPU, no pretrained weights): an
utterance is a bag of its words and word pairs
(:class:`~pipelines.flightpref.grounding.Vocabulary`), and two readings of it:

- the **action** reading, a listener ``L0(a | u, C)``: a softmax over the 3 options of
  ``x(u)^T M g(a, C)``, ``g`` an option's features, their difference from the options' mean and
  which option is the lowest / highest on each numeric feature; fitted on the flight each round
  asks for (``optimal_index``). As a reading of the reward it is instruction following, then
  inverse RL: ``P(u | r, C) = sum_a L0(a | u, C) pi(a | r, C) / sum_a pi(a | r, C) S_a(C)``,
  ``pi`` Boltzmann over the options with ``beta_action``, ``S_a(C)`` the listener's sum over the
  normalising utterances (so that it is a distribution over the same utterances as the other);
- the **reward** reading, a literal speaker, Eq. 1 over utterances:
  ``P(u | r) = exp(beta_reward r . phi(u)) / sum_u' exp(beta_reward r . phi(u'))``,
  ``phi(u) = W^T x(u)`` what ``u`` reveals about ``r``; ``W`` is fitted by maximum likelihood with
  every train utterance in the normaliser, which at evaluation is the sum over a fixed draw of
  ``normaliser_utterances`` of them;
- the **mixed** reading, as the paper's nearsightedness mixes them:
  ``lambda P_action + (1 - lambda) P_reward`` (``mixture`` is lambda);
- the **regression** baseline: ridge regression from the words to the reward's weights, the
  mean of a game's predictions so far.

The belief is exact (:class:`rrc.GridBelief`) over the 5^8 = 390,625 rewards of the grid
``{-1, -0.5, 0, 0.5, 1}^8`` the rewards were drawn from, uniform before the first utterance.

**The evaluation** is the paper's script's (``evaluate_l0.py``): one belief per eval game; only
the rounds with an utterance and ``final_correct``; after each one, the posterior mean rates the
1000 held-out option sets, correct when it picks the flight the true reward picks (the first of
ties, both, within ``TIE``), with the regret (the true reward's loss) and the L2 distance of the
mean to the true reward. Table ``results``: one row per (game, reading, utterances observed):
``game``, ``reading``, ``utterances``, ``accuracy``, ``regret``, ``l2``. The paper's headline
number is the mean over every evaluation round (:func:`~pipelines.flightpref.tasks.headline`);
the claims (D-35) were fixed before the full-size run.

The package is the figure: :mod:`~pipelines.flightpref.config` (its schema and resource
estimate), :mod:`~pipelines.flightpref.data` (the released files, checked),
:mod:`~pipelines.flightpref.grounding` (the words and the readings fitted on them),
:mod:`~pipelines.flightpref.tasks` (the evaluation, one task per eval game: ``run``),
:mod:`~pipelines.flightpref.figures` (``plot``) and :mod:`~pipelines.flightpref.checks`
(``claims``).
"""

from pipelines.flightpref.checks import claims
from pipelines.flightpref.config import FIGURE, Config, estimate, validate
from pipelines.flightpref.figures import plot
from pipelines.flightpref.tasks import run
from pipelines.framework import hydra_entry

GROUP = "beyond"
KNOWN_FAILURES = ("goal: the mixed reading",)  # D-35

__all__ = [
    "FIGURE", "GROUP", "KNOWN_FAILURES", "Config", "claims", "estimate", "main", "plot", "run",
    "validate"
]

main = hydra_entry(__name__, config_name="flightpref")

if __name__ == "__main__":
    main()
