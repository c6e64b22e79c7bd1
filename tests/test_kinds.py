"""The kinds beyond Table 1: each a reward-rational choice, read the same way by every belief and
every scorer (its answer model), against plain references and in its limits."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.special import expit

import rrc
from rrc.answers import Weighted
from rrc.envs.gridworld import make_gridworlds
from rrc.envs.gridworld.feedback import BEYOND_TABLE_1, GridFeedbackEnvironment
from rrc.envs.gridworld.planning import trajectory_library
from rrc.feedback import KINDS, Feedback

RNG = np.random.default_rng(11)
REWARDS = rrc.fibonacci_sphere(120)
TRAJECTORIES = RNG.uniform(-1.0, 1.0, size=(12, 3))


class Points:
    """An environment whose trajectories are their own features."""

    def trajectory_features(self, trajectory):
        return np.asarray(trajectory, dtype=float)


ENV = Points()


def queries(beta: float = 3.0) -> dict[str, Feedback]:
    """One unanswered query of every kind beyond Table 1."""
    t = TRAJECTORIES
    return {
        "ranking": Feedback.ranking(ENV, t[:4], beta=beta),
        "edit": Feedback("edit", t[:3], beta=beta, model=rrc.answers.Ranking()),
        "rating": Feedback.rating(ENV, t[0], t[1:], beta=beta),
        "binary": Feedback.binary(ENV, t[0], t[1:], beta=beta),
        "weak_comparison": Feedback.weak_comparison(ENV, t[:2], beta=beta, margin=0.2),
        "scale": Feedback.scale(ENV, t[:2], beta=beta, margins=(0.2, 0.8)),
        "set_valued": Feedback.one_of(ENV, t[:5], [[0], [1, 2, 3, 4]], beta=beta),
    }


def test_every_new_kind_is_a_kind_and_has_its_query():
    assert set(queries()) <= set(KINDS)
    assert set(BEYOND_TABLE_1) <= set(KINDS)


def test_the_choice_sets_are_the_groundings_asked_for():
    t = TRAJECTORIES
    built = queries()
    np.testing.assert_array_equal(built["rating"].choice_features, t)          # rated, then refs
    np.testing.assert_array_equal(built["binary"].choice_features, t)
    np.testing.assert_array_equal(built["weak_comparison"].choice_features, t[:2])
    np.testing.assert_array_equal(built["ranking"].choice_features, t[:4])
    edit = Feedback.edit(ENV, t[5], t[6], t[7])
    np.testing.assert_array_equal(edit.choice_features, t[5:8])
    assert edit.answer_labels[edit.answer] == "0 > 1"           # edited > chosen > rejected
    assert [q.n_answers for q in built.values()] == [24, 6, 5, 2, 3, 5, 2]


def plackett_luce(values: np.ndarray, ordering, beta: float) -> float:
    remaining, probability = list(range(len(values))), 1.0
    for choice in ordering:
        weights = np.exp(beta * (values[remaining] - values[remaining].max()))
        probability *= weights[remaining.index(choice)] / weights.sum()
        remaining.remove(choice)
    return probability


def test_a_ranking_is_a_sequence_of_eq1_picks():
    query = Feedback.ranking(ENV, TRAJECTORIES[:4], [3, 1, 0, 2], beta=2.0)
    values = REWARDS @ TRAJECTORIES[:4].T
    expected = [plackett_luce(row, [3, 1, 0], 2.0) for row in values]
    np.testing.assert_allclose(np.exp(query.log_likelihood(REWARDS)), expected, rtol=1e-10)
    with pytest.raises(ValueError, match="^ranking: ordering: got"):
        Feedback.ranking(ENV, TRAJECTORIES[:4], [3, 3, 0])


def test_a_rating_and_a_label_are_the_cumulative_logit_on_the_references():
    rating = Feedback.rating(ENV, TRAJECTORIES[0], TRAJECTORIES[1:], level=3, beta=1.5)
    values = REWARDS @ TRAJECTORIES.T
    thresholds = np.quantile(values[:, 1:], [0.2, 0.4, 0.6, 0.8], axis=1).T
    above = expit(1.5 * (values[:, :1] - thresholds))
    np.testing.assert_allclose(np.exp(rating.log_likelihood(REWARDS)), above[:, 2] - above[:, 3],
                               atol=1e-12)
    good = Feedback.binary(ENV, TRAJECTORIES[0], TRAJECTORIES[1:], good=True, beta=1.5)
    bar = np.quantile(values[:, 1:], 0.75, axis=1)
    np.testing.assert_allclose(np.exp(good.log_likelihood(REWARDS)),
                               expit(1.5 * (values[:, 0] - bar)), atol=1e-12)


def test_about_equal_and_the_scale_are_levels_of_the_value_difference():
    weak = Feedback.weak_comparison(ENV, TRAJECTORIES[:2], "about equal", beta=2.0, margin=0.3)
    difference = REWARDS @ (TRAJECTORIES[0] - TRAJECTORIES[1])
    expected = expit(2.0 * (difference + 0.3)) - expit(2.0 * (difference - 0.3))
    np.testing.assert_allclose(np.exp(weak.log_likelihood(REWARDS)), expected, atol=1e-12)
    scale = Feedback.scale(ENV, TRAJECTORIES[:2], "first much better", beta=2.0)
    np.testing.assert_allclose(np.exp(scale.log_likelihood(REWARDS)),
                               expit(2.0 * (difference - 2.0)), atol=1e-12)


def test_a_set_valued_answer_sums_eq1_over_its_group():
    no = Feedback.one_of(ENV, TRAJECTORIES[:5], [[0], [1, 2, 3, 4]], group=1, beta=2.0)
    eq1 = np.exp(rrc.log_choice_probabilities(REWARDS @ TRAJECTORIES[:5].T, 2.0))
    np.testing.assert_allclose(np.exp(no.log_likelihood(REWARDS)), eq1[:, 1:].sum(axis=1))


@pytest.mark.parametrize("kind", list(queries()))
def test_the_limits_beta_to_zero_and_to_infinity(kind):
    """beta -> 0: the answer does not depend on the reward (uniform over the answers for picks
    and rankings; for a rating's cumulative logit, every threshold passed with probability
    1/2). beta -> +inf: a constraint that a rational human's answer satisfies."""
    query = queries()[kind]
    random = np.exp(query.log_probabilities(REWARDS, 1e-12))
    np.testing.assert_allclose(random, random[:1].repeat(len(REWARDS), axis=0), atol=1e-9)
    limit = query.log_probabilities(REWARDS, np.inf)
    assert np.all((limit == -np.inf) | np.isfinite(limit))
    np.testing.assert_allclose(np.exp(limit).sum(axis=1), 1.0)
    for truth in (0, 17, 63):
        answered = rrc.RationalHuman(REWARDS[truth])(query)
        kept = rrc.FeasibleSet.full(REWARDS).update(answered)
        assert kept.mask[truth], (kind, truth)     # the true reward is never ruled out
    # large finite beta approaches the limit, finite everywhere the limit is not -inf
    near = np.exp(query.log_probabilities(REWARDS, 1e5))
    assert np.isfinite(query.log_probabilities(REWARDS, 50.0)[limit > -np.inf]).all()
    assert np.mean(np.abs(near - np.exp(limit)).max(axis=1) < 1e-3) > 0.9


@pytest.mark.parametrize("kind", list(queries()))
def test_a_boltzmann_human_answers_with_the_models_frequencies(kind):
    query = queries(beta=1.0)[kind]
    human = rrc.BoltzmannHuman(REWARDS[5], 1.0, np.random.default_rng(0))
    counts = np.bincount([human(query).answer for _ in range(3000)], minlength=query.n_answers)
    expected = np.exp(query.log_probabilities(REWARDS[5]))
    sd = np.sqrt(3000 * expected * (1 - expected))
    assert np.all(np.abs(counts - 3000 * expected) <= 5 * sd + 1)


def mutual_information(log_p: np.ndarray, weights: np.ndarray) -> float:
    """A plain loop over rewards and answers."""
    p = np.exp(log_p)
    marginal = weights @ p
    total = 0.0
    for r in range(len(weights)):
        for a in range(p.shape[1]):
            if p[r, a] > 0:
                total += weights[r] * p[r, a] * math.log(p[r, a] / marginal[a])
    return total


@pytest.mark.parametrize("kind", list(queries()))
def test_information_gain_scores_every_kind_by_its_model(kind):
    query = queries()[kind]
    belief = rrc.GridBelief.uniform(REWARDS).update(Feedback("comparison", TRAJECTORIES[[3, 8]],
                                                          answer=0, beta=2.0))
    _, gain = rrc.best_query([query], belief, rrc.InformationGain())
    expected = mutual_information(query.log_probabilities(REWARDS), belief.probabilities)
    assert gain == pytest.approx(expected, rel=1e-9, abs=1e-12)
    _, volume = rrc.best_query([query], belief, rrc.SoftVolumeRemoval())
    marginal = belief.probabilities @ np.exp(query.log_probabilities(REWARDS))
    assert volume == pytest.approx(1 - np.square(marginal).sum())


@pytest.mark.parametrize("kind", list(queries()))
def test_hard_volume_removal_counts_the_rewards_each_answer_keeps(kind):
    query = queries(beta=np.inf)[kind]
    feasible = rrc.FeasibleSet.full(REWARDS)
    _, score = rrc.best_query([query], feasible, rrc.HardVolumeRemoval())
    kept = {}
    answers = []
    for reward in REWARDS:
        answer = rrc.RationalHuman(reward)(query).answer
        answers.append(answer)
        kept.setdefault(answer, feasible.update(query.answered(answer)).count)
    assert -score == pytest.approx(np.mean([kept[a] for a in answers]))


def test_every_belief_takes_every_kind_and_a_custom_likelihood():
    class Shifted:
        """A user's own answer model: Eq. 1 with the first choice's value lowered by 1."""

        name = "shifted"

        def n_answers(self, n_choices):
            return n_choices

        def log_probabilities(self, values, beta):
            shifted = np.array(values, dtype=float, copy=True)
            shifted[..., 0] -= 1.0
            return rrc.log_choice_probabilities(shifted, beta)

        def labels(self, n_choices):
            return tuple(map(str, range(n_choices)))

    custom = rrc.RationalHuman(REWARDS[9])(Feedback("custom", TRAJECTORIES[:3], beta=2.0,
                                                    model=Shifted()))
    answered = [rrc.RationalHuman(REWARDS[9])(query) for query in queries().values()]
    beliefs = [rrc.GridBelief.uniform(REWARDS), rrc.FeasibleSet.full(REWARDS),
               rrc.ParticleBelief.uniform(200, 3, np.random.default_rng(0))]
    for belief in beliefs:
        for feedback in [*answered, custom]:
            updated = belief.update(feedback)
            assert type(updated) is type(belief)
            np.testing.assert_allclose(updated.probabilities.sum(), 1.0)
    grid = rrc.GridBelief.uniform(REWARDS).update(custom)
    shifted = REWARDS @ TRAJECTORIES[:3].T - np.array([1.0, 0.0, 0.0])
    expected = np.exp(rrc.log_choice_probabilities(shifted, 2.0)[:, custom.answer])
    np.testing.assert_allclose(grid.probabilities, expected / expected.sum())


def test_a_composed_correction_normalised_over_a_sample_and_its_bias():
    """An enumerable case: 60 trajectories; the human composes one of them. The estimator
    (Eq. 1 over the answer and M uniform samples of the others, each standing for
    (N - 1) / M) against the exact Eq. 1 over all: the mean error of the log-likelihood
    falls as M grows, and it is small at M = 40."""
    population = RNG.uniform(-1.0, 1.0, size=(60, 3))
    beta, composed = 3.0, 7
    exact = Feedback("correction", population, answer=composed, beta=beta).log_likelihood(
        REWARDS)
    others = np.delete(np.arange(60), composed)
    errors = {}
    for m in (5, 40):
        gaps = []
        for seed in range(40):
            sample = np.random.default_rng(seed).choice(others, m, replace=False)
            estimate = Feedback.composed(ENV, population[composed], population[sample],
                                         beta=beta, population=60)
            assert estimate.answer == 0 and isinstance(estimate.model, Weighted)
            gaps.append(estimate.log_likelihood(REWARDS) - exact)
        errors[m] = float(np.mean(np.abs(np.mean(gaps, axis=0))))
    assert errors[40] < errors[5] and errors[40] < 0.05, errors
    # the constraint limit ignores the multiplicities: the composed must beat the sample
    limit = Feedback.composed(ENV, population[0], population[1:4], beta=np.inf, population=60)
    values = REWARDS @ population[:4].T
    np.testing.assert_array_equal(limit.log_likelihood(REWARDS) > -np.inf,
                                  values[:, 0] >= values[:, 1:].max(axis=1) - 1e-12)


def test_the_gridworlds_ground_every_kind_beyond_table_1():
    (world, *_), _ = make_gridworlds(n_train=1, n_test=1, height=8, width=8, n_pairs=1,
                                     min_pair_distance=5, seed=0)
    rewards = rrc.fibonacci_sphere(150)
    env = GridFeedbackEnvironment(trajectory_library(world, 0, rewards, detour=2,
                                                     noise_scale=0.5, n_noisy=1,
                                                     rng=np.random.default_rng(0)))
    feasible = rrc.FeasibleSet.full(rewards)
    for kind in BEYOND_TABLE_1:
        [query] = rrc.candidate_queries([env], [kind], feasible, beta=np.inf, max_candidates=4)
        query = query if isinstance(query, Feedback) else query[0]
        assert query.kind == kind and query.source == 0
        np.testing.assert_array_equal(query.choice_features[0],
                                      env.trajectory_features(env.robot_trajectory(feasible)))
        answered = rrc.RationalHuman(rewards[40])(query)
        assert feasible.update(answered).mask[40]  # the true reward stays feasible


# -- one registry: every list of kinds derives from rrc.kinds --

SOURCES = sorted(path for folder in ("rrc", "pipelines")
                 for path in (Path(__file__).resolve().parent.parent / folder).rglob("*.py"))


def restated_kinds(tree: ast.AST) -> list[tuple[int, list[str]]]:
    """The tuple, list and set literals of a module that name 3 or more kinds."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Tuple | ast.List | ast.Set):
            names = [element.value for element in node.elts if isinstance(element, ast.Constant)
                     and element.value in rrc.kinds.BUILT_IN_KINDS]
            if len(names) >= 3:
                found.append((node.lineno, names))
    return found


def test_the_scan_finds_a_restated_list():
    assert restated_kinds(ast.parse('LIST = ("comparison", "off", "rating")\n'))
    assert not restated_kinds(ast.parse('PAIR = ("comparison", "demonstration", "proxy")\n'))


PEER_LISTS = {
    "pipelines/linear_domain/inquire_learner.py":
        "INQUIRE's no-demos modalities in INQUIRE's order (a peer's list, which its learner "
        "reproduces; rrc's kinds of the same names are not read from it)",
}
"""Modules whose list of kind names is another project's, kept as that project has it."""


def test_no_module_restates_a_list_of_kinds():
    """rrc/kinds.py holds the one list; the others derive from it (a list of two kinds, such
    as a method's, is the method's choice and stays)."""
    restated = {path.relative_to(SOURCES[0].parents[1]).as_posix(): found for path in SOURCES
                if (path.name != "kinds.py" or path.parent.name != "rrc")
                and path.relative_to(SOURCES[0].parents[1]).as_posix() not in PEER_LISTS
                for found in [restated_kinds(ast.parse(path.read_text(encoding="utf-8")))]
                if found}
    assert not restated, restated


def test_the_derived_lists_keep_their_kinds_and_order():
    spec = rrc.kinds.kind_spec
    assert rrc.kinds.TABLE_1 == tuple(kind for kind in KINDS if spec(kind).table_1)
    assert len(rrc.kinds.TABLE_1) == 10
    grounded = rrc.kinds.gridworld_kinds()
    assert {spec(kind).gridworld for kind in grounded} == set(range(len(grounded)))
    assert set(BEYOND_TABLE_1) == set(grounded) - set(rrc.kinds.TABLE_1)
    # the gridworld grounds every Table 1 kind its environment has a method for
    assert set(rrc.kinds.TABLE_1) - set(grounded) == {"improvement", "initial_state"}


def test_every_spec_names_a_constructor_a_json_form_and_a_study_form():
    for kind in KINDS:
        spec = rrc.kinds.kind_spec(kind)
        assert spec.name == kind and spec.grounding
        assert spec.form is None or spec.form in rrc.kinds.FORMS
        if spec.constructor is not None:
            assert callable(getattr(Feedback, spec.constructor))
        if spec.models is None:
            assert spec.json is None
    for kind, query in queries().items():    # the JSON form rrc.io writes is the spec's
        assert rrc.answers.model_to_json(query.model)["name"] in rrc.kinds.kind_spec(kind).json
    assert rrc.kinds.kinds_where(lambda spec: spec.answered_as_pair) == ("improvement",)


def test_an_improvement_query_answers_as_its_pair_by_its_spec():
    query = rrc.QueryBatch.improvements(np.eye(3), robots=[2])[0]
    assert rrc.kinds.kind_spec(query.kind).answered_as_pair
    assert query.answered(1).n_choices == 2
    with pytest.raises(ValueError, match="not scored softly"):
        rrc.InformationGain()(rrc.QueryBatch.improvements(np.eye(3)), REWARDS[:, :3] @ np.eye(3),
                              np.full(len(REWARDS), 1 / len(REWARDS)))


def test_every_built_in_kind_names_the_feedback_constructor_that_grounds_it():
    for kind in rrc.kinds.BUILT_IN_KINDS:
        constructor = rrc.kinds.kind_constructor(kind)
        if constructor is None:  # the plain Feedback(kind, choice_features, ...)
            assert rrc.kinds.kind_spec(kind).models is None or kind == "custom", kind
            continue
        assert callable(getattr(Feedback, constructor)), kind
    with pytest.raises(ValueError, match="kind: got 'nonsense'"):
        rrc.kinds.kind_constructor("nonsense")
