"""rrc's information gain on INQUIRE's full candidate set, by the kernels of its query families.

With ``candidate_sets: [full]`` rrc scores a correction of every one of the sample's ``n``
trajectories and a binary label of every one (:func:`pipelines.linear_domain.candidates`).
Each correction query is its own choice set, so :class:`rrc.InformationGain` computes ``n``
softmaxes over ``n - 1`` choices, and each binary label the quantile of its own copy of the
sample. :class:`FullSetGain` gives the same gains (``np.allclose`` at ``rtol=1e-10``; the
binary labels' to the last bit) from one table of values per selection:

- a correction read as a choice out of the sample without the shown trajectory (``sample``):
  :func:`rrc.selection.kernels.leave_one_out.leave_one_out_gains`, every shown trajectory at
  once;
- a correction read as "better than the shown one" (``pairwise``, :class:`BetterThanShown`):
  :func:`rrc.selection.kernels.leave_one_out.better_than_shown_gains`;
- a binary label read as INQUIRE reads it (``binary: set_valued``, "this one" or "one of the
  others"): :func:`rrc.selection.kernels.leave_one_out.shown_or_rest_gains`;
- a binary label against the sample's 0.75 quantile (``binary: threshold``): every label of a
  batch has the same references, so each reward's threshold is computed once and the rating
  model reads ``[the rated value, threshold, threshold]`` (the quantile of two equal references
  is that threshold, exactly).

The gains of every shown trajectory are computed at the first batch of a family and kept for
the selection's other batches (:data:`pipelines.linear_domain.CHUNK` queries each). Any other
batch (the comparisons, which :class:`rrc.InformationGain` already scores pair by pair in
closed form with single-precision bounds) goes through
:class:`rrc.InformationGain` unchanged.

Examples
--------
>>> import numpy as np
>>> import rrc
>>> from pipelines.linear_domain.full_set import FullSetGain
>>> from rrc.selection.kernels.leave_one_out import leave_one_out_choices
>>> rng = np.random.default_rng(0)
>>> sample, rewards = rng.normal(size=(30, 4)), rng.normal(size=(20, 4))
>>> batch = rrc.QueryBatch("correction", leave_one_out_choices(30), sample, 5.0)
>>> values, weights = batch.values(rewards), np.full(20, 1 / 20)
>>> fast = FullSetGain()(batch, values, weights)
>>> bool(np.allclose(fast, rrc.InformationGain()(batch, values, weights), rtol=1e-10, atol=1e-13))
True
"""

from __future__ import annotations

import numpy as np

import rrc
from pipelines.linear_domain.teachers import BetterThanShown
from rrc.answers import CHOICE, Ordinal, SetValued
from rrc.selection.kernels.leave_one_out import (
    better_than_shown_gains,
    leave_one_out_gains,
    shown_items,
    shown_or_rest_gains,
)

__all__ = ["FullSetGain", "best_full_query"]

_KERNELS = {"sample": leave_one_out_gains, "pairwise": better_than_shown_gains,
            "set_valued": shown_or_rest_gains}
"""The kernel of each query family, all its shown items at once."""


class FullSetGain(rrc.InformationGain):
    """:class:`rrc.InformationGain`, with the full set's query families scored by their kernels
    (module docstring); exact, no ``min_weight``."""

    name = "information_gain"

    def __init__(self):
        super().__init__()
        self._kept: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}

    def start(self, batches) -> None:
        self._kept = {}

    def _family_gains(self, family: str, values: np.ndarray, weights: np.ndarray,
                      beta: float) -> np.ndarray:
        """The gains of every shown item of ``family``, once per values table."""
        key = (family, id(values), beta)
        kept = self._kept.get(key)
        if kept is None or kept[0] is not values:  # the table itself, not a reused id
            kernel = _KERNELS[family]
            kept = (values, kernel(values, weights, beta))
            self._kept[key] = kept
        return kept[1]

    def __call__(self, batch: rrc.QueryBatch, values: np.ndarray,
                 weights: np.ndarray) -> np.ndarray:
        n = len(batch.groundings)
        if batch.kind == "correction" and batch.model == CHOICE:
            shown = shown_items(batch.choices, n)
            if shown is not None and n >= 3:
                return self._family_gains("sample", values, weights, batch.beta)[shown]
        for model, family in ((BetterThanShown(), "pairwise"),
                              (SetValued.first_or_rest(n), "set_valued")):
            if batch.model == model and type(batch.model) is type(model):
                shown = shown_items(batch.choices, n, shown_first=True)
                if shown is not None:
                    return self._family_gains(family, values, weights, batch.beta)[shown]
        if type(batch.model) is Ordinal and len(batch.model.quantiles) == 1:
            references = batch.choices[:, 1:]
            if (references == references[:1]).all():
                return self._shared_reference_gains(batch, values, weights)
        return super().__call__(batch, values, weights)

    @staticmethod
    def _shared_reference_gains(batch: rrc.QueryBatch, values: np.ndarray,
                                weights: np.ndarray) -> np.ndarray:
        """A one-threshold rating of each query's first choice, every query with the same
        references: the threshold of each reward once, the model on ``[z, t, t]``."""
        references = values[:, batch.choices[0, 1:]]                  # [reward, reference]
        threshold = np.quantile(references, batch.model.quantiles[0], axis=-1)
        rated = values[:, batch.choices[:, 0]]                        # [reward, query]
        repeated = np.broadcast_to(threshold[:, None], rated.shape)
        compact = np.stack([rated, repeated, repeated], axis=-1)
        log_p = batch.model.log_probabilities(compact, batch.beta)   # [reward, query, level]
        return rrc.selection.information_gain(log_p, weights)


def _most_gain(batch: rrc.QueryBatch) -> float:
    """The largest information gain any query of ``batch`` can have: the log of its answers."""
    return float(np.log(batch.model.n_answers(batch.choices.shape[1])))


def best_full_query(batches, belief, scorer: FullSetGain) -> rrc.ScoredQuery:
    """``rrc.best_query(batches, belief, scorer)``, the batches that cannot win left unscored.

    A query's information gain is at most the log of its number of answers: ``log 2`` for a
    comparison or a binary label, ``log 999`` for a correction out of the sample. The batches
    of the largest such bound (the corrections) are scored first; every other batch is scored
    only when its bound reaches their best gain, and then wins a tie, as it comes before them
    in :func:`pipelines.linear_domain.candidates` (``best_query``'s ties go to the earlier).
    The choice is ``best_query``'s over all the batches.
    """
    bounds = [_most_gain(batch) for batch in batches]
    top = max(bounds)
    first = [batch for batch, bound in zip(batches, bounds, strict=True) if bound == top]
    rest = [(batch, bound) for batch, bound in zip(batches, bounds, strict=True) if bound < top]
    if not rest:
        return rrc.best_query(batches, belief, scorer)
    best = rrc.best_query(first, belief, scorer)
    contenders = [batch for batch, bound in rest if bound >= best.score]
    if not contenders:
        return best
    positions = {id(batch): index for index, batch in enumerate(batches)}
    if max(positions[id(b)] for b in contenders) > min(positions[id(b)] for b in first):
        raise ValueError("batches: got a batch of a smaller bound after the largest; allowed: "
                         "the largest bound's batches last (their ties go to the others)")
    other = rrc.best_query(contenders, belief, scorer)
    return other if other.score >= best.score else best
