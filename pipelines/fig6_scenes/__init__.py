"""Figure 6 across lava scenes: is "beta_0* = 0: regret high once beta_0 > 0" a law of one event?

Figure 6 (``pipelines.fig6``) scores one feedback event in each of the two committed scenes of
Figure 5. This pipeline asks how its beta_0* = 0 column depends on the scene: it draws
``generator.n_scenes`` random scenes (``rrc.envs.gridworld.lava.random_scene``: start and goal
on opposite sides, lava between them, the robot's straight path through it, off stopping before
the lava, ``generator.corrections`` corrections around or through it, goal progress scaled by
``env.goal_scale``), and for each scene, each decision rule of ``robot.decision_rules`` and
each of the ``n_ground_truths`` r* (the same as Figure 6's) computes, exactly over the human's
answers at beta_0* (``human.beta0_star``, 0), the expected regret on the held-out layouts and
the KL of robots with beta_0 on ``robot.beta0_grid`` (``rrc.misspecification``). The committed
scenes (``env.scenes``) are scored the same way and marked.

``make fig6_scenes`` runs a Hydra multirun over ``generator.corrections=2,3,5``, one job each
with the scenes as its tasks, and merges the jobs with ``python -m pipelines.aggregate``; a single
run takes ``generator.corrections`` as a list. Scene ``i`` is drawn from
``default_rng([seed, i])``, so it shares its layout draws across k.

Tables: ``results`` (kind = random | committed, scene, k, rule, true_index, beta0, kl,
expected_regret) and ``scenes`` (kind, scene, k, row, map: the text map of every scene, and
``corrections``: its corrections' waypoints, for inspection).

The package is the figure: :mod:`~pipelines.fig6_scenes.config` (its schema and resource
estimate), :mod:`~pipelines.fig6_scenes.tasks` (one task per scene, and the per-scene summary:
``run``), :mod:`~pipelines.fig6_scenes.figures` (``plot``) and
:mod:`~pipelines.fig6_scenes.checks` (``claims``).
"""

from pipelines.fig6_scenes.checks import claims
from pipelines.fig6_scenes.config import FIGURE, Config, estimate, validate
from pipelines.fig6_scenes.figures import plot
from pipelines.fig6_scenes.tasks import run
from pipelines.framework import hydra_entry

GROUP = "reproduce"
# One Hydra job per number of corrections k, the random scenes as the tasks of each job; the
# launcher's pool on the workers the earlier steps started (max_nbytes=1M, as fig6's step).
STEPS = ("fig6_scenes -m generator.corrections=2,3,5 hydra/launcher=joblib "
         "hydra.launcher.n_jobs={n_jobs} hydra.launcher.max_nbytes=1M n_jobs=1 "
         "hydra.sweep.dir={sweep}",
         "aggregate {sweep} --pipeline fig6_scenes")

__all__ = [
    "FIGURE", "GROUP", "STEPS", "Config", "claims", "estimate", "main", "plot", "run", "validate"
]

main = hydra_entry(__name__, config_name="fig6_scenes")

if __name__ == "__main__":
    main()
