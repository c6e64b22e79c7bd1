"""Batch selection: k queries asked at once, :func:`best_queries`.

The k answers of a batch are independent given the reward, so the batch's information is the
mutual information of the reward and all the answers,

    I(r; c_1, ..., c_k) = H(c_1, ..., c_k) - sum_q E_r H(c_q | r),

which the chain rule splits into conditional gains ``I(r; c_t | c_1 .. c_{t-1})``. The
conditional gain of a query is its information gain under the posterior after each
combination ``a`` of the earlier answers, weighted by that combination's probability:
``sum_a P(a) I_{b(. | a)}(r; c_t)``.

Two methods:

- ``"greedy"`` (the default): the query with the largest *conditional* score given the ones
  chosen so far, k times. The conditioning is exact: every combination of the earlier
  answers is enumerated (``prod_q |answers_q|`` of them, e.g. 2^(k-1) for comparisons) and
  the scorer scores every candidate under each combination's posterior. Beyond
  ``max_combinations`` only the most probable combinations are kept (renormalized), an
  approximation. With :class:`rrc.selection.InformationGain` the scores are the conditional
  gains and their sum is the batch's joint gain (:func:`batch_information_gain`); a query
  that repeats a chosen one gains nothing more. An optional ``diversity`` term subtracts
  ``diversity`` times the largest similarity of a candidate to a chosen query
  (:func:`query_similarity`).
- ``"dpp"``: a determinantal point process over the ``pool`` best candidates by marginal
  score, ``L = diag(q) S diag(q)`` with ``S`` the query similarity and the quality
  ``q = exp(score / temperature)``; the batch is its greedy MAP (Chen, Zhang & Zhou,
  NeurIPS 2018), which maximizes ``2 sum score / temperature + log det S``: informative
  queries that ask about different directions (Biyik, Wang, Anari & Sadigh, "Batch active
  learning using determinantal point processes", 2019).

Biyik & Sadigh ("Batch active preference-based learning of reward functions", CoRL 2018)
select among the top candidates by marginal gain with a diversity method on the feature
difference ``phi(xi_A) - phi(xi_B)``; BoTorch's qEUBO (Astudillo et al., AISTATS 2023)
instead optimizes one query of q > 2 choices jointly (:class:`OptimizedCandidates` with
``size=q``).

The similarity of two queries: each query asks about the span ``U`` of its choices' features
minus their mean (the directions of reward its answer depends on; a comparison's span is the
line of ``phi_A - phi_B``), and ``S = ||U_a^T U_b||_F^2 / sqrt(rank_a rank_b)``, the mean
squared cosine of their principal angles: 1 for queries along the same directions, 0 for
orthogonal ones, positive semi-definite.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping

import numpy as np

from rrc import answers
from rrc._checks import check_integer
from rrc.selection.best import (
    ScoredQuery,
    _batches,
    _check_scorer,
    _cost,
    _first_informative,
    _objective,
    best_query,
)

__all__ = ["SELECTION_METHODS", "best_queries", "batch_information_gain", "query_similarity"]

SELECTION_METHODS = ("greedy", "dpp")
_RANK_TOLERANCE = 1e-10


def query_similarity(first: np.ndarray, second: np.ndarray) -> float:
    """How alike two queries are: the mean squared cosine of the principal angles between the
    spans of their centered choice features (see the module docstring), in [0, 1].

    Parameters
    ----------
    first, second : ndarray, shape (choice, feature)
        The queries' choice features (``Feedback.choice_features``).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.selection import query_similarity
    >>> along_x = np.array([[0.0, 0.0], [1.0, 0.0]])
    >>> round(query_similarity(along_x, along_x + 3.0), 6)
    1.0
    >>> round(query_similarity(along_x, along_x[:, ::-1]), 6)
    0.0
    """
    (basis_a,), (rank_a,) = _bases(np.asarray(first, dtype=float)[None])
    (basis_b,), (rank_b,) = _bases(np.asarray(second, dtype=float)[None])
    if not rank_a or not rank_b:
        return 0.0
    return float(np.square(basis_a @ basis_b.T).sum() / np.sqrt(rank_a * rank_b))


def _bases(choice_features: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal bases of the centered spans, ``bases[query, direction, feature]`` (rows
    beyond a query's rank are 0), and ``ranks[query]``."""
    centered = choice_features - choice_features.mean(axis=1, keepdims=True)
    if centered.shape[1] == 2:  # a comparison: the line of phi_A - phi_B
        direction = centered[:, :1] - centered[:, 1:]
        norms = np.linalg.norm(direction, axis=2, keepdims=True)
        scale = max(1.0, float(np.abs(choice_features).max(initial=0.0)))
        ranks = (norms[:, 0, 0] > _RANK_TOLERANCE * scale).astype(int)
        return np.where(norms > 0, direction / np.where(norms > 0, norms, 1.0), 0.0) * (
            ranks[:, None, None]), ranks
    _, singular, rows = np.linalg.svd(centered, full_matrices=False)
    tolerance = _RANK_TOLERANCE * max(1.0, float(singular.max(initial=0.0)))
    kept = singular > tolerance
    return rows * kept[..., None], kept.sum(axis=1)


def _similarities(bases: np.ndarray, ranks: np.ndarray, basis: np.ndarray,
                  rank: int) -> np.ndarray:
    """``S[query]`` of every query (``bases``, ``ranks``) to one (``basis``, ``rank``)."""
    if not rank:
        return np.zeros(len(bases))
    overlap = np.square(np.einsum("qaf,bf->qab", bases, basis)).sum(axis=(1, 2))
    return overlap / np.sqrt(np.maximum(ranks, 1) * rank)


class _Selection:
    """The candidates' batches scored under a belief, conditioned on the answers of the
    queries chosen so far (``log_joint[reward, answer combination]``)."""

    def __init__(self, candidates, belief, scorer, costs, cost_mode, max_combinations):
        _check_scorer(scorer)
        self.entries = [(batch, members) for batch, members in _batches(candidates)
                        if len(batch)]
        kept, self.weights = scorer.support(belief)
        support = belief.rewards[kept]
        self.values = [batch.values(support) for batch, _ in self.entries]
        self.scorer, self.costs, self.cost_mode = scorer, costs, cost_mode
        self.max_combinations = max_combinations
        self.log_joint = np.zeros((len(self.weights), 1))
        self.chosen: list[tuple[int, int]] = []

    def query(self, entry: int, row: int):
        batch, members = self.entries[entry]
        return batch[row] if members is None else members[row]

    def _posteriors(self):
        """``(probability[combination], weights[combination, reward])`` of the answers so
        far (one combination, the belief itself, before any)."""
        if not self.chosen:
            return np.ones(1), self.weights[None]
        joint = self.weights[:, None] * np.exp(self.log_joint)  # [reward, combination]
        probability = joint.sum(axis=0)
        possible = probability > 0
        return probability[possible] / probability[possible].sum(), (
            joint[:, possible] / probability[possible]).T

    def objectives(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """``(objective[query], score[query])`` of every batch, conditional on the answers
        so far (chosen queries excluded)."""
        probability, posteriors = self._posteriors()
        self.scorer.start([batch for batch, _ in self.entries])
        result = []
        for entry, (batch, _) in enumerate(self.entries):
            scores = np.zeros(len(batch))
            for mass, weights in zip(probability, posteriors, strict=True):
                keep = weights > 0
                values = self.values[entry] if keep.all() else self.values[entry][keep]
                term = np.asarray(self.scorer(batch, values, weights[keep]), dtype=float)
                scores = term if len(probability) == 1 else scores + mass * term
            objective = _objective(scores, _cost(self.costs, batch.kind), self.cost_mode,
                                   self.scorer, batch.kind)
            for chosen_entry, row in self.chosen:
                if chosen_entry == entry:
                    objective[row] = -np.inf
            result.append((objective, scores))
        return result

    def best(self, objectives, penalties=None) -> tuple[int, int] | None:
        """The (batch, row) with the largest informative objective (the earlier on ties)."""
        best = None
        for entry, (objective, _) in enumerate(objectives):
            if penalties is not None:
                objective = objective - penalties[entry]
            batch = self.entries[entry][0]
            top = _first_informative(objective, self.values[entry], batch.choices)
            if top is not None and (best is None or objective[top] > best[0]):
                best = (objective[top], entry, top)
        return None if best is None else best[1:]

    def choose(self, entry: int, row: int) -> None:
        """Condition on the answer of (batch, row): every combination times every answer,
        the most probable ``max_combinations`` kept."""
        batch = self.entries[entry][0]
        answer_log = answers.log_probabilities(batch.model,
                                               self.values[entry][:, batch.choices[row]],
                                               batch.beta)  # [reward, answer]
        log_joint = (self.log_joint[:, :, None] + answer_log[:, None, :]).reshape(
            len(self.weights), -1)
        if log_joint.shape[1] > self.max_combinations:
            probability = self.weights @ np.exp(log_joint)
            keep = np.sort(np.argsort(-probability, kind="stable")[: self.max_combinations])
            log_joint = log_joint[:, keep]
        self.log_joint = log_joint
        self.chosen.append((entry, row))


def _check_arguments(k, method, diversity, max_combinations) -> None:
    check_integer(k, "k", 1)
    if method not in SELECTION_METHODS:
        raise ValueError(f"method: got {method!r}; allowed: {', '.join(SELECTION_METHODS)}")
    if isinstance(diversity, bool) or not (isinstance(diversity, numbers.Real)
                                           and np.isfinite(float(diversity))
                                           and float(diversity) >= 0):
        raise ValueError(f"diversity: got {diversity!r}; allowed: a finite number >= 0")
    check_integer(max_combinations, "max_combinations", 1)


def _all_bases(selection: _Selection) -> list[tuple[np.ndarray, np.ndarray]]:
    return [_bases(batch.groundings[batch.choices]) for batch, _ in selection.entries]


def _greedy(selection: _Selection, k: int, diversity: float) -> list[ScoredQuery]:
    bases = _all_bases(selection) if diversity > 0 else None
    closest = None  # [batch][query]: the largest similarity to a chosen query
    chosen: list[ScoredQuery] = []
    for _ in range(k):
        objectives = selection.objectives()
        penalties = None if closest is None else [diversity * near for near in closest]
        top = selection.best(objectives, penalties)
        if top is None:
            break
        entry, row = top
        chosen.append(ScoredQuery(selection.query(entry, row), float(objectives[entry][1][row])))
        selection.choose(entry, row)
        if bases is not None:
            basis, rank = bases[entry][0][row], int(bases[entry][1][row])
            similar = [_similarities(b, r, basis, rank) for b, r in bases]
            closest = similar if closest is None else [
                np.maximum(near, new) for near, new in zip(closest, similar, strict=True)]
    return chosen


def _pool(selection: _Selection, size: int) -> list[tuple[float, int, int]]:
    """The ``size`` best informative candidates by marginal objective, best first."""
    objectives = selection.objectives()
    pooled: list[tuple[float, int, int]] = []
    masked = [objective.copy() for objective, _ in objectives]
    while len(pooled) < size:
        top = selection.best([(objective, None) for objective in masked])
        if top is None:
            break
        pooled.append((float(masked[top[0]][top[1]]), *top))
        masked[top[0]][top[1]] = -np.inf
    return pooled


def _dpp(selection: _Selection, k: int, pool_size: int, temperature) -> list[ScoredQuery]:
    """Greedy MAP of the DPP over the pool (incremental Cholesky, Chen et al. 2018)."""
    pooled = _pool(selection, pool_size)
    if not pooled:
        return []
    objective = np.array([item[0] for item in pooled])
    spread = float(objective.max() - objective.min())
    tau = temperature if temperature is not None else (spread if spread > 0 else 1.0)
    features = [selection.entries[e][0].groundings[selection.entries[e][0].choices[r]]
                for _, e, r in pooled]
    similarity = np.array([[query_similarity(a, b) for b in features] for a in features])
    quality = np.exp((objective - objective.max()) / tau)
    kernel = quality[:, None] * similarity * quality[None, :]
    picks = _greedy_map(kernel, min(k, len(pooled)))
    return _conditional_scores(selection, [pooled[i][1:] for i in picks])


def _greedy_map(kernel: np.ndarray, k: int) -> list[int]:
    """Indices maximizing ``log det kernel[S, S]`` greedily; once no item adds volume, the
    rest in pool order."""
    n = len(kernel)
    residual = np.diag(kernel).copy()
    factors = np.zeros((k, n))
    picks: list[int] = []
    for step in range(k):
        gains = np.where(np.isin(np.arange(n), picks), -np.inf, residual)
        best = int(np.argmax(gains))
        if gains[best] <= 1e-12 * max(1.0, float(np.diag(kernel).max())):
            picks += [i for i in range(n) if i not in picks][: k - len(picks)]
            break
        picks.append(best)
        row = (kernel[best] - factors[:step].T @ factors[:step, best]) / np.sqrt(gains[best])
        factors[step] = row
        residual -= np.square(row)
    return picks


def _conditional_scores(selection: _Selection, picks) -> list[ScoredQuery]:
    chosen = []
    for entry, row in picks:
        scores = selection.objectives()[entry][1]
        chosen.append(ScoredQuery(selection.query(entry, row), float(scores[row])))
        selection.choose(entry, row)
    return chosen


def best_queries(
    candidates,
    belief,
    scorer,
    k: int,
    *,
    method: str = "greedy",
    diversity: float = 0.0,
    pool: int | None = None,
    temperature: float | None = None,
    costs: Mapping[str, float] | None = None,
    cost_mode: str = "subtract",
    max_combinations: int = 4096,
) -> list[ScoredQuery]:
    """k queries to ask at once (see the module docstring).

    Parameters
    ----------
    candidates : sequence of Feedback or QueryBatch
        As :func:`rrc.selection.best_query` takes them.
    belief : a belief (:class:`rrc.belief.BeliefProtocol`)
    scorer : a :class:`rrc.selection.Scorer` instance
    k : int
        Queries in the batch (fewer when fewer candidates are informative).
    method : {"greedy", "dpp"}
    diversity : float
        ``"greedy"``: the weight of the similarity penalty (0: conditional scores alone).
    pool : int, optional
        ``"dpp"``: the candidates the DPP chooses among, the best by marginal score
        (default ``max(10 k, 50)``).
    temperature : float, optional
        ``"dpp"``: the quality ``exp(score / temperature)``; default the pool's score range.
    costs, cost_mode
        As :func:`rrc.selection.best_query`.
    max_combinations : int
        The answer combinations conditioned on exactly (more: the most probable ones).

    Returns
    -------
    list of ScoredQuery
        In the order chosen; each score is the query's score conditional on the answers of
        the earlier ones (for k = 1, exactly :func:`rrc.selection.best_query`'s).

    Examples
    --------
    Three candidates, the first two the same comparison: the batch of two asks the third.

    >>> import numpy as np
    >>> import rrc
    >>> from rrc.selection import best_queries
    >>> along_x = np.array([[1.0, 0.0], [-1.0, 0.0]])
    >>> along_y = np.array([[0.0, 0.8], [0.0, -0.8]])
    >>> candidates = [rrc.Feedback("comparison", along_x, beta=3.0),
    ...               rrc.Feedback("comparison", along_x.copy(), beta=3.0),
    ...               rrc.Feedback("comparison", along_y, beta=3.0)]
    >>> belief = rrc.GridBelief.uniform(rrc.circle(36))
    >>> batch = best_queries(candidates, belief, rrc.InformationGain(), 2)
    >>> [query.choice_features[0].tolist() for query, _ in batch]
    [[1.0, 0.0], [0.0, 0.8]]
    >>> bool(batch[1].score > best_queries(candidates[:2], belief, rrc.InformationGain(),
    ...                                    2)[1].score)        # the repeat adds less
    True
    """
    _check_arguments(k, method, diversity, max_combinations)
    if k == 1 and method == "greedy" and diversity == 0:
        return [best_query(candidates, belief, scorer, costs=costs, cost_mode=cost_mode)]
    selection = _Selection(candidates, belief, scorer, costs, cost_mode, max_combinations)
    if not selection.entries:
        raise ValueError("candidates: got none; allowed: at least one Feedback or QueryBatch")
    if method == "dpp":
        size = max(10 * k, 50) if pool is None else pool
        size = check_integer(size, "pool", k, allowed=f"an integer >= k ({k})")
        if temperature is not None and (
                isinstance(temperature, bool) or not isinstance(temperature, numbers.Real)
                or not (np.isfinite(temperature) and temperature > 0)):
            raise ValueError(f"temperature: got {temperature!r}; allowed: a number > 0")
        chosen = _dpp(selection, k, size, temperature)
    else:
        chosen = _greedy(selection, k, float(diversity))
    if not chosen:
        raise ValueError("candidates: none is informative (each has a single choice or choices "
                         "of the same value under every reward)")
    return chosen


def batch_information_gain(queries, belief, *, min_weight: float = 0.0,
                           max_combinations: int = 2**16) -> float:
    """The joint information gain ``I(r; c_1, ..., c_k)`` of queries asked together, in nats.

    Exact: every combination of answers is enumerated (at most ``max_combinations``), each
    query read by its own answer model and beta.

    Parameters
    ----------
    queries : sequence of unanswered Feedback
    belief : a belief (:class:`rrc.belief.BeliefProtocol`)
    min_weight : float
        The belief's support (as :class:`rrc.selection.InformationGain` takes it).

    Examples
    --------
    >>> import numpy as np
    >>> import rrc
    >>> from rrc.selection import batch_information_gain
    >>> query = rrc.Feedback("comparison", np.array([[1.0, 0.0], [-1.0, 0.0]]), beta=np.inf)
    >>> belief = rrc.GridBelief.uniform(rrc.circle(4)[[0, 2]])         # +x or -x
    >>> round(batch_information_gain([query], belief), 6), round(float(np.log(2)), 6)
    (0.693147, 0.693147)
    >>> round(batch_information_gain([query, query], belief), 6)   # the repeat adds nothing
    0.693147
    """
    kept, weights = belief.support(min_weight)
    support = belief.rewards[kept]
    log_joint = np.zeros((len(weights), 1))
    conditional = 0.0
    for query in queries:
        log_answers = query.log_probabilities(support)  # [reward, answer]
        answers = np.exp(log_answers)
        finite = np.maximum(log_answers, np.finfo(float).min)  # 0 log 0 = 0
        conditional -= float(weights @ (answers * finite).sum(axis=1))
        log_joint = (log_joint[:, :, None] + log_answers[:, None, :]).reshape(len(weights), -1)
        if log_joint.shape[1] > max_combinations:
            raise ValueError(f"queries: {log_joint.shape[1]} answer combinations; allowed: at "
                             f"most max_combinations={max_combinations}")
    marginal = weights @ np.exp(log_joint)
    positive = marginal[marginal > 0]
    return max(0.0, float(-(positive * np.log(positive)).sum()) - conditional)
