"""The scenes of Figure 2: a seeded search over where the table and the human are placed.

The paper does not give its four environments (Appendix B names only the human's body and arm as
obstacles and a table). They are chosen by a reproducible search whose criteria are the
figure's story, the claims of ``pipelines/fig2``, checked by :func:`story` on a
:class:`pipelines.fig2.study.Study`:

- ``d1``: theta* (D-1, ``study.search_true_theta``) plans the proxy's trajectory in the
  training environments, every theta of F_proxy plans theta*'s trajectory there, and the proxy's
  trajectories cost theta* more in the test environments (positive regret);
- ``shrinks``: all thetas > F_proxy > F_improvement > F_comparison > 0;
- ``proxy_ambiguous``: the thetas of F_proxy plan more than one distinct trajectory in some test
  environment;
- ``comparison_exact``: after the comparison every feasible theta plans theta*'s trajectory in
  every environment;
- ``proxy_large``: F_proxy keeps at least ``min_proxy_fraction`` of the thetas (Appendix B: it
  "is still a reasonably large set").

Robustness is part of the criteria: a scene set passes only when the story holds for every pool
size of ``pool_sizes`` (the pools are nested, ``planning.pool_design``, so the pools of all
sizes come from one set of optimizations) and when every placement is moved a little
(:func:`perturb`).

The search (:func:`search_scenes`), with a ``numpy.random.Generator`` for every random draw:

1. sample ``n_candidates`` placements per environment from its :class:`PlacementBox` (the
   given placement is candidate 0, so the incumbent competes);
2. draw ``n_screen_perturbations`` perturbed copies of every placement (:func:`perturb`) and
   optimize every placement's and copy's trajectories once, for the largest pool size; a
   perturbed scene set takes the copy of the same rank of every environment;
3. for every combination of training placements, at every pool size, run the stages for every
   theta* candidate: the queries are asked in the training environments, so F_comparison of a
   candidate does not depend on the test environments (:func:`training_outcome`);
4. with it, check every combination of test placements at once
   (:func:`screen_training_combination`): each test environment's part of the story is
   computed once (:func:`test_outcome`) and combined, so every scene set (all combinations of
   the candidates) is screened at every size, as placed and perturbed. They are ranked by the
   number of (perturbation, pool size) cases in which they pass, then by the number of
   qualifying theta* summed over those cases (a margin: with many, a small change is less
   likely to leave none), then by the smallest F_proxy;
5. perturb the ``n_finalists`` best scene sets ``n_perturbations`` more times (fresh draws,
   every placement moved at once by up to ``perturbation`` metres) and check the story at every
   size with :func:`story` (the code path of the pipeline);
6. choose the finalist that passes most often, then the one with the largest smallest F_proxy.

Optimizations and evaluations are independent tasks; a caller passes ``parallel_map`` to run
them in parallel (the default runs them in turn). Results do not depend on it.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from pipelines.fig2.study import (
    STAGES,
    Study,
    all_plan_like,
    improvement_query,
    planned_choices,
    proxy_regrets,
    proxy_stage,
    run_stages,
    search_true_theta,
)
from rrc.envs.arm.features import ArmEnvironment
from rrc.envs.arm.planning import (
    TrajectoryPool,
    initial_trajectories,
    optimize_for_thetas,
    plan,
    pool_design,
    pool_from_optima,
    trajectory_distances,
)
from rrc.reward_space import octant

CRITERIA = ("d1", "shrinks", "proxy_ambiguous", "comparison_exact", "proxy_large")


# --- placements ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class PlacementBox:
    """Where one environment's table and human may be: independent uniform ranges.

    Attributes
    ----------
    table_height : (low, high)
        Range of the table plane's z in metres.
    human_low, human_high : 3-tuples
        Corners of the box of the human's position in metres (equal bounds fix a coordinate,
        e.g. the one along the human's axis, which changes nothing).
    resolution : float
        Sampled values are rounded to this many metres (readable configs).
    """

    table_height: tuple[float, float]
    human_low: tuple[float, float, float]
    human_high: tuple[float, float, float]
    resolution: float = 0.01

    def __post_init__(self):
        low, high = np.asarray(self.human_low, float), np.asarray(self.human_high, float)
        if low.shape != (3,) or high.shape != (3,) or np.any(low > high):
            raise ValueError(f"human_low/high: {self.human_low}, {self.human_high}; allowed: "
                             "two 3-vectors with low <= high")
        if not self.table_height[0] <= self.table_height[1]:
            raise ValueError(f"table_height: {self.table_height}; allowed: (low, high) with "
                             "low <= high")
        if not self.resolution > 0:
            raise ValueError(f"resolution: {self.resolution}; allowed: > 0")

    def sample(self, base: ArmEnvironment, n: int, rng: np.random.Generator) -> list:
        """``n`` copies of ``base`` with the table and the human placed at random in the box."""
        heights = rng.uniform(*self.table_height, size=n)
        positions = rng.uniform(self.human_low, self.human_high, size=(n, 3))
        return [place(base, self._round(h), self._round(p))
                for h, p in zip(heights, positions, strict=True)]

    def _round(self, value):
        return np.round(np.asarray(value) / self.resolution) * self.resolution


def place(base: ArmEnvironment, table_height: float, human_position) -> ArmEnvironment:
    """``base`` with another table height and human position (axis, start and goal kept)."""
    return dataclasses.replace(base, table_height=float(table_height),
                               human_position=np.asarray(human_position, dtype=float))


def perturb(environment: ArmEnvironment, scale: float, rng: np.random.Generator) -> ArmEnvironment:
    """Move the table and the human by up to ``scale`` metres (uniform in each coordinate).

    The human's move along its own axis is dropped: the human proximity feature does not see it.
    """
    if not scale >= 0:
        raise ValueError(f"scale: {scale}; allowed: >= 0")
    step = rng.uniform(-scale, scale, size=3)
    step = environment.human_projection @ step
    height = environment.table_height + rng.uniform(-scale, scale)
    return place(environment, height, environment.human_position + step)


# --- pools and the story -------------------------------------------------------------------------

@dataclass(frozen=True)
class OptimizerSettings:
    """What determines a pool besides the environment (``conf/fig2.yaml``, ``optimizer``).

    ``detours[detour, joint]`` are the midpoint offsets of the initializations.
    """

    n_waypoints: int
    max_iterations: int
    feature_tolerance: float
    detours: np.ndarray

    def initials(self, environment: ArmEnvironment) -> np.ndarray:
        """The initializations, array (initialization, waypoint, 7)."""
        detours = np.asarray(self.detours, dtype=float).reshape(-1, 7)
        return initial_trajectories(environment, self.n_waypoints, detours)


def optimize_design(environment: ArmEnvironment, settings: OptimizerSettings,
                    n_thetas: int) -> TrajectoryPool:
    """The raw optima of the first ``n_thetas`` design thetas from every initialization."""
    return optimize_for_thetas(environment, pool_design(n_thetas), settings.initials(environment),
                               max_iterations=settings.max_iterations)


def nested_pools(environment: ArmEnvironment, settings: OptimizerSettings,
                 optima: TrajectoryPool, sizes: Sequence[int]) -> dict[int, TrajectoryPool]:
    """The pool of every size in ``sizes`` from one :func:`optimize_design` of the largest."""
    initials = settings.initials(environment)
    return {int(size): pool_from_optima(environment, initials, optima, int(size),
                                        settings.feature_tolerance) for size in sizes}


def make_study(thetas: np.ndarray, pools: Sequence[TrajectoryPool], training: tuple,
               test: tuple, proxy: np.ndarray) -> Study:
    """The :class:`Study` of pools (one per environment); the proxy is normalized (D-4)."""
    proxy = np.asarray(proxy, dtype=float)
    features = [pool.features for pool in pools]
    return Study(thetas=thetas, pool_features=features,
                 choices=planned_choices(thetas, features),
                 distances=[trajectory_distances(pool.trajectories) for pool in pools],
                 training=tuple(training), test=tuple(test),
                 proxy=proxy / np.linalg.norm(proxy))


def story(study: Study, min_proxy_fraction: float = 0.0) -> dict:
    """The criteria of the module docstring for one study, with the stage counts.

    Returns
    -------
    criteria : dict
        ``true_index``, ``proxy_count``, ``improvement_count``, ``comparison_count``, one bool
        per name of ``CRITERIA``, ``improvement_leaves_several`` (the comparison is needed; not a
        criterion) and ``passed`` (every criterion holds).
    """
    search = search_true_theta(study)
    true = search.true_index
    empty = {"true_index": true, **{f"{stage}_count": 0 for stage in STAGES},
             **dict.fromkeys(CRITERIA, False), "improvement_leaves_several": False,
             "passed": False}
    if true < 0:
        return empty
    result = run_stages(study, true)
    counts = [int(result.masks[stage].sum()) for stage in STAGES]
    choices, training = study.choices, list(study.training)
    proxy_feasible = result.masks["proxy"]
    d1 = bool(np.all(choices[training][:, proxy_feasible] == choices[training, true][:, None])
              and np.all(study.proxy_choices()[training] == choices[training, true])
              and proxy_regrets(study, study.test)[true] > 0)
    sizes = [len(study.thetas), *counts]
    criteria = {
        "d1": d1,
        "shrinks": all(a > b for a, b in zip(sizes, sizes[1:], strict=False)) and counts[-1] > 0,
        "proxy_ambiguous": any(len(np.unique(choices[e, proxy_feasible])) > 1
                               for e in study.test),
        "comparison_exact": all_plan_like(choices, result.masks["comparison"], true),
        "proxy_large": counts[0] >= min_proxy_fraction * len(study.thetas),
    }
    return {"true_index": true, **{f"{s}_count": c for s, c in zip(STAGES, counts, strict=True)},
            **criteria,
            "improvement_leaves_several": not all_plan_like(choices, result.masks["improvement"],
                                                            true),
            "passed": all(criteria.values())}


# --- the search ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class SearchSettings:
    """The sizes of :func:`search_scenes` (see the module docstring for the steps)."""

    n_candidates: int = 10
    pool_sizes: tuple[int, ...] = (6, 8, 10, 12, 20)
    n_finalists: int = 4
    n_screen_perturbations: int = 2
    n_perturbations: int = 3
    perturbation: float = 0.02
    min_proxy_fraction: float = 0.02
    n_thetas: int = 1371

    def __post_init__(self):
        for name in ("n_candidates", "n_finalists", "n_thetas"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name}: {getattr(self, name)}; allowed: an integer >= 1")
        if min(self.n_perturbations, self.n_screen_perturbations) < 0 or \
                not self.perturbation >= 0:
            raise ValueError("n_perturbations, n_screen_perturbations, perturbation: "
                             "allowed: >= 0")
        if not self.pool_sizes or min(self.pool_sizes) < 1:
            raise ValueError(f"pool_sizes: {self.pool_sizes}; allowed: integers >= 1")
        if not 0 <= self.min_proxy_fraction < 1:
            raise ValueError(f"min_proxy_fraction: {self.min_proxy_fraction}; allowed: [0, 1)")


@dataclass
class SceneSearch:
    """The outcome of :func:`search_scenes`.

    Attributes
    ----------
    environments : list of ArmEnvironment
        The chosen scene set, in the order of the given environments.
    passed : bool
        Whether the chosen set passed at every pool size, unperturbed and perturbed.
    candidates : list of dict
        One row per sampled placement (slot, candidate, table_height, human_x/y/z).
    screen : list of dict
        One row per (scene set, pool size) evaluated in steps 3-4.
    robustness : list of dict
        One row per (finalist, perturbation, pool size); perturbation 0 is the unperturbed set.
    finalists : list of dict
        One row per finalist: its candidate indices, pass rate and smallest F_proxy.
    """

    environments: list
    passed: bool
    candidates: list = field(default_factory=list)
    screen: list = field(default_factory=list)
    robustness: list = field(default_factory=list)
    finalists: list = field(default_factory=list)


def _serial_map(function: Callable, arguments: list) -> list:
    return [function(*args) for args in arguments]


def evaluate_scene_set(thetas: np.ndarray, pools: Sequence[dict[int, TrajectoryPool]],
                       training: tuple, test: tuple, proxy: np.ndarray,
                       sizes: Sequence[int], min_proxy_fraction: float,
                       ) -> list[dict]:
    """:func:`story` at every pool size of one scene set, ``pools[env][size]``.

    Returns one dict per size, with ``pool_size``.
    """
    sizes = sorted(int(size) for size in sizes)
    rows = []
    for size in sizes:
        study = make_study(thetas, [pool[size] for pool in pools], training, test, proxy)
        rows.append({"pool_size": size, **story(study, min_proxy_fraction)})
    return rows


def training_outcome(thetas: np.ndarray, pools: Sequence[TrajectoryPool],
                     proxy: np.ndarray) -> dict:
    """What the training environments alone decide, for every theta* candidate.

    The stages' queries are asked in the training environments and answered for theta*, so
    F_proxy, F_improvement and F_comparison of each candidate theta* do not depend on the test
    environments.

    Returns
    -------
    outcome : dict
        ``proxy_mask[theta]``; ``candidates[m]``, the thetas of F_proxy that plan the proxy's
        trajectory in every training environment (the first half of D-1);
        ``comparison_masks[m, theta]``; ``shrinks[m]`` (all > F_proxy > F_improvement >
        F_comparison > 0); ``training_fits`` (every theta of F_proxy plans the proxy's
        trajectory in every training environment).
    """
    study = make_study(thetas, pools, tuple(range(len(pools))), (), proxy)
    feasible = proxy_stage(study)
    proxy_choices = study.proxy_choices()
    planned_like_proxy = np.all(study.choices == proxy_choices[:, None], axis=0)
    candidates = np.flatnonzero(feasible & planned_like_proxy)
    masks = np.zeros((len(candidates), len(thetas)), dtype=bool)
    shrinks = np.zeros(len(candidates), dtype=bool)
    if candidates.size:
        query = improvement_query(study, feasible)
        cache: dict = {}
        for row, index in enumerate(candidates):
            result = run_stages(study, int(index), feasible, query, cache)
            counts = [len(thetas), *(int(result.masks[stage].sum()) for stage in STAGES)]
            shrinks[row] = all(a > b for a, b in zip(counts, counts[1:], strict=False)) and \
                counts[-1] > 0
            masks[row] = result.masks["comparison"]
    return {"proxy_mask": feasible, "candidates": candidates, "comparison_masks": masks,
            "shrinks": shrinks, "training_fits": bool(np.all(planned_like_proxy[feasible]))}


def test_outcome(thetas: np.ndarray, pool: TrajectoryPool, outcome: dict,
                 proxy: np.ndarray) -> dict:
    """One test environment's part of the story for every candidate of ``outcome``.

    Returns
    -------
    part : dict
        ``exact[m]`` (every theta of the candidate's F_comparison plans its trajectory here),
        ``differs[m]`` (it is not the proxy's trajectory), ``regret[m]`` (of the proxy's
        trajectory under the candidate) and ``ambiguous`` (F_proxy plans several trajectories).
    """
    choices = plan(thetas, pool.features)
    proxy_choice = plan(proxy / np.linalg.norm(proxy), pool.features)[0]
    true_choices = choices[outcome["candidates"]]
    others = choices[None, :] != true_choices[:, None]
    gap = pool.features[proxy_choice] - pool.features[true_choices]
    return {
        "exact": ~np.any(outcome["comparison_masks"] & others, axis=1),
        "differs": true_choices != proxy_choice,
        "regret": np.sum(thetas[outcome["candidates"]] * gap, axis=1),
        "ambiguous": len(np.unique(choices[outcome["proxy_mask"]])) > 1,
    }


def screen_training_combination(thetas: np.ndarray, training_pools: Sequence[dict],
                                test_pools: Sequence[Sequence[dict]], proxy: np.ndarray,
                                sizes: Sequence[int], min_proxy_fraction: float) -> list[dict]:
    """The story of every test combination with one training combination, at every size.

    ``training_pools[env][size]``, ``test_pools[env][candidate][size]``. A scene set passes at
    a size when some theta* candidate qualifies (each stage shrinks the set, it plans another
    trajectory than the proxy in a test environment at a positive regret, and every theta of
    its F_comparison plans its trajectory in every environment), F_proxy fits the training
    environments, is large enough and plans several trajectories in a test environment: the
    criteria of :func:`story` (which checks the chosen theta* alone), from the parts the
    environments decide separately.

    Returns
    -------
    rows : list of dict
        ``test_combination`` (candidate per test environment), ``pool_size``,
        ``proxy_count``, ``n_qualifying`` and ``passed``.
    """
    rows = []
    for size in sizes:
        outcome = training_outcome(thetas, [pool[size] for pool in training_pools], proxy)
        parts = [[test_outcome(thetas, candidate[size], outcome, proxy)
                  for candidate in slot] for slot in test_pools]
        proxy_count = int(outcome["proxy_mask"].sum())
        large = proxy_count >= min_proxy_fraction * len(thetas)
        for combination in itertools.product(*(range(len(slot)) for slot in test_pools)):
            chosen = [parts[e][c] for e, c in enumerate(combination)]
            qualify = (outcome["shrinks"]
                       & np.all([part["exact"] for part in chosen], axis=0)
                       & np.any([part["differs"] for part in chosen], axis=0)
                       & (np.sum([part["regret"] for part in chosen], axis=0) > 0))
            ambiguous = any(part["ambiguous"] for part in chosen)
            rows.append({"test_combination": list(combination), "pool_size": int(size),
                         "proxy_count": proxy_count, "n_qualifying": int(qualify.sum()),
                         "passed": bool(outcome["training_fits"] and large and ambiguous
                                        and qualify.any())})
    return rows


def search_scenes(environments: Sequence[ArmEnvironment], boxes: Sequence[PlacementBox],
                  training: tuple, test: tuple, proxy: np.ndarray,
                  optimizer: OptimizerSettings, settings: SearchSettings,
                  rng: np.random.Generator,
                  parallel_map: Callable[[Callable, list], list] = _serial_map) -> SceneSearch:
    """Choose the placements of ``environments`` by the criteria of the module docstring.

    Parameters
    ----------
    environments : list of ArmEnvironment
        The incumbent scene set; each one's human axis, start and goal are kept.
    boxes : list of PlacementBox
        Where each environment's table and human may be placed.
    training, test : tuples of indices into ``environments``
    proxy : array (3,)
    optimizer : OptimizerSettings
    settings : SearchSettings
    rng : numpy.random.Generator
        Every random draw (placements, perturbations) comes from it.
    parallel_map : callable
        ``parallel_map(function, [args, ...]) -> [function(*args), ...]`` in order.

    Returns
    -------
    SceneSearch
    """
    if len(boxes) != len(environments):
        raise ValueError(f"boxes: {len(boxes)}; allowed: one per environment "
                         f"({len(environments)})")
    sizes = tuple(sorted(int(size) for size in settings.pool_sizes))
    largest = sizes[-1]
    thetas = octant(settings.n_thetas)
    proxy = np.asarray(proxy, dtype=float)
    n = settings.n_candidates

    # 1. placements: the incumbent, then n - 1 samples per environment
    candidates = [[environment, *box.sample(environment, n - 1, rng)]
                  for environment, box in zip(environments, boxes, strict=True)]
    candidate_rows = [
        {"environment": env.name, "candidate": c, "table_height": env.table_height,
         **{f"human_{axis}": float(v) for axis, v in zip("xyz", env.human_position, strict=True)}}
        for slot in candidates for c, env in enumerate(slot)
    ]

    # 2. one optimization per placement (and per perturbed copy), for the largest pool
    variants = 1 + settings.n_screen_perturbations
    placements = [[slot] + [[perturb(env, settings.perturbation, rng) for env in slot]
                            for _ in range(settings.n_screen_perturbations)]
                  for slot in candidates]  # placements[env][variant][candidate]
    flat = [env for slot in placements for variant in slot for env in variant]
    optima = iter(parallel_map(optimize_design, [(env, optimizer, largest) for env in flat]))
    pools = [[[nested_pools(env, optimizer, next(optima), sizes) for env in variant]
              for variant in slot] for slot in placements]  # pools[env][variant][candidate]

    # 3-4. the training side once per training combination, then every test combination
    combinations = list(itertools.product(range(n), repeat=len(training)))
    tasks = [(thetas, [pools[e][v][c] for e, c in zip(training, combination, strict=True)],
              [pools[e][v] for e in test], proxy, sizes, settings.min_proxy_fraction)
             for v in range(variants) for combination in combinations]
    screened = parallel_map(screen_training_combination, tasks)
    screen, summaries = [], {}
    for (v, combination), rows in zip(itertools.product(range(variants), combinations),
                                      screened, strict=True):
        for row in rows:
            choice = [0] * len(environments)
            for e, c in zip(training, combination, strict=True):
                choice[e] = c
            for e, c in zip(test, row.pop("test_combination"), strict=True):
                choice[e] = c
            screen.append({"scene_set": choice, "perturbation": v, **row})
            summary = summaries.setdefault(tuple(choice), [0, 0, np.inf])
            summary[0] += bool(row["passed"])
            summary[1] += row["n_qualifying"] if row["passed"] else 0
            summary[2] = min(summary[2], row["proxy_count"])
    order = sorted(summaries, key=lambda choice: (*(-v for v in summaries[choice]), choice))
    finalists = order[:settings.n_finalists]

    # 5. perturbed copies of the finalists
    perturbed = []
    for choice in finalists:
        for _ in range(settings.n_perturbations):
            perturbed.append([perturb(candidates[e][c], settings.perturbation, rng)
                              for e, c in enumerate(choice)])
    flat = [env for scene in perturbed for env in scene]
    optima = parallel_map(optimize_design, [(env, optimizer, largest) for env in flat])
    perturbed_pools = [nested_pools(env, optimizer, raw, sizes)
                       for env, raw in zip(flat, optima, strict=True)]
    k = len(environments)
    evaluations = parallel_map(evaluate_scene_set, [
        (thetas, perturbed_pools[i * k:(i + 1) * k], training, test, proxy, sizes,
         settings.min_proxy_fraction) for i in range(len(perturbed))])

    # 6. the finalist that passes most often
    robustness, finalist_rows = [], []
    m = settings.n_perturbations
    for f, choice in enumerate(finalists):
        unperturbed = evaluate_scene_set(thetas, [pools[e][0][c] for e, c in enumerate(choice)],
                                         training, test, proxy, sizes,
                                         settings.min_proxy_fraction)
        runs = [unperturbed, *evaluations[f * m:(f + 1) * m]]
        scenes = [[candidates[e][c] for e, c in enumerate(choice)], *perturbed[f * m:(f + 1) * m]]
        for p, (rows, scene) in enumerate(zip(runs, scenes, strict=True)):
            moves = {f"{env.name}_move": float(np.max(np.abs(np.r_[
                env.table_height - candidates[e][choice[e]].table_height,
                env.human_position - candidates[e][choice[e]].human_position])))
                for e, env in enumerate(scene)}
            robustness.extend({"finalist": f, "scene_set": list(choice), "perturbation": p,
                               **moves, **row} for row in rows)
        outcomes = [row["passed"] for rows in runs for row in rows]
        finalist_rows.append({
            "finalist": f, "scene_set": list(choice),
            "pass_rate": float(np.mean(outcomes)), "all_passed": bool(all(outcomes)),
            "smallest_proxy_count": min(row["proxy_count"] for row in unperturbed),
            "smallest_proxy_count_perturbed": min(row["proxy_count"] for rows in runs
                                                  for row in rows),
        })
    best = min(finalist_rows, key=lambda row: (-row["pass_rate"], -row["smallest_proxy_count"],
                                               row["finalist"]))
    chosen = [candidates[e][c] for e, c in enumerate(best["scene_set"])]
    for row in finalist_rows:
        row["chosen"] = row["finalist"] == best["finalist"]
    return SceneSearch(environments=chosen, passed=best["all_passed"],
                       candidates=candidate_rows, screen=screen, robustness=robustness,
                       finalists=finalist_rows)
