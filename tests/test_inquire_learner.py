"""INQUIRE's learner (pipelines.linear_domain.inquire_learner), issue 30's teachers and readings
(pipelines.linear_domain.teachers) and the comparison (pipelines.linear_domain.comparison).

The references below are INQUIRE's formulas written literally, at a size where the literal
(query, answer, sample) arrays are small: the vectorised forms must agree with them.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import smoke_config

from pipelines import linear_domain, linear_domain_inquire
from pipelines.linear_domain import comparison
from pipelines.linear_domain.domain import LinearTeacher, sample_trajectories, true_reward
from pipelines.linear_domain.inquire_learner import (
    InquireLearner,
    Likelihood,
    _Packed,
    ascend,
    binary_gains,
    correction_gains,
    gradient_ascent,
    preference_gains,
    select_query,
)
from pipelines.linear_domain.teachers import (
    BetterThanShown,
    BoltzmannTeacher,
    LocalEditTeacher,
    make_teacher,
)


def unit_rows(rows):
    return rows / np.linalg.norm(rows, axis=1, keepdims=True)


@pytest.fixture(scope="module")
def problem():
    rng = np.random.default_rng(3)
    return unit_rows(rng.normal(size=(12, 8))), unit_rows(rng.normal(size=(30, 8)))


def literal_gains(probabilities):
    """INQUIRE's ``generate_gains_mat`` summed: ``prob[query, answer, sample]``."""
    m = probabilities.shape[-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = probabilities * np.log(m * probabilities
                                       / probabilities.sum(-1, keepdims=True))
    return np.nansum(terms, axis=(1, 2)) / m


def literal_probabilities(weights, features, beta):
    e = np.exp(beta * features @ weights.T)                     # [trajectory, sample]
    beats = e[None, :, :] / (e[None, :, :] + e[:, None, :])      # [i, j]: P(j beats i)
    n = len(features)
    first, second = np.triu_indices(n, 1)
    preference = np.stack([beats[first, second], beats[second, first]], axis=1)
    pairwise = beats / beats.sum(axis=1, keepdims=True)          # [shown, answer, sample]
    sample = np.zeros((n, n, len(weights)))
    for x in range(n):
        others = np.delete(np.arange(n), x)
        sample[x, others] = e[others] / e[others].sum(axis=0)
    p = e / e.sum(axis=0)
    yes = p / ((1 - p) / (n - 1) + p)
    binary = np.stack([yes, 1 - yes], axis=1)
    return preference, pairwise, sample, binary


def test_the_gains_are_inquires_formula_on_every_candidate(problem):
    weights, features = problem
    preference, pairwise, sample, binary = literal_probabilities(weights, features, 20.0)
    for ours, theirs in ((preference_gains(weights, features, 20.0), preference),
                         (correction_gains(weights, features, 20.0, "pairwise"), pairwise),
                         (correction_gains(weights, features, 20.0, "sample"), sample),
                         (binary_gains(weights, features, 20.0), binary)):
        np.testing.assert_allclose(ours, literal_gains(theirs), atol=2e-6)


@pytest.mark.parametrize("entries", [1, 97, 5_000])
def test_the_gains_do_not_depend_on_their_block_size_to_the_last_bit(problem, monkeypatch, entries):
    from pipelines.linear_domain import inquire_learner

    weights, features = problem
    weights = weights * 4.0  # logits more than 80 apart: the corrections' clamp binds
    default = [preference_gains(weights, features, 20.0),
               correction_gains(weights, features, 20.0, "pairwise")]
    monkeypatch.setattr(inquire_learner, "_CHUNK", entries)
    blocked = [preference_gains(weights, features, 20.0),
               correction_gains(weights, features, 20.0, "pairwise")]
    for first, second in zip(default, blocked, strict=True):
        np.testing.assert_array_equal(first, second)
        assert np.isfinite(first).all()


def test_the_answer_probabilities_are_normalised_and_the_gains_bounded(problem):
    weights, features = problem
    for probabilities in literal_probabilities(weights, features, 20.0):
        np.testing.assert_allclose(probabilities.sum(axis=1), 1.0, atol=1e-12)
    n = len(features)
    for gains, answers in ((preference_gains(weights, features, 5.0), 2),
                           (correction_gains(weights, features, 5.0), n),
                           (correction_gains(weights, features, 5.0, "sample"), n - 1),
                           (binary_gains(weights, features, 5.0), 2)):
        assert (gains >= 0).all() and (gains <= np.log(min(answers, len(weights))) + 1e-9).all()
    model = np.exp(BetterThanShown().log_probabilities(features[:5] @ weights.T, 20.0))
    np.testing.assert_allclose(model.sum(axis=-1), 1.0, atol=1e-12)


def test_a_query_is_the_best_of_the_best_modality_ties_to_the_first(problem):
    weights, features = problem
    query = select_query(weights, features, 20.0)
    best = {"comparison": preference_gains(weights, features, 20.0).max(),
            "correction": correction_gains(weights, features, 20.0).max(),
            "binary": binary_gains(weights, features, 20.0).max()}
    assert query.gain == pytest.approx(max(best.values()))
    assert query.modality == max(best, key=best.get)
    same = np.tile(features[:1], (4, 1))  # every candidate alike: all gains 0, the first wins
    assert select_query(weights, same, 20.0).modality == "comparison"


def test_the_gradient_is_the_log_likelihoods(problem):
    weights, features = problem
    answers = [Likelihood.preference(features[0], features[1], 20.0),
               Likelihood.correction(features[2], features[3], features, 20.0, "sample"),
               Likelihood.correction(features[4], features[5], features, 20.0, "pairwise"),
               Likelihood.binary(features[6], False, features[7:], 20.0),
               Likelihood.binary(features[7], True, features[8:], 20.0)]
    w = weights[:3]

    def total(point):
        return sum(answer.log_likelihood(point[None])[0] for answer in answers)

    numeric = np.array([[(total(p + 1e-6 * e) - total(p - 1e-6 * e)) / 2e-6 for e in np.eye(8)]
                        for p in w])
    np.testing.assert_allclose(_Packed(answers).gradient(w), numeric, atol=1e-5)
    assert all((answer.log_likelihood(weights) <= 1e-12).all() for answer in answers)


def literal_ascent(answers, start, rate=0.005, sample_threshold=0.01, opt_threshold=1e-5):
    """INQUIRE's ``gradient_descent`` loop for one sample, its sets read literally."""
    w, dist = start / np.linalg.norm(start), None
    while True:
        grads = np.zeros_like(w)
        for answer in answers:
            selected = answer.rows[answer.selected]
            s = np.exp(answer.beta * selected @ w)[:, None]
            c = np.exp(answer.beta * answer.rows @ w)[:, None]
            grads -= ((answer.beta * s * selected).sum(0) / s.sum()
                      - (answer.beta * c * answer.rows).sum(0) / c.sum())
        new = w - rate * grads
        new /= np.linalg.norm(new)
        if dist is None and np.linalg.norm(new - w) < sample_threshold:
            dist = w
        if np.linalg.norm(new - w) < opt_threshold:
            return dist, new
        w = new


def test_the_samples_climb_as_inquires_loop_each_to_unit_norm(problem):
    _, features = problem
    answers = [Likelihood.preference(features[0], features[1], 20.0),
               Likelihood.correction(features[2], features[3], features, 20.0, "pairwise")]
    starts = np.random.default_rng(0).normal(size=(5, 8))
    w_dist, w_opt = gradient_ascent(answers, 5, 8, None, starts=starts)
    for row, start in enumerate(starts):
        dist, opt = literal_ascent(answers, start)
        np.testing.assert_allclose(w_dist[row], dist, atol=1e-8)
        np.testing.assert_allclose(w_opt[row], opt, atol=1e-8)
    np.testing.assert_allclose(np.linalg.norm(w_opt, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(w_dist, axis=1), 1.0, atol=1e-12)
    assert ((w_opt @ features[0]) > (w_opt @ features[1])).all()  # the preference is obeyed


def test_the_ascents_bound_stops_the_restarts_it_reaches_and_counts_them(problem):
    _, features = problem
    answers = [Likelihood.preference(features[0], features[1], 20.0),
               Likelihood.correction(features[2], features[3], features, 20.0, "sample")]
    starts = np.random.default_rng(1).normal(size=(5, 8))
    converged = ascend(answers, 5, 8, None, starts=starts)
    assert converged[2] == 0
    with pytest.warns(RuntimeWarning, match="maximum iterations"):
        stopped = gradient_ascent(answers, 5, 8, None, starts=starts, max_iterations=1)
    dist, opt, capped = ascend(answers, 5, 8, None, starts=starts, max_iterations=1)
    assert capped == 5  # no restart settles in two steps
    np.testing.assert_array_equal(opt, stopped[1])
    np.testing.assert_array_equal(dist, stopped[0])
    assert not np.allclose(opt, converged[1])  # a stopped ascent is not the converged one


def test_without_answers_the_belief_is_the_restarts_drawn_as_inquire_draws_them():
    ours, theirs = np.random.RandomState(4), np.random.RandomState(4)
    w_dist, w_opt = gradient_ascent([], 6, 8, ours)
    loop = unit_rows(np.stack([theirs.normal(0, 1, 8) for _ in range(6)]))
    np.testing.assert_array_equal(w_dist, w_opt)
    np.testing.assert_allclose(w_opt, loop, atol=1e-15)


def test_the_learner_redraws_a_binary_answers_set_at_every_update(problem):
    weights, features = problem
    learner = InquireLearner(weights, 20.0, ["binary"])
    learner.record_binary(features[0], True)
    drawn = []

    def fresh(rng):
        drawn.append(1)
        return unit_rows(rng.normal(size=(20, 8)))

    rng = np.random.RandomState(0)
    learner.update(rng, fresh)
    learner.update(rng, fresh)
    assert len(drawn) == 2 and learner.n_answers == 1
    with pytest.raises(ValueError, match="^fresh: got None"):
        learner.update(rng)
    with pytest.raises(ValueError, match="^modalities: got"):
        InquireLearner(weights, 20.0, ["demonstration"])


# -- teachers --

def test_a_local_edit_is_the_best_of_its_neighbourhood_and_better_than_the_shown():
    reward = true_reward()
    pool = sample_trajectories(500, np.random.RandomState(0))
    teacher = LocalEditTeacher(reward, pool, neighbours=15, optimal=LinearTeacher(reward))
    given = 0
    for shown in sample_trajectories(30, np.random.RandomState(9)):
        near = teacher.neighbourhood(shown)
        edit = teacher.correction(shown)
        if edit is None:
            assert (near @ reward <= shown @ reward).all()
            continue
        given += 1
        assert edit @ reward > shown @ reward
        assert edit @ reward == pytest.approx((near @ reward).max())
        assert np.linalg.norm(edit - shown) <= np.sort(np.linalg.norm(pool - shown, axis=1))[14]
    assert given > 0
    with pytest.raises(ValueError, match="^neighbours: got"):
        LocalEditTeacher(reward, pool, neighbours=0)


def test_the_boltzmann_teacher_answers_with_the_learners_model():
    reward = true_reward()
    pool = sample_trajectories(200, np.random.RandomState(0))
    teacher = BoltzmannTeacher(reward, pool, 2.0, np.random.default_rng(0))
    pair = pool[:2]
    p_second = 1 / (1 + np.exp(-2.0 * (pair[1] - pair[0]) @ reward))
    picks = np.array([teacher.preference(pair) for _ in range(4000)])
    assert abs(picks.mean() - p_second) < 4 * np.sqrt(p_second * (1 - p_second) / 4000)
    edits = [teacher.correction(pool[0]) for _ in range(200)]
    rewards = [edit @ reward for edit in edits if edit is not None]
    assert np.mean(rewards) > pool[:, None].squeeze() @ reward @ np.ones(200) / 200
    with pytest.raises(ValueError, match="^teacher: got"):
        make_teacher("lazy", reward, None, pool, beta=1.0, rng=np.random.default_rng(0),
                     neighbours=3)


# -- the pipeline: both learners, every teacher and reading, at smoke size --

@pytest.fixture(scope="module")
def comparison_run(tmp_path_factory):
    outputs = tmp_path_factory.mktemp("linear_domain_inquire")
    config = linear_domain_inquire.validate(smoke_config("linear_domain_inquire", outputs))
    return config, linear_domain_inquire.run(config)["results"]


def test_every_cell_is_run_and_both_learners_share_the_start(comparison_run):
    config, results = comparison_run
    assert {"teacher", "reading", "candidates"} <= set(results.columns)
    cells = results.groupby(["method", "teacher", "reading", "candidates"]).size()
    # rrc: 3 teachers x 2 readings x 2 candidate sets; INQUIRE: 3 x 2, the full set only
    assert len(cells) == 3 * 2 * 2 + 3 * 2
    assert set(results.loc[results["method"].str.startswith("inquire"), "candidates"]) == {"full"}
    prior = results[results["query"] == 0].groupby(["reward_index", "run"])["distance"]
    assert (prior.nunique() == 1).all()  # INQUIRE's initial samples for every learner
    asked = results[results["query"] > 0]
    assert set(asked["kind"]) <= {"comparison", "correction", "binary"}
    assert results["distance"].between(0, 1).all()


def test_the_comparison_table_and_claims_come_from_the_table(comparison_run):
    _, results = comparison_run
    table = comparison.table(results, queries=(1, 2))
    assert set(table["learner"]) == {"rrc", "INQUIRE"}
    assert (table["runs"] == 2).all() and table["q2"].between(0, 1).all()
    text = comparison.markdown(results, queries=(1, 2))
    assert text.count("\n") == len(table) + 1
    claims = linear_domain_inquire.claims({"results": results})
    assert len(claims) == 3 and all(claim.evidence for claim in claims)
    assert {claim.figure for claim in claims} == {"linear_domain_inquire"}
    cpu = claims[-1]
    assert "full set" in cpu.evidence and "subset" in cpu.evidence
    # the smoke run stops before query 20, where (a) picks each learner's best reading
    assert claims[0].evidence.count("not run to query 20") == 3 and not claims[0].margins
    # (b) names the paired runs (2: the smoke run's rewards), not those of a query the short run
    # never reached, and gives the margins it compared
    reading = claims[1]
    assert "0 runs" not in reading.evidence and reading.evidence.count("2 runs") == 3
    assert reading.margins and all(m.threshold == pytest.approx(2 * m.stderr)
                                   for m in reading.margins)
    figures = linear_domain_inquire.plot({"results": results})
    assert set(figures) == {"linear_domain_inquire"}  # its own image, not linear_domain's
    assert len(figures["linear_domain_inquire"].axes) == 3


def test_a_comparison_run_splits_its_cpu_into_the_learners_and_the_worlds(comparison_run):
    _, results = comparison_run
    per_run = results.groupby(["method", "teacher", "reading", "candidates", "reward_index",
                               "run"])[["cpu_s", "world_cpu_s", "learner_cpu_s"]]
    assert (per_run.nunique() == 1).all().all()  # one value per run, on each of its rows
    runs = per_run.first()
    assert np.allclose(runs["learner_cpu_s"] + runs["world_cpu_s"], runs["cpu_s"], rtol=0,
                       atol=1e-9)
    assert (runs["world_cpu_s"] > 0).all() and (runs["learner_cpu_s"] > 0).all()
    assert "learner CPU s/run" in comparison.markdown(results, queries=(1,))
    cpu = linear_domain_inquire.claims({"results": results})[-1]
    assert "learner CPU s per run" in cpu.evidence
    whole = results.drop(columns=["world_cpu_s", "learner_cpu_s"])  # an older table: the run's
    assert "CPU s (teacher included)" in linear_domain_inquire.claims(
        {"results": whole})[-1].evidence


def test_the_world_clock_counts_the_teachers_answers_and_its_blocks_only():
    import time

    from pipelines.linear_domain import WorldClock

    def busy(seconds):
        end = time.process_time() + seconds
        while time.process_time() < end:
            pass

    class Slow:
        def preference(self, trajectories):
            busy(0.05)
            return 1

        def binary(self, trajectory):
            busy(0.05)
            return True

        def correction(self, trajectory):
            busy(0.05)
            return trajectory

    clock = WorldClock()
    teacher = clock.teacher(Slow())
    assert teacher.preference(None) == 1 and teacher.binary(None) is True
    assert teacher.correction("x") == "x"
    busy(0.1)  # outside the clock
    assert 0.15 <= clock.seconds < 0.25
    with clock:
        busy(0.05)
    assert 0.2 <= clock.seconds < 0.3


def test_the_comparison_has_its_own_outputs_and_linear_domain_refuses_its_axes(tmp_path):
    from pipelines.framework import ConfigError, registry

    entry = registry.figure("linear_domain_inquire")
    assert entry.group == "" and entry.name != linear_domain.FIGURE  # not in make beyond
    for axis in ("teachers=[optimal]", "readings=[pairwise]", "candidate_sets=[full]"):
        with pytest.raises(ConfigError) as error:
            linear_domain.validate(smoke_config("linear_domain", tmp_path, axis))
        message = str(error.value)
        assert message.startswith(axis.split("=")[0] + ": got") and "\n" not in message
        assert "pipelines.linear_domain_inquire" in message


def test_the_reproduction_follows_inquires_streams_run_after_run():
    from pipelines.linear_domain.domain import distance, initial_weight_samples, point_estimate
    from pipelines.linear_domain.reproduce import inquire_runs

    runs = list(inquire_runs("corr-only", runs=2, queries=2, samples=30, weight_samples=8))
    stream = np.random.RandomState(0)
    for _run, _, kinds, distances in runs:
        before = distance(point_estimate(initial_weight_samples(8, stream)), true_reward())
        assert distances[0] == pytest.approx(float(before), abs=1e-12)
        assert kinds == ["correction", "correction"] and len(distances) == 3
    with pytest.raises(ValueError, match="^agent: got"):
        next(inquire_runs("demo-only"))
