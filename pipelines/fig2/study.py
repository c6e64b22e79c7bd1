"""The Figure 2 case study: proxy reward, improvement and comparison as hard constraints.

Everything here works on plain arrays, after the pools are built (``rrc.envs.arm.planning``):

- ``thetas[theta, feature]``: the reward space, cost weights on the octant (reward ``-theta``,
  D-2);
- ``pool_features[env][trajectory, feature]``: the pooled trajectories of each environment;
- ``choices[env, theta]``: the pool index of ``xi(theta)`` in each environment;
- masks ``[theta]``: feasible sets.

The feedback is read in the constraint interpretation (beta = +inf of Eq. 1, Appendix B):

- proxy reward (in every training environment e), the chosen proxy's trajectory must be the
  best of all proxies' trajectories:
  ``F_proxy = {theta : theta . phi(xi_proxy^(e)) <= theta . phi(xi_theta'^(e)) for all theta'}``;
- improvement: ``theta . phi(xi_improved) <= theta . phi(xi_R)``;
- comparison: ``theta . phi(xi_preferred) <= theta . phi(xi_rejected)``.

D-5: the nominal trajectory ``xi_R`` and the compared pair are picked from the training
environments' pools as the query that best splits the current feasible set: the nominal
minimizes the expected number of thetas kept (the expectation over the feasible thetas, each
answering as the human would), the pair minimizes the worst-case number kept.

The simulated human answers for theta*: the comparison by the lower cost; the improvement of
``xi_R`` is the pooled trajectory nearest to ``xi_R`` in joint space among those theta* prefers
(``planning.minimal_improvements``). Improving to theta*'s optimal trajectory would teach
nothing here: after the proxy every feasible theta already plans that trajectory in the training
environments, so the constraint would keep them all.

D-1: theta* is chosen by :func:`search_true_theta` among the thetas whose trajectories in the
training environments are the proxy's (so the proxy "works" there) but differ from the proxy's in
some test environment; among them only those for which the three stages end with every feasible
theta planning theta*'s trajectory in all environments, each stage shrinking the set, qualify.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rrc.belief import FeasibleSet
from rrc.envs.arm.planning import improvements_from_costs, minimal_improvements, plan
from rrc.feedback import Feedback
from rrc.learning import RationalHuman, active_learning
from rrc.selection import HardVolumeRemoval, QueryBatch, ScoredQuery, best_query

STAGES = ("proxy", "improvement", "comparison")


def planned_choices(thetas: np.ndarray, pool_features: list[np.ndarray]) -> np.ndarray:
    """``choices[env, theta]``: the pool index of ``xi(theta)`` in every environment."""
    return np.stack([plan(thetas, features) for features in pool_features])


class PoolEnvironment:
    """The ``rrc.feedback.FeedbackEnvironment`` of one pool: trajectories are pool indices.

    ``optimal_trajectory(reward)`` plans for the cost weights ``-reward`` (D-2).
    """

    def __init__(self, pool_features: np.ndarray):
        self.pool_features = np.asarray(pool_features, dtype=float)

    def trajectory_features(self, trajectory: int) -> np.ndarray:
        return self.pool_features[trajectory]

    def optimal_trajectory(self, reward: np.ndarray) -> int:
        return int(plan(-np.asarray(reward), self.pool_features)[0])


def proxy_mask(
    thetas: np.ndarray, training_features: list[np.ndarray], proxy: np.ndarray
) -> np.ndarray:
    """``F_proxy``: the choice set is every theta of the space plus the proxy itself.

    One proxy-reward feedback per training environment (independent evidence, Eq. 6).

    Parameters
    ----------
    training_features : list of arrays (trajectory, feature)
        The pools of the training environments.
    proxy : array (feature,)
        The proxy weights the designer chose (normalized, D-4).
    """
    proxies = np.vstack([thetas, proxy])
    mask = np.ones(len(thetas), dtype=bool)
    for features in training_features:
        feedback = Feedback.proxy_reward(
            PoolEnvironment(features), -proxies, answer=len(proxies) - 1, beta=np.inf
        )
        # the constraint as a mask: F_proxy may be empty, which the search reports
        mask &= feedback.log_likelihood(-thetas, beta=np.inf) > -np.inf
    return mask


class MinimalEdit:
    """The human's improvement (the answer model of the improvement queries): the pooled
    trajectory nearest to ``xi_R`` in joint space among those of strictly lower cost
    (``planning.improvements_from_costs``), in each environment's pool.

    A :class:`rrc.selection.HardVolumeRemoval` ``improvement`` model: called with an
    improvement batch (whose ``source`` is its environment) and ``values[theta, trajectory]``
    (rewards ``-theta``, D-2), it gives ``improved[theta, trajectory]``.
    """

    def __init__(self, distances: list[np.ndarray]):
        self.distances = distances

    def __call__(self, batch: QueryBatch, values: np.ndarray) -> np.ndarray:
        return improvements_from_costs(-values, self.distances[batch.source]).T


def improvement_query(study: Study, feasible: np.ndarray) -> ScoredQuery:
    """D-5: the nominal trajectory, over the training environments, whose improvement is
    expected to keep the fewest thetas of ``feasible`` (volume removal, each feasible theta
    answering as the human would, :class:`MinimalEdit`)."""
    batches = [QueryBatch.improvements(study.pool_features[e], beta=np.inf, source=e)
               for e in study.training]
    scorer = HardVolumeRemoval(improvement=MinimalEdit(study.distances))
    return best_query(batches, study.feasible_set(feasible), scorer)


def comparison_query(study: Study, feasible: np.ndarray) -> ScoredQuery:
    """D-5: the pair, over the training environments, with the smallest worst-case number of
    thetas of ``feasible`` kept (volume removal)."""
    batches = [QueryBatch.comparisons(study.pool_features[e], beta=np.inf, source=e)
               for e in study.training]
    return best_query(batches, study.feasible_set(feasible), HardVolumeRemoval())


def answer_improvement(query: Feedback, study: Study, true_index: int) -> Feedback:
    """The simulated human returns theta*'s minimal improvement of ``xi_R`` (the query's last
    choice): the improvement feedback ``C = {xi_improved, xi_R}``."""
    robot = query.shown[-1]
    improved = minimal_improvements(study.thetas[[true_index]], study.pool_features[query.source],
                                    study.distances[query.source])
    return query.answered(int(improved[robot, 0]))


@dataclass(frozen=True)
class Study:
    """Everything the stages need once the pools are built (see the module docstring).

    Attributes
    ----------
    thetas : array (theta, 3)
    pool_features : list of arrays (trajectory, 3), one per environment
    choices : int array (env, theta)
    distances : list of arrays (trajectory, trajectory), joint-space distances per env
    training, test : tuples of environment indices
    proxy : array (3,), the normalized proxy (D-4)
    """

    thetas: np.ndarray
    pool_features: list
    choices: np.ndarray
    distances: list
    training: tuple
    test: tuple
    proxy: np.ndarray

    def proxy_choices(self) -> np.ndarray:
        """Pool index of the proxy's planned trajectory in every environment, ``[env]``."""
        return np.array([plan(self.proxy, features)[0] for features in self.pool_features])

    def feasible_set(self, mask: np.ndarray) -> FeasibleSet:
        """The feasible set of ``mask[theta]`` over the rewards ``-theta`` (D-2)."""
        return FeasibleSet(np.asarray(mask, dtype=bool), -self.thetas)


@dataclass
class StudyResult:
    """The stages for one theta*: the feasible masks, and the improvement and the comparison
    as answered feedback (``source``: the environment, ``shown``: pool indices) with the
    volume-removal score each was chosen by (minus the number of thetas it was expected to
    keep)."""

    true_index: int
    masks: dict[str, np.ndarray] = field(default_factory=dict)
    feedback: list[Feedback] = field(default_factory=list)
    scores: list[float] = field(default_factory=list)


def proxy_stage(study: Study) -> np.ndarray:
    """F_proxy for ``study``'s proxy over its training environments, ``mask[theta]``."""
    training_features = [study.pool_features[e] for e in study.training]
    return proxy_mask(study.thetas, training_features, study.proxy)


def run_stages(study: Study, true_index: int, proxy_feasible: np.ndarray | None = None,
               improvement: ScoredQuery | None = None,
               comparisons: dict | None = None) -> StudyResult:
    """Proxy, then improvement, then comparison, the human answering for ``thetas[true_index]``.

    The improvement and the comparison are two iterations of the library's active learning
    loop (:func:`rrc.learning.active_learning`) on the feasible set, starting from F_proxy.
    ``proxy_feasible`` and ``improvement`` (the improvement query) do not depend on theta*, and
    ``comparisons`` (the comparison queries keyed by the improvement's answer, filled on the
    way) depend on it only through the improvement: a search over theta* passes them to reuse
    the selections.
    """
    result = StudyResult(true_index)
    feasible = proxy_stage(study) if proxy_feasible is None else proxy_feasible
    result.masks["proxy"] = feasible
    if improvement is None:
        improvement = improvement_query(study, feasible)
    cache = {} if comparisons is None else comparisons

    def select(current: FeasibleSet) -> ScoredQuery:
        if not run_feedback:
            return improvement
        improved = run_feedback[0].shown[0]
        if improved not in cache:
            cache[improved] = comparison_query(study, current.mask)
        return cache[improved]

    def respond(query: Feedback) -> Feedback:
        if query.kind == "improvement":
            answered = answer_improvement(query, study, true_index)
        else:
            answered = RationalHuman(-study.thetas[true_index])(query)
        run_feedback.append(answered)
        return answered

    run_feedback: list[Feedback] = []
    run = active_learning(study.feasible_set(feasible), select, respond, iterations=2)
    result.masks["improvement"] = run.beliefs[1].mask
    result.masks["comparison"] = run.beliefs[2].mask
    result.feedback = run.feedback
    result.scores = [record["score"] for record in run.records[1:]]
    return result


def all_plan_like(choices: np.ndarray, mask: np.ndarray, true_index: int) -> bool:
    """Whether every theta in ``mask`` plans theta*'s trajectory in every environment."""
    return bool(np.all(choices[:, mask] == choices[:, [true_index]]))


def proxy_regrets(study: Study, environments) -> np.ndarray:
    """``regrets[theta]``: the regret of the proxy's planned trajectory under each theta taken as
    theta*, summed over ``environments`` (a cost difference, >= 0)."""
    proxy_choices = study.proxy_choices()
    total = np.zeros(len(study.thetas))
    for e in environments:
        features = study.pool_features[e]
        gap = features[proxy_choices[e]] - features[study.choices[e]]  # [theta, feature]
        total += np.sum(gap * study.thetas, axis=1)
    return total


def d1_candidates(study: Study, proxy_feasible: np.ndarray) -> np.ndarray:
    """D-1: the thetas in F_proxy whose planned trajectories are the proxy's in every training
    environment and differ from the proxy's in at least one test environment, ``mask[theta]``."""
    same = study.choices == study.proxy_choices()[:, None]  # [env, theta]
    training, test = list(study.training), list(study.test)
    return proxy_feasible & same[training].all(axis=0) & ~same[test].all(axis=0)


@dataclass(frozen=True)
class Search:
    """The outcome of :func:`search_true_theta`.

    ``candidates`` holds one entry per D-1 candidate (arrays of equal length): the theta index,
    the stage counts, whether the stages shrink the set, whether the comparison ends with
    theta*'s trajectories everywhere, and the proxy's summed test regret under it.
    """

    true_index: int
    passed: bool
    candidates: dict


def search_true_theta(study: Study) -> Search:
    """D-1 with the stages: pick theta* so that the whole case study holds for it.

    Among the D-1 candidates, those for which each stage strictly shrinks the set and the
    comparison leaves only thetas planning theta*'s trajectories in all environments qualify. Of
    these, the ones for which the improvement alone still leaves several trajectories in some
    environment come first (each feedback is then needed, as in the paper's story), then the
    largest proxy regret in the test environments (the proxy's failure is the most visible),
    then the lowest index. Without a qualifying candidate the best partial one is returned
    (ranked by the conditions met first) with ``passed=False``, so the claims report the failure
    instead of the run hiding it.
    """
    proxy_feasible = proxy_stage(study)
    if not proxy_feasible.any():  # no theta plans the proxy's trajectories: nothing to search
        empty = np.zeros(0, dtype=int)
        keys = ("theta_index", "proxy_count", "improvement_count", "comparison_count",
                "shrinks", "all_true_trajectories", "improvement_leaves_several",
                "proxy_test_regret")
        return Search(true_index=-1, passed=False, candidates={key: empty for key in keys})
    candidates = np.flatnonzero(d1_candidates(study, proxy_feasible))
    if candidates.size == 0:
        candidates = np.flatnonzero(proxy_feasible)
    improvement = improvement_query(study, proxy_feasible)
    comparisons: dict = {}
    counts, finals, ambiguous = [], [], []
    for index in candidates:  # the selections are shared through the caches
        result = run_stages(study, int(index), proxy_feasible, improvement, comparisons)
        counts.append([int(result.masks[s].sum()) for s in STAGES])
        finals.append(all_plan_like(study.choices, result.masks["comparison"], int(index)))
        ambiguous.append(not all_plan_like(study.choices, result.masks["improvement"],
                                           int(index)))
    counts = np.array(counts, dtype=int).reshape(-1, len(STAGES))
    shrinks = np.all(counts[:, :-1] > counts[:, 1:], axis=1)
    finals = np.array(finals, dtype=bool)
    ambiguous = np.array(ambiguous, dtype=bool)
    regret = proxy_regrets(study, study.test)[candidates]
    rank = np.lexsort((candidates, -regret, ~ambiguous, -(shrinks.astype(int) + finals)))
    best = int(rank[0]) if candidates.size else -1
    return Search(
        true_index=int(candidates[best]) if candidates.size else -1,
        passed=bool(candidates.size and shrinks[best] and finals[best]),
        candidates={
            "theta_index": candidates, "proxy_count": counts[:, 0],
            "improvement_count": counts[:, 1], "comparison_count": counts[:, 2],
            "shrinks": shrinks, "all_true_trajectories": finals,
            "improvement_leaves_several": ambiguous, "proxy_test_regret": regret,
        },
    )
