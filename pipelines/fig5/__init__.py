"""Figure 5: meta-choice in the lava gridworld, the naive robot against the metareasoning robot.

Appendix D.2. In each of two scenes (``conf/env/lava_paper.yaml``) the human can turn the robot
off or correct it; the human picks the type by Eq. 10 with meta-rationality beta_0 and the
answer by Eq. 1 (``rrc.meta``). The naive robot updates with ``P(c | r, C_i)``, the
metareasoning robot with ``P(i, c | r)`` (Eq. 12), both from a uniform prior over the reward
circle (D-10).

- Regret: for every ground truth r*, the expected regret on the held-out layouts of the belief
  after one feedback event, exact over the human's (type, answer) (D-13): one task per block of
  ``ground_truths_per_task`` r*, through ``run_tasks``; the answer frequencies and the
  posteriors after every possible answer are computed once per scene and shared as the tasks'
  context.
- How the robots act on their belief when regret is measured: ``robot.decision_rule``
  (``posterior``, Appendix D.3's posterior-weighted regret, the default; ``map``; ``mean``; D-18).
- Claims that compare the two robots' regret curves do so paired over r*, counting an effect
  only beyond 2 standard errors (``rrc.stats``; D-19).
- Beliefs: after the most probable feedback of the human with ``belief.true_angle_deg`` at
  ``belief.beta0`` (off in the first scene, the lava-free correction in the second).

Tables: ``results`` (true_index, true_angle_deg, scene, model, beta0, expected_regret, and the
claims' tolerance), ``beliefs`` (scene, model, reward_index, angle_deg, probability, entropy,
beta0, true_angle_deg and the feedback shown) and ``scenes`` (scene, element, index, step, row,
col: every map cell and path, for drawing; the ``grid`` element is the bottom-right corner).

The package is the figure: :mod:`~pipelines.fig5.config` (its schema and resource estimate),
:mod:`~pipelines.fig5.tasks` (the scenes' contexts, the regret tasks, the belief and scene
tables: ``run``), :mod:`~pipelines.fig5.figures` (``plot``) and :mod:`~pipelines.fig5.checks`
(``claims``).
"""

from pipelines.fig5.checks import claims
from pipelines.fig5.config import FIGURE, Config, estimate, validate
from pipelines.fig5.figures import plot
from pipelines.fig5.tasks import run
from pipelines.framework import hydra_entry

GROUP = "reproduce"
STEPS = ("fig5",)

__all__ = [
    "FIGURE", "GROUP", "STEPS", "Config", "claims", "estimate", "main", "plot", "run", "validate",
]

main = hydra_entry(__name__, config_name="fig5")

if __name__ == "__main__":
    main()
