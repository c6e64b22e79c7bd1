"""Figure 6: what misspecified meta-rationality costs (Appendix D.3).

A simulated human with ground truth r* (drawn from the reward space) and meta-rationality beta_0*
gives one feedback event in a scene of Figure 5 (the ``lava`` config group Figure 5 uses; the
``scenes`` key picks among them; ``events`` below): off or a correction, by Eq. 10-12. Robots that
assume beta_0 on a grid over [0, 10] update their belief on it. For every (beta_0*, scene, r*,
beta_0) the table holds, exactly over the human's answers (D-13, D-14;
``rrc.misspecification.event_sequence_curves``):

- ``kl``: E_{a ~ P(. | r*, beta_0*)} KL(P_{beta_0*}(r | a) || Q_{beta_0}(r | a));
- ``expected_regret``: E_{a ~ P(. | r*, beta_0*)} sum_r regret(r*, r) Q_{beta_0}(r | a), regret
  on the held-out layouts of ``env.held_out`` (``rrc.envs.gridworld.lava.regret_matrix``).

The figure averages over r* and the scenes: top row KL, bottom row expected regret, a column per
beta_0*. ``make fig6`` runs one Hydra multirun job per beta_0* and merges them with
``python -m pipelines.aggregate``; a single run takes ``human.beta0_star`` as a list.

How many feedback events (``events``)
-------------------------------------
The paper's regret formula (Appendix D.3) is for one feedback event: one choice of type ``C_i``
and one answer ``c*``, summed over both with the human's frequencies. ``events: each_scene`` (the
default) is that reading: each scene is one event, scored on its own. ``events: all_scenes`` is
the other reading the text allows ("our simulated human provided supervision"): one human gives
one event in every scene, and the robots update on all of them (Eq. 6); the table's ``scene``
is then the scenes joined by ``+`` and its types the tuples of the events' types.

How the robots act on their belief (``robot.decision_rule``): ``posterior`` (Appendix D.3's
posterior-weighted regret, the default), ``map`` or ``mean`` (``rrc.misspecification``). What
the single-event reading shows for beta_0* = 0, on which scenes and under which rule: D-15 in
docs/DECISIONS.md.

Tables: ``results`` (beta0_star, scene, true_index, beta0, kl, expected_regret) and ``by_type``
(beta0_star, scene, true_index, beta0, type, type_frequency = P(type | r*, beta_0*),
expected_regret given that type).

The package is the figure: :mod:`~pipelines.fig6.config` (its schema and resource estimate),
:mod:`~pipelines.fig6.tasks` (one task per r*, and the tables' averages over r*: ``run``),
:mod:`~pipelines.fig6.figures` (``plot``) and :mod:`~pipelines.fig6.checks` (``claims``).
"""

from pipelines.fig6.checks import claims
from pipelines.fig6.config import FIGURE, Config, estimate, validate
from pipelines.fig6.figures import plot
from pipelines.fig6.tasks import run
from pipelines.framework import hydra_entry

GROUP = "reproduce"
# One Hydra job per beta_0*, n_jobs of them at once (joblib launcher); inside a job the tasks run
# in-process (n_jobs=1), as nesting workers under the launcher's only adds start-up time. The
# aggregator merges the jobs. max_nbytes=1M is joblib's own default, which the launcher's config
# would set to null: with the task pool's settings, the launcher's jobs run on the workers the
# earlier steps started, and the later steps keep them (joblib starts new workers for a pool of
# other settings).
STEPS = ("fig6 -m human.beta0_star=0,2.5,5,7.5 hydra/launcher=joblib "
         "hydra.launcher.n_jobs={n_jobs} hydra.launcher.max_nbytes=1M n_jobs=1 "
         "hydra.sweep.dir={sweep}",
         "aggregate {sweep} --pipeline fig6")
KNOWN_FAILURES = ("beta_0* = 0: assuming metareasoning",)  # D-15

__all__ = [
    "FIGURE", "GROUP", "KNOWN_FAILURES", "STEPS", "Config", "claims", "estimate", "main", "plot",
    "run", "validate"
]

main = hydra_entry(__name__, config_name="fig6")

if __name__ == "__main__":
    main()
