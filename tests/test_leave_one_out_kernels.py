"""The kernels of a correction (or a label) of every shown item of one set against the generic path.

The reference is what rrc's :class:`rrc.InformationGain` does with one query per shown item:
``query_gains`` of Eq. 1 over the set without the shown item, and ``information_gain`` of the
answer model's log-probabilities (INQUIRE's "better than the shown one", the set-valued "this
one or one of the others"). The kernels score every shown item at once and must agree to
``rtol=1e-10`` on random inputs: ties, near-saturated softmaxes (large beta), both signs of
beta, and the logistic kernel's two forms (factored and not).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rrc
from pipelines.linear_domain.full_set import FullSetGain
from pipelines.linear_domain.teachers import BetterThanShown
from rrc.answers import Ordinal, SetValued
from rrc.selection.kernels import information_gain, query_gains
from rrc.selection.kernels.leave_one_out import (
    better_than_shown_gains,
    leave_one_out_choices,
    leave_one_out_gains,
    shown_items,
    shown_or_rest_gains,
)

seeds = st.integers(0, 2**32 - 1)
sizes = st.integers(3, 30)
scales = st.sampled_from([1e-3, 1.0, 30.0, 1e3])
betas = st.sampled_from([0.0, 0.5, 20.0, 1e4, -3.0])


def problem(seed, n, scale, rewards=None):
    rng = np.random.default_rng(seed)
    rewards = rewards or int(rng.integers(1, 12))
    values = scale * rng.normal(size=(rewards, n))
    if rng.random() < 0.3:  # an exact tie, at the top for some rewards
        values[:, 1] = values[:, 0]
    return values, rng.dirichlet(np.full(rewards, 0.3))


def shown_first(n):
    return np.column_stack([np.arange(n), leave_one_out_choices(n)])


def close(fast, reference):
    return np.allclose(fast, reference, rtol=1e-10, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(seeds, sizes, scales, betas)
def test_leave_one_out_gains_are_each_shown_items_softmax_over_the_rest(seed, n, scale, beta):
    values, weights = problem(seed, n, scale)
    reference = query_gains(values[:, leave_one_out_choices(n)], weights, beta)
    assert close(leave_one_out_gains(values, weights, beta), reference)


@settings(max_examples=60, deadline=None)
@given(seeds, sizes, scales, st.sampled_from([0.0, 0.5, 20.0, 1e4, np.inf, -3.0]))
def test_shown_or_rest_gains_are_the_set_valued_labels(seed, n, scale, beta):
    values, weights = problem(seed, n, scale)
    model = SetValued.first_or_rest(n)
    reference = information_gain(model.log_probabilities(values[:, shown_first(n)], beta),
                                 weights)
    assert close(shown_or_rest_gains(values, weights, beta), reference)


@settings(max_examples=60, deadline=None)
@given(seeds, sizes, scales, st.sampled_from([0.0, 0.5, 20.0, 1e4]))
def test_better_than_shown_gains_are_the_pairwise_model_in_both_forms(seed, n, scale, beta):
    values, weights = problem(seed, n, scale)
    log_p = BetterThanShown().log_probabilities(values[:, shown_first(n)], beta)
    assert close(better_than_shown_gains(values, weights, beta),
                 information_gain(log_p, weights))


def test_the_logistic_kernel_takes_both_forms_and_blocks_of_shown_items(monkeypatch):
    import rrc.selection.kernels.leave_one_out as module

    values, weights = problem(3, 40, 1.0, rewards=7)
    log_p = BetterThanShown().log_probabilities(values[:, shown_first(40)], 20.0)
    reference = information_gain(log_p, weights)
    factored = better_than_shown_gains(values, weights, 20.0)
    monkeypatch.setattr(module, "_FACTORED_RANGE", 0.0)   # every reward the logistic form
    monkeypatch.setattr(module, "_BLOCK_ELEMENTS", 7 * 40 * 3)  # blocks of 3 shown items
    assert close(factored, reference)
    assert close(better_than_shown_gains(values, weights, 20.0), reference)


def test_the_best_shown_item_is_scored_without_cancellation():
    # the best item dominates: Z - e_best would keep ~1e-13 of its digits
    values = np.array([[1.0, 0.0, -0.01, -0.02], [0.0, 1.0, -0.01, -0.02]])
    weights = np.array([0.5, 0.5])
    beta = 30.0
    reference = query_gains(values[:, leave_one_out_choices(4)], weights, beta)
    assert np.allclose(leave_one_out_gains(values, weights, beta), reference, rtol=1e-12)
    model = SetValued.first_or_rest(4)
    labels = information_gain(model.log_probabilities(values[:, shown_first(4)], beta), weights)
    assert np.allclose(shown_or_rest_gains(values, weights, beta), labels, rtol=1e-12)


def test_shown_items_recognises_the_family_and_nothing_else():
    table = leave_one_out_choices(5)
    assert shown_items(table, 5).tolist() == [0, 1, 2, 3, 4]
    assert shown_items(table[[3, 1]], 5).tolist() == [3, 1]
    assert shown_items(shown_first(5)[[2]], 5, shown_first=True).tolist() == [2]
    swapped = table.copy()
    swapped[0, [0, 1]] = swapped[0, [1, 0]]
    assert shown_items(swapped, 5) is None            # the right items in another order
    assert shown_items(table, 6) is None              # a subset of the groundings
    wrong_first = shown_first(5)
    wrong_first[0, 0] = 3
    assert shown_items(wrong_first, 5, shown_first=True) is None


def test_one_line_errors_for_bad_input():
    with pytest.raises(ValueError, match=r"^values: got shape \(4,\); allowed: \(reward, item\)"):
        leave_one_out_gains(np.zeros(4), np.ones(1), 1.0)
    with pytest.raises(ValueError, match="^weights: got shape"):
        leave_one_out_gains(np.zeros((2, 4)), np.ones(3) / 3, 1.0)
    with pytest.raises(ValueError, match="^beta, values: got beta inf") as error:
        better_than_shown_gains(np.zeros((2, 4)), np.ones(2) / 2, np.inf)
    assert "\n" not in str(error.value)


def full_batches(n=60, beta=20.0):
    rng = np.random.default_rng(7)
    sample = rng.normal(size=(n, 4))
    sample /= np.linalg.norm(sample, axis=1, keepdims=True)
    chunks = [slice(0, 25), slice(25, n)]
    with_references = np.column_stack([np.arange(n), np.broadcast_to(np.arange(n), (n, n))])
    families = {
        "sample": [rrc.QueryBatch("correction", leave_one_out_choices(n)[part], sample, beta)
                   for part in chunks],
        "pairwise": [rrc.QueryBatch("pairwise_correction", shown_first(n)[part], sample, beta,
                                    model=BetterThanShown()) for part in chunks],
        "set_valued": [rrc.QueryBatch("set_valued", shown_first(n)[part], sample, beta,
                                      model=SetValued.first_or_rest(n)) for part in chunks],
        "threshold": [rrc.QueryBatch("binary", with_references[part], sample, beta,
                                     model=Ordinal([0.75])) for part in chunks],
    }
    return sample, families


@pytest.mark.parametrize("family", ["sample", "pairwise", "set_valued", "threshold"])
def test_the_full_set_scorer_gives_information_gains_scores_batch_by_batch(family):
    sample, families = full_batches()
    rewards = np.random.default_rng(8).normal(size=(30, 4))
    rewards /= np.linalg.norm(rewards, axis=1, keepdims=True)
    weights = np.random.default_rng(9).dirichlet(np.ones(30))
    batches = families[family]
    values = batches[0].values(rewards)
    fast = FullSetGain()
    fast.start(batches)
    for batch in batches:
        generic = rrc.InformationGain()(batch, values, weights)
        scores = fast(batch, values, weights)
        assert close(scores, generic)
        if family == "threshold":  # the same arithmetic on one threshold per reward
            np.testing.assert_array_equal(scores, generic)
    belief = rrc.ParticleBelief(rewards, np.log(weights), np.random.default_rng(0))
    assert (rrc.best_query(batches, belief, FullSetGain()).query.shown
            == rrc.best_query(batches, belief, rrc.InformationGain()).query.shown)


@pytest.mark.parametrize("reading", ["sample", "pairwise"])
@pytest.mark.parametrize("beta", [0.05, 20.0])
def test_the_full_sets_best_query_is_best_querys_over_every_kind(reading, beta):
    from types import SimpleNamespace

    from pipelines.linear_domain import KINDS, candidates
    from pipelines.linear_domain.full_set import best_full_query

    rng = np.random.default_rng(11)
    sample = rng.normal(size=(50, 4))
    sample /= np.linalg.norm(sample, axis=1, keepdims=True)
    rewards = rng.normal(size=(25, 4))
    rewards /= np.linalg.norm(rewards, axis=1, keepdims=True)
    config = SimpleNamespace(beta=beta, binary="threshold",
                             candidates=SimpleNamespace(pairs=10, binary=5))
    batches = candidates(KINDS, sample, config, reading, full=True)
    belief = rrc.ParticleBelief(rewards, np.zeros(25), rng)
    fast = best_full_query(batches, belief, FullSetGain())
    generic = rrc.best_query(batches, belief, rrc.InformationGain())
    assert (fast.query.kind, fast.query.shown) == (generic.query.kind, generic.query.shown)
    assert np.isclose(fast.score, generic.score, rtol=1e-10)
