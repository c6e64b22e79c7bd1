"""Misuse of the core is a one-line error, ``<arg>: got ...; allowed: ...``, naming what is wrong
(and what is right is accepted, with the arithmetic it had)."""

from __future__ import annotations

import ast
import math
import re
from pathlib import Path

import numpy as np
import pytest

import rrc
from rrc import answers, kinds
from rrc.answers import CHOICE, Ordinal, Ranking, Scale, WeakComparison
from rrc.feedback import Feedback
from rrc.io import FeedbackRecord, read_feedback, write_feedback

RNG = np.random.default_rng(5)
FEATURES = RNG.uniform(-1.0, 1.0, size=(6, 3))
REWARDS = rrc.fibonacci_sphere(60)


class Points:
    """An environment whose trajectories are their own features."""

    def trajectory_features(self, trajectory):
        return np.asarray(trajectory, dtype=float)


ENV = Points()


def one_line(caught) -> str:
    message = str(caught.value)
    assert "\n" not in message and "; allowed: " in message, message
    return message


@pytest.fixture
def registries():
    """Registrations made by a test are undone after it."""
    table, models = dict(kinds._SPECS), dict(answers._MODELS)
    yield
    kinds._SPECS.clear()
    kinds._SPECS.update(table)
    answers._MODELS.clear()
    answers._MODELS.update(models)


class Shifted:
    """A custom answer model: Eq. 1 with the first choice's value lowered by ``shift``."""

    name = "shifted"

    def __init__(self, shift=1.0):
        self.shift = shift

    def n_answers(self, n_choices):
        return n_choices

    def log_probabilities(self, values, beta):
        shifted = np.array(values, dtype=float, copy=True)
        shifted[..., 0] -= self.shift
        return rrc.log_choice_probabilities(shifted, beta)

    def labels(self, n_choices):
        return tuple(map(str, range(n_choices)))


class Broken(Shifted):
    """A custom model whose output is spoiled by ``spoil``."""

    name = "broken"

    def __init__(self, spoil):
        super().__init__(0.0)
        self.spoil = spoil

    def log_probabilities(self, values, beta):
        return self.spoil(super().log_probabilities(values, beta))


# 1. a kind's name chooses its answer model ----------------------------------------------------

@pytest.mark.parametrize("kind", ["rating", "weak_comparison", "binary", "ranking", "scale",
                                  "edit", "set_valued"])
def test_a_kind_built_with_another_kinds_model_is_an_error_naming_both(kind):
    with pytest.raises(ValueError) as caught:
        Feedback(kind, FEATURES[:2], answer=1)  # Eq. 1's model, the default
    message = one_line(caught)
    assert message.startswith(f"{kind}: model: got Choice(), the model of comparison")
    owner = {"rating": "Ordinal", "binary": "Ordinal", "weak_comparison": "WeakComparison",
             "ranking": "Ranking", "edit": "Ranking", "scale": "Scale", "set_valued": "SetValued"}
    assert f"allowed: {owner[kind]}" in message
    with pytest.raises(ValueError, match=r"^comparison: model: got Ordinal\(.*allowed: Choice"):
        Feedback("comparison", FEATURES[:3], answer=1, model=Ordinal([0.5]))
    with pytest.raises(ValueError, match=r"^binary: model: got Ordinal.* 3 answers; allowed"):
        Feedback("binary", FEATURES[:3], answer=1, model=Ordinal([0.3, 0.6]))
    with pytest.raises(ValueError, match=r"^rating batch|^rating: model"):
        rrc.QueryBatch("rating", np.array([[0, 1, 2]]), FEATURES)


def test_each_kind_takes_its_own_model_and_custom_takes_any():
    assert Feedback.rating(ENV, FEATURES[0], FEATURES[1:], level=2).model == Ordinal(
        (0.2, 0.4, 0.6, 0.8))
    assert Feedback("custom", FEATURES[:3], answer=0, model=Shifted()).answer == 0
    assert Feedback("custom", FEATURES[:2], answer=0, model=Scale([0.5])).n_answers == 3
    # the built-in kinds, and any a module registered (linear_domain's pairwise correction)
    assert set(rrc.KINDS) == set(kinds.BUILT_IN_KINDS) <= set(kinds.known_kinds())


# 2. only bools answer a binary ---------------------------------------------------------------

@pytest.mark.parametrize("good", ["bad", "no", 2, -1, float("nan"), 1, 0.0])
def test_a_binary_answer_must_be_a_bool(good):
    with pytest.raises(ValueError) as caught:
        Feedback.binary(ENV, FEATURES[0], FEATURES[1:], good=good)
    assert one_line(caught).startswith(f"good: got {good!r}; allowed: True")


def test_a_bool_answers_a_binary():
    for good, answer in ((True, 1), (False, 0), (np.bool_(True), 1), (np.bool_(False), 0)):
        assert Feedback.binary(ENV, FEATURES[0], FEATURES[1:], good=good).answer == answer


# 3. only integers order a ranking ------------------------------------------------------------

@pytest.mark.parametrize("ordering", [[0.0, 1.0, 2.0], ["2", "0", "1"], [True, False, 2],
                                      [0.5, 1, 2], "210"])
def test_a_ranking_is_ordered_by_integers_only(ordering):
    with pytest.raises(ValueError) as caught:
        Feedback.ranking(ENV, FEATURES[:3], ordering)
    assert one_line(caught).startswith("ranking: ordering: got")


def test_integer_orderings_give_the_listed_answer():
    model = Ranking()
    for index, ordering in enumerate(model.orderings(4)):
        for given in (ordering.tolist(), np.asarray(ordering), tuple(ordering)):
            assert Feedback.ranking(ENV, FEATURES[:4], given).answer == index
        assert model.ordering(4, index) == tuple(ordering)


# 4. a custom model is checked on its first use ------------------------------------------------

@pytest.mark.parametrize(("spoil", "says"), [
    (lambda log_p: log_p + np.log(0.5), "probabilities sum to 0.5 to 0.5"),
    (lambda log_p: log_p[..., :-1], "have shape"),
    (lambda log_p: np.full_like(log_p, 5.0), "reach 5"),
    (lambda log_p: np.full_like(log_p, np.nan), "nan"),
])
def test_a_custom_model_that_is_no_distribution_is_named_on_first_use(spoil, says):
    model = Broken(spoil)
    query = Feedback("custom", FEATURES[:3], beta=2.0, model=model)
    for use in (lambda: rrc.best_query([query], rrc.GridBelief.uniform(REWARDS),
                                       rrc.InformationGain()),
                lambda: rrc.GridBelief.uniform(REWARDS).update(query.answered(0)),
                lambda: query.sample_answer(REWARDS[0], np.random.default_rng(0))):
        with pytest.raises(ValueError) as caught:
            use()
        message = one_line(caught)
        assert message.startswith("model: got Broken, whose") and says in message


def test_a_sound_custom_model_is_checked_once_and_used_as_it_is():
    model, calls = Shifted(), []
    original = answers._check_output

    def counting(*arguments):
        calls.append(1)
        return original(*arguments)

    answers._check_output, saved = counting, answers._check_output
    try:
        query = Feedback("custom", FEATURES[:3], beta=2.0, model=model)
        for _ in range(3):
            updated = rrc.GridBelief.uniform(REWARDS).update(query.answered(1))
    finally:
        answers._check_output = saved
    assert len(calls) == 1
    shifted = REWARDS @ FEATURES[:3].T - np.array([1.0, 0.0, 0.0])
    expected = np.exp(rrc.log_choice_probabilities(shifted, 2.0)[:, 1])
    np.testing.assert_allclose(updated.probabilities, expected / expected.sum())


# 5. registering a model and a kind -----------------------------------------------------------

def test_an_unregistered_custom_model_cannot_be_saved(tmp_path):
    answered = Feedback("custom", FEATURES[:3], answer=1, model=Shifted(0.5))
    with pytest.raises(ValueError) as caught:
        write_feedback(tmp_path / "f.jsonl", FeedbackRecord(answered))
    assert "Shifted, which has no JSON form" in one_line(caught)
    assert "register_model" in str(caught.value)


def test_a_file_of_a_kind_not_registered_in_this_process_names_the_registration(tmp_path,
                                                                                registries):
    rrc.register_model(Shifted)
    rrc.register_kind("nudge", Shifted)
    path = tmp_path / "session.jsonl"
    write_feedback(path, FeedbackRecord(Feedback("nudge", FEATURES[:3], answer=2,
                                                 model=Shifted(0.25))))
    del kinds._SPECS["nudge"]  # a fresh process: the kind is not registered there
    with pytest.raises(ValueError) as caught:
        read_feedback(path)
    message = one_line(caught)
    assert 'kind: got "nudge"; allowed: one of ' in message
    assert "rrc.register_kind" in message


def test_a_registered_model_and_kind_round_trip_through_io(tmp_path, registries):
    assert rrc.register_model(Shifted) is Shifted
    assert rrc.register_kind("nudge", Shifted) == "nudge"
    path = tmp_path / "session.jsonl"
    answered = Feedback("nudge", FEATURES[:3], answer=2, beta=3.0, model=Shifted(0.25))
    write_feedback(path, [FeedbackRecord(answered),
                          FeedbackRecord(Feedback("custom", FEATURES[:2], answer=0,
                                                  model=Shifted(2.0)))])
    first, second = read_feedback(path)
    assert first.feedback.kind == "nudge" and first.feedback.model.shift == 0.25
    np.testing.assert_array_equal(first.feedback.log_likelihood(REWARDS),
                                  answered.log_likelihood(REWARDS))
    assert second.feedback.model.shift == 2.0
    with pytest.raises(ValueError) as caught:
        Feedback("nudge", FEATURES[:3], answer=0)  # the kind answers with its model
    assert one_line(caught).startswith("nudge: model: got Choice()")
    with pytest.raises(ValueError) as caught:
        rrc.register_kind("rating", Shifted)
    assert one_line(caught).startswith("name: got 'rating'")

    class Other(Shifted):
        name = "shifted"

    with pytest.raises(ValueError) as caught:
        rrc.register_model(Other)
    assert one_line(caught).startswith("cls: got Other named 'shifted'")


# 6. a particle belief's update draws from its own generator -----------------------------------
# (tests/test_particles.py)


# 7. active_learning's type error ------------------------------------------------------------

def test_active_learning_says_a_batch_is_not_one_query():
    batch = rrc.QueryBatch.comparisons(FEATURES)
    human = rrc.RationalHuman(REWARDS[0])
    with pytest.raises(TypeError) as caught:
        rrc.active_learning(rrc.GridBelief.uniform(REWARDS), lambda belief: batch, human, 1)
    message = one_line(caught)
    assert message.startswith("select(belief): got a QueryBatch; allowed: one unanswered")
    assert "Feedback or a QueryBatch" not in message
    with pytest.raises(TypeError) as caught:
        human(batch)
    assert one_line(caught).startswith("query: got a QueryBatch; allowed: one unanswered")


# 8. a ranking of any length ------------------------------------------------------------------

def plackett_luce(values: np.ndarray, ordering, beta: float) -> np.ndarray:
    """log P(ordering | r) by the definition, ``values[reward, choice]``."""
    total, remaining = np.zeros(len(values)), list(range(values.shape[1]))
    for choice in ordering:
        logits = beta * values[:, remaining]
        top = logits.max(axis=1)
        total += beta * values[:, choice] - top - np.log(np.exp(logits - top[:, None]).sum(1))
        remaining.remove(choice)
    return total


def test_a_ranking_of_ten_items_is_recorded_and_updates_a_belief_exactly():
    trajectories = RNG.uniform(-1.0, 1.0, size=(10, 3))
    ordering = [int(c) for c in np.argsort(-(trajectories @ REWARDS[7]))]  # r_7's ranking
    ranked = Feedback.ranking(ENV, trajectories, ordering, beta=2.0)
    assert ranked.n_answers == math.factorial(10)
    assert ranked.model.ordering(10, ranked.answer) == tuple(ordering[:9])
    values = REWARDS @ trajectories.T
    np.testing.assert_allclose(ranked.log_likelihood(REWARDS),
                               plackett_luce(values, ordering[:9], 2.0), rtol=1e-12, atol=1e-12)
    posterior = rrc.GridBelief.uniform(REWARDS).update(ranked)
    expected = np.exp(plackett_luce(values, ordering[:9], 2.0))
    np.testing.assert_allclose(posterior.probabilities, expected / expected.sum(), rtol=1e-10)
    hard = rrc.FeasibleSet.full(REWARDS).update(ranked)
    assert hard.mask[7] and hard.count < len(REWARDS)
    answer = ranked.sample_answer(REWARDS[0], np.random.default_rng(0))
    assert 0 <= answer < ranked.n_answers


def test_within_the_bound_a_ranking_reads_as_before():
    trajectories = FEATURES[:5]
    ranked = Feedback.ranking(ENV, trajectories, [3, 1, 4, 0, 2], beta=1.5)
    column = ranked.log_probabilities(REWARDS)[:, ranked.answer]
    np.testing.assert_array_equal(ranked.log_likelihood(REWARDS), column)
    np.testing.assert_allclose(ranked.model.log_probability(REWARDS @ trajectories.T, 1.5,
                                                            ranked.answer), column, atol=1e-12)


def test_a_long_ranking_query_is_scored_by_sampled_orderings_with_a_measured_error():
    # an enumerable case scored both ways: the estimate is within 4 standard errors
    trajectories, belief = FEATURES[:5], rrc.GridBelief.uniform(REWARDS[::4])
    batch = rrc.QueryBatch("ranking", np.array([[0, 1, 2, 3, 4]]), trajectories, 2.0,
                           model=Ranking())
    values = batch.values(belief.rewards)
    exact = rrc.InformationGain()(batch, values, belief.probabilities)[0]
    estimates = [Ranking().sampled_information(values[:, batch.choices], belief.probabilities,
                                               2.0, np.random.default_rng(seed), 400)[0]
                 for seed in range(8)]
    stderr = np.std(estimates, ddof=1) / np.sqrt(len(estimates))
    assert abs(np.mean(estimates) - exact) < 4 * stderr + 1e-3
    assert np.std(estimates, ddof=1) < 0.1 * exact  # 400 samples: within about 10%
    # past the bound: an rng is needed, then the query competes with the others
    long = Feedback("ranking", RNG.uniform(-1, 1, size=(8, 3)), beta=2.0, model=Ranking())
    with pytest.raises(ValueError) as caught:
        rrc.best_query([long], belief, rrc.InformationGain())
    assert one_line(caught).startswith("rng: got None for a ranking query of 40320 orderings")
    scorer = rrc.InformationGain(rng=np.random.default_rng(0), samples=50)
    query, gain = rrc.best_query([long], belief, scorer)
    assert query.n_answers == 40320 and 0 < gain <= np.log(40320)


# 9. a composed correction's population ------------------------------------------------------

@pytest.mark.parametrize("population", [2, 3, 10**400, 2**53 + 1])
def test_a_population_smaller_than_the_sample_or_beyond_a_float_is_refused(population):
    with pytest.raises(ValueError) as caught:
        Feedback.composed(ENV, FEATURES[0], list(FEATURES[1:4]), population=population)
    assert one_line(caught).startswith(f"population: got {population!r}; allowed: an integer "
                                       "from 4")
    assert Feedback.composed(ENV, FEATURES[0], list(FEATURES[1:4]), population=4).model == (
        answers.Weighted([1.0, 1.0, 1.0, 1.0]))


# 10. beta's sign rule per answer model -----------------------------------------------------

@pytest.mark.parametrize("model", [Ordinal([0.3, 0.7]), WeakComparison(0.4), Scale([0.2, 1.0])])
def test_a_negative_beta_is_refused_where_the_levels_need_beta_at_least_0(model):
    n = 2 if not isinstance(model, Ordinal) else 5
    values = RNG.normal(size=(7, n))
    with pytest.raises(ValueError) as caught:
        model.log_probabilities(values, -1.0)
    assert one_line(caught).startswith("beta: got -1; allowed: a number >= 0")
    kind = {Ordinal: "rating", WeakComparison: "weak_comparison", Scale: "scale"}[type(model)]
    answered = Feedback(kind, FEATURES[:n], answer=0, beta=-1.0, model=model)
    with pytest.raises(ValueError, match="^beta: got -1"):
        rrc.GridBelief.uniform(REWARDS).update(answered)
    for beta in (0.0, 2.0):
        np.testing.assert_allclose(np.exp(model.log_probabilities(values, beta)).sum(-1), 1.0)


@pytest.mark.parametrize("model", [CHOICE, Ranking(), answers.SetValued([[0], [1, 2]]),
                                   answers.Weighted([1.0, 2.0, 3.0])])
def test_a_negative_beta_stays_allowed_where_the_model_normalises_at_any_beta(model):
    probabilities = np.exp(model.log_probabilities(RNG.normal(size=(7, 3)), -2.0))
    np.testing.assert_allclose(probabilities.sum(-1), 1.0)


# 11. the messages say what is wrong ---------------------------------------------------------

def test_numpy_scalars_are_numbers_and_a_string_is_not():
    candidates = [Feedback("comparison", FEATURES[:2], beta=2.0),
                  Feedback("comparison", FEATURES[2:4], beta=2.0)]
    belief = rrc.GridBelief.uniform(REWARDS)
    batch = rrc.best_queries(candidates, belief, rrc.InformationGain(), 2,
                             diversity=np.float32(1.0))
    assert len(batch) == 2
    with pytest.raises(ValueError) as caught:
        rrc.best_queries(candidates, belief, rrc.InformationGain(), 2, method="dpp",
                         temperature="a")
    assert one_line(caught).startswith("temperature: got 'a'; allowed: a number > 0")
    with pytest.raises(ValueError) as caught:
        rrc.best_queries(candidates, belief, rrc.InformationGain(), 2, diversity="a")
    assert one_line(caught).startswith("diversity: got 'a'")


def test_an_answer_too_unlikely_to_normalise_says_so():
    answered = Feedback.weak_comparison(ENV, FEATURES[:2], answer=0, margin=1e300)
    with pytest.raises(ValueError) as caught:
        rrc.GridBelief.uniform(REWARDS).update(answered)
    assert one_line(caught).startswith("log_likelihood: got at most -1e+300 at every reward")


# -- one error form: "<arg>: got <what>; allowed: <what>" --

# Converted on their own: kernels.py while it is split into a package, stats.py's verdicts while
# they move to the pipelines.
NOT_YET_CONVERTED = {"rrc/selection/kernels.py", "rrc/stats.py"}
OLD_FORMS = re.compile(r"\bmust (be|lie|have)\b|\bexpected\b[^;]*\bgot\b")


def raise_messages(source: str) -> list[tuple[int, str]]:
    """The source of every ``raise`` with a message in a module."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Raise) and node.exc is not None:
            text = ast.get_source_segment(source, node) or ""
            if '"' in text or "'" in text:
                found.append((node.lineno, text))
    return found


def test_the_scan_finds_the_old_forms():
    assert raise_messages('raise ValueError(f"n must be >= 1; got {n}")\n')
    assert OLD_FORMS.search('raise ValueError(f"n must be >= 1; got {n}")')
    assert OLD_FORMS.search('raise ValueError(f"x: expected shape (2,), got {s}")')
    assert not OLD_FORMS.search('raise ValueError(f"n: got {n}; allowed: an integer >= 1")')


def test_rrc_errors_say_got_and_allowed():
    root = Path(rrc.__file__).resolve().parent.parent
    old = [f"{path.relative_to(root).as_posix()}:{line}"
           for path in sorted((root / "rrc").rglob("*.py"))
           if path.relative_to(root).as_posix() not in NOT_YET_CONVERTED
           for line, text in raise_messages(path.read_text(encoding="utf-8"))
           if OLD_FORMS.search(text) and "_Bad(" not in text]
    assert not old, old
