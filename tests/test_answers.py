"""Answer models beyond Eq. 1 against plain references, their normalization and their limits."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.special import expit

from rrc.answers import CHOICE, Ordinal, Ranking, SetValued, WeakComparison
from rrc.choice import log_choice_probabilities

RNG = np.random.default_rng(7)
VALUES = RNG.normal(size=(40, 5))  # values[reward, choice]
BETAS = (0.0, 0.4, 3.0, 80.0, 1e4)


def plackett_luce(values_row: np.ndarray, ordering, beta: float) -> float:
    """The probability of one ordering by the product of its stages, a loop over places."""
    remaining = list(range(len(values_row)))
    probability = 1.0
    for choice in ordering:
        weights = np.exp(beta * (values_row[remaining] - values_row[remaining].max()))
        probability *= weights[remaining.index(choice)] / weights.sum()
        remaining.remove(choice)
    return probability


@pytest.mark.parametrize("beta", BETAS[:4])
@pytest.mark.parametrize("depth", [None, 1, 2])
def test_ranking_is_plackett_luce(beta, depth):
    model = Ranking(depth)
    values = VALUES[:, :4]
    probabilities = np.exp(model.log_probabilities(values, beta))
    expected = np.array([[plackett_luce(row, ordering, beta)
                          for ordering in model.orderings(4)] for row in values])
    np.testing.assert_allclose(probabilities, expected, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(probabilities.sum(axis=-1), 1.0)
    places = 3 if depth is None else depth
    assert model.n_answers(4) == math.perm(4, places)


def test_ranking_of_one_place_is_eq1_and_its_limits_are_uniform_and_sorted():
    np.testing.assert_allclose(Ranking(1).log_probabilities(VALUES, 2.0),
                               log_choice_probabilities(VALUES, 2.0))
    uniform = np.exp(Ranking().log_probabilities(VALUES[:, :3], 0.0))
    np.testing.assert_allclose(uniform, 1 / 6)
    model = Ranking()
    rational = np.exp(model.log_probabilities(VALUES[:, :4], np.inf))
    sorted_order = np.argsort(-VALUES[:, :4], axis=1)[:, :3]
    chosen = model.orderings(4)[rational.argmax(axis=1)]
    np.testing.assert_array_equal(chosen, sorted_order)
    assert np.all(rational.max(axis=1) == 1.0)


def test_ranking_large_beta_is_finite_and_enumeration_is_bounded():
    assert np.isfinite(Ranking().log_probabilities(VALUES[:, :4] * 1e3, 1e4)).any(axis=-1).all()
    assert Ranking().n_answers(9) == math.factorial(9)  # counted, not listed
    with pytest.raises(ValueError, match="^depth:"):
        Ranking().log_probabilities(VALUES[:, :1].repeat(9, axis=1), 1.0)  # every answer's


def cumulative_logit(z: float, thresholds: np.ndarray, beta: float) -> np.ndarray:
    above = [1.0, *expit(beta * (z - thresholds)), 0.0]
    return np.array([above[k] - above[k + 1] for k in range(len(thresholds) + 1)])


@pytest.mark.parametrize("beta", BETAS)
def test_ordinal_is_the_cumulative_logit_on_the_quantiles_of_the_references(beta):
    quantiles = [0.2, 0.5, 0.8]
    model = Ordinal(quantiles)
    probabilities = np.exp(model.log_probabilities(VALUES, beta))
    expected = np.array([cumulative_logit(row[0], np.quantile(row[1:], quantiles), beta)
                         for row in VALUES])
    np.testing.assert_allclose(probabilities, expected, atol=1e-12)
    np.testing.assert_allclose(probabilities.sum(axis=-1), 1.0)


def test_ordinal_limits():
    model = Ordinal([0.25, 0.75])
    # beta -> inf: the level of the interval holding the rated value (a constraint)
    rational = np.exp(model.log_probabilities(VALUES, np.inf))
    thresholds = np.quantile(VALUES[:, 1:], [0.25, 0.75], axis=1).T
    level = (VALUES[:, :1] > thresholds).sum(axis=1)
    np.testing.assert_array_equal(rational.argmax(axis=1), level)
    assert set(np.unique(rational)) <= {0.0, 1.0}
    # beta -> 0: every threshold is passed with probability 1/2
    np.testing.assert_allclose(np.exp(model.log_probabilities(VALUES, 0.0)),
                               np.tile([0.5, 0.0, 0.5], (len(VALUES), 1)), atol=1e-15)
    # on a threshold the two levels share the mass
    on = np.array([1.0, 0.0, 1.0, 2.0])          # the median of the references is 1
    np.testing.assert_allclose(np.exp(Ordinal([0.5]).log_probabilities(on, np.inf)), [0.5, 0.5])


def test_binary_label_is_eq1_against_the_quantile():
    binary = Ordinal([0.75])
    log_p = binary.log_probabilities(VALUES, 2.0)
    bar = np.quantile(VALUES[:, 1:], 0.75, axis=1)
    pair = log_choice_probabilities(np.stack([bar, VALUES[:, 0]], axis=1), 2.0)
    np.testing.assert_allclose(log_p, pair, atol=1e-12)     # bad = the bar wins
    assert binary.labels(5) == ("bad", "good")


@pytest.mark.parametrize("beta", BETAS)
def test_about_equal_is_a_three_level_scale_of_the_difference(beta):
    model = WeakComparison(margin=0.3)
    values = VALUES[:, :2]
    probabilities = np.exp(model.log_probabilities(values, beta))
    difference = values[:, 0] - values[:, 1]
    second, equal, first = np.array([cumulative_logit(d, np.array([-0.3, 0.3]), beta)
                                     for d in difference]).T
    np.testing.assert_allclose(probabilities, np.stack([first, second, equal], axis=1),
                               atol=1e-12)
    np.testing.assert_allclose(probabilities.sum(axis=-1), 1.0)


def test_about_equal_without_a_margin_is_eq1_and_rational_equal_is_the_band():
    values = VALUES[:, :2]
    no_margin = np.exp(WeakComparison(0.0).log_probabilities(values, 1.5))
    np.testing.assert_allclose(no_margin[:, :2], np.exp(log_choice_probabilities(values, 1.5)))
    np.testing.assert_allclose(no_margin[:, 2], 0.0, atol=1e-300)
    rational = np.exp(WeakComparison(0.5).log_probabilities(values, np.inf))
    band = np.abs(values[:, 0] - values[:, 1]) < 0.5
    np.testing.assert_array_equal(rational[:, 2] == 1.0, band)


@pytest.mark.parametrize("beta", BETAS)
def test_grouped_sums_eq1_over_each_group(beta):
    groups = [[0, 3], [1], [2, 4]]
    model = SetValued(groups)
    probabilities = np.exp(model.log_probabilities(VALUES, beta))
    eq1 = np.exp(log_choice_probabilities(VALUES, beta))
    expected = np.stack([eq1[:, group].sum(axis=1) for group in groups], axis=1)
    np.testing.assert_allclose(probabilities, expected, atol=1e-12)
    np.testing.assert_allclose(probabilities.sum(axis=-1), 1.0)


def test_yes_or_one_of_the_others():
    model = SetValued.first_or_rest(5)
    assert model.groups == ((0,), (1, 2, 3, 4)) and model.n_answers(5) == 2
    uniform = np.exp(model.log_probabilities(np.zeros(5), 1.0))
    np.testing.assert_allclose(uniform, [0.2, 0.8])


@pytest.mark.parametrize("bad", [
    lambda: Ordinal([0.5, 0.4]), lambda: Ordinal([]), lambda: Ordinal([1.0]),
    lambda: WeakComparison(-1.0), lambda: SetValued([[0], [0, 1]]), lambda: SetValued([[0], []]),
    lambda: Ranking(0),
])
def test_bad_parameters_are_one_line_errors(bad):
    with pytest.raises(ValueError) as error:
        bad()
    assert "\n" not in str(error.value) and ": got " in str(error.value)


def test_models_compare_by_their_parameters_and_choice_is_eq1():
    assert Ordinal([0.5]) == Ordinal([0.5]) and Ordinal([0.5]) != Ordinal([0.6])
    assert len({Ranking(), Ranking(), Ranking(2)}) == 2
    np.testing.assert_array_equal(CHOICE.log_probabilities(VALUES, 1.0),
                                  log_choice_probabilities(VALUES, 1.0))
    assert [list(p) for p in itertools.permutations(range(3), 2)] == \
        Ranking().orderings(3).tolist()
