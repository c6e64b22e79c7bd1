"""INQUIRE's linear_dynamical_system domain (pipelines/linear_domain/lds.py, issue 30 point 6):
its draws in INQUIRE's order, its features, its optimum, its teacher and metrics, and the
linear_domain pipeline run in it on the smoke preset."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import smoke_config
from hypothesis import given, settings
from hypothesis import strategies as st

from pipelines import linear_domain
from pipelines.linear_domain import lds
from pipelines.linear_domain.lds import (
    N_FEATURES,
    STATE_SIZE,
    LDSSample,
    LDSTeacher,
    draw_tasks,
    dtw_distance,
    optimal_pool,
    performance,
    rollout,
    sample_controls,
    trajectory_features,
)

N = 200  # trajectories per sample and pool in these tests (the protocol's is 1000)


@pytest.fixture(scope="module")
def task():
    return draw_tasks(2, n_query_states=6, n_test_states=3)[0]


@pytest.fixture(scope="module")
def sample(task):
    return LDSSample.draw(N, np.random.RandomState(5), task.query_states[1], n_optimal=N)


def inquire_tasks(n_tasks, n_query, n_test):
    """INQUIRE's ``Task.__init__`` draws, one call at a time, from one RandomState(0)."""
    rng, tasks = np.random.RandomState(0), []
    for _ in range(n_tasks):
        query = [15 * rng.random(size=(4, 1)) for _ in range(n_query)]
        test = [15 * rng.random(size=(4, 1)) for _ in range(n_test)]
        reward = np.concatenate([np.ones(4), rng.normal(0, 0.25, size=(4,))])
        tasks.append((query, test, reward / np.linalg.norm(reward)))
    return tasks


def test_tasks_are_inquires_draws_in_its_order():
    ours = draw_tasks(3, n_query_states=5, n_test_states=2)
    for task, (query, test, reward) in zip(ours, inquire_tasks(3, 5, 2), strict=True):
        np.testing.assert_array_equal(task.query_states, np.hstack(query).T)
        np.testing.assert_array_equal(task.test_states, np.hstack(test).T)
        np.testing.assert_allclose(task.reward, reward, rtol=0, atol=1e-15)
        assert np.isclose(np.linalg.norm(task.reward), 1) and (task.reward[:STATE_SIZE] > 0).all()
    assert not np.allclose(ours[0].reward, ours[1].reward)  # tasks continue one stream


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 30))
def test_the_sampler_draws_inquires_numbers_in_inquires_order(seed, n):
    ours, inquire = np.random.RandomState(seed), np.random.RandomState(seed)
    controls = sample_controls(n, ours)
    loop = np.full((n, 15, STATE_SIZE), np.inf)  # uniform_sampling: one block per coordinate
    for i in range(STATE_SIZE):
        loop[:, :, i] = inquire.uniform(low=-1, high=1, size=(n, 15))
    np.testing.assert_array_equal(controls, loop)
    assert ours.random_sample() == inquire.random_sample()  # the generator is left alike


def test_the_rollout_adds_each_held_control_to_the_state_in_inquires_order(task):
    controls = sample_controls(3, np.random.RandomState(1))
    states, actions = rollout(task.query_states[0], controls)
    assert states.shape == actions.shape == (3, 90, STATE_SIZE)
    for trajectory in range(3):
        state = task.query_states[0].copy()
        for step, control in enumerate(controls[trajectory].repeat(6, axis=0)):
            np.testing.assert_array_equal(states[trajectory, step], state)
            np.testing.assert_array_equal(actions[trajectory, step], control)
            state = state + control


def test_features_are_finite_in_the_unit_interval_and_the_means_of_exp_minus_abs(sample):
    features = sample.features
    assert features.shape == (N, N_FEATURES) and np.isfinite(features).all()
    assert ((features > 0) & (features <= 1)).all()
    np.testing.assert_allclose(features[:, :STATE_SIZE],
                               np.exp(-np.abs(sample.states)).mean(axis=1), rtol=1e-14)
    # a trajectory that sits at the goal without effort scores 1 on every feature
    assert trajectory_features(np.zeros((1, 90, 4)), np.zeros((1, 90, 4))).tolist() == [[1.0] * 8]


def test_a_sample_is_deterministic_for_a_seed_and_differs_across_seeds(task):
    state = task.query_states[0]
    first, again = (LDSSample.draw(50, np.random.RandomState(7), state) for _ in range(2))
    np.testing.assert_array_equal(first.features, again.features)
    other = LDSSample.draw(50, np.random.RandomState(8), state)
    assert not np.allclose(first.features, other.features)
    assert not np.allclose(first.features, LDSSample.draw(50, np.random.RandomState(7),
                                                          task.query_states[1]).features)


def test_the_optimal_trajectory_beats_every_trajectory_of_its_pool_for_every_reward(task, sample):
    pool = optimal_pool(sample.start_state, N)
    rng = np.random.default_rng(0)
    for reward in [task.reward, -task.reward, *rng.normal(size=(5, N_FEATURES))]:
        best = sample.optimal_trajectory(reward)
        assert best @ reward >= (pool @ reward).max() - 1e-12
        assert any((best == row).all() for row in pool)
    # the pool is the teacher's first batch there: the optimum beats the binary pool too
    teacher = LDSTeacher(task.reward, n_samples=N, n_optimal=N).at(sample)
    assert teacher.optimum() @ task.reward >= (teacher.binary_pool @ task.reward).max() - 1e-12
    # and it is the same sample as a fresh RandomState(0) draw at that state
    np.testing.assert_array_equal(
        pool, LDSSample.draw(N, np.random.RandomState(0), sample.start_state).features)


def plain_dtw(a, b):
    """dtw-python's default (symmetric2, Euclidean, normalised by n + m), one cell at a time."""
    n, m = len(a), len(b)
    cost = np.full((n, m), np.inf)
    for i in range(n):
        for j in range(m):
            d = float(np.linalg.norm(a[i] - b[j]))
            if i == j == 0:
                cost[i, j] = d
                continue
            steps = []
            if i and j:
                steps.append(cost[i - 1, j - 1] + 2 * d)
            if i:
                steps.append(cost[i - 1, j] + d)
            if j:
                steps.append(cost[i, j - 1] + d)
            cost[i, j] = min(steps)
    return cost[-1, -1] / (n + m)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 9), m=st.integers(1, 9))
def test_dtw_is_the_symmetric2_recursion_normalised_by_the_lengths(seed, n, m):
    rng = np.random.default_rng(seed)
    paths, reference = rng.normal(size=(3, n, 2)), rng.normal(size=(m, 2))
    np.testing.assert_allclose(dtw_distance(paths, reference),
                               [plain_dtw(path, reference) for path in paths], rtol=1e-12)
    assert dtw_distance(reference[None], reference)[0] == 0.0


def test_the_binary_answer_is_the_threshold_rule_at_the_querys_state(task, sample):
    teacher = LDSTeacher(task.reward, n_samples=N, n_optimal=N).at(sample)
    rewards = np.sort(teacher.binary_pool @ task.reward)
    assert teacher.threshold == rewards[int(np.ceil(0.75 * (N - 1)))]
    for xi in sample.features[:20]:
        assert teacher.binary(xi) == bool(xi @ task.reward >= teacher.threshold)
    elsewhere = LDSTeacher(task.reward, n_samples=N, n_optimal=N).at(
        LDSSample.draw(N, np.random.RandomState(5), task.query_states[2], n_optimal=N))
    assert elsewhere.threshold != teacher.threshold  # the pool is drawn at the query's state


def test_a_correction_is_at_least_as_good_and_trades_gain_against_distance(task, sample):
    teacher = LDSTeacher(task.reward, n_samples=N, n_optimal=N).at(sample)
    for xi in sample.features[:3]:
        corrected = teacher.correction(xi)
        assert corrected is not None and corrected @ task.reward >= xi @ task.reward
    # shown the optimum (a sample drawn as the optimum's pool holds it), the teacher says nothing
    pool = LDSSample.draw(N, np.random.RandomState(0), sample.start_state, n_optimal=N)
    at_pool = LDSTeacher(task.reward, n_samples=N, n_optimal=N).at(pool)
    assert at_pool.correction(at_pool.optimum()) is None
    with pytest.raises(ValueError, match="not in the sample"):
        teacher.correction(np.full(N_FEATURES, 0.5))
    with pytest.raises(RuntimeError, match=r"LDSTeacher.at\(sample\)"):
        LDSTeacher(task.reward).binary(sample.features[0])


def test_performance_is_1_for_the_true_reward_0_for_its_opposite_and_in_between(task):
    assert performance(task.reward, task, N) == pytest.approx(1.0)
    assert performance(-task.reward, task, N) == pytest.approx(0.0)
    others = np.random.default_rng(2).normal(size=(20, N_FEATURES))
    scores = performance(others, task, N)
    assert scores.shape == (20,) and ((scores >= 0) & (scores <= 1)).all()


def test_the_agents_query_samples_start_at_inquires_query_states_runs_in_sequence(task):
    samples = lds.agent_samples(task, 0, 2, 30, 10, n_optimal=30)
    first = [(index, next(samples)) for index in range(4)]
    second = next(lds.agent_samples(task, 1, 2, 30, 10, n_optimal=30))
    np.testing.assert_array_equal(second.features, first[2][1].features)
    assert [s.start_state.tolist() for _, s in first] == task.query_states[:4].tolist()
    with pytest.raises(ValueError, match="query states"):
        next(lds.agent_samples(task, 3, 2, 30, 10))


def test_the_pipeline_runs_in_this_domain_on_the_smoke_preset(tmp_path):
    config = linear_domain.validate(smoke_config("linear_domain", tmp_path,
                                                 "domain=linear_dynamical_system"))
    results = linear_domain.run(config)["results"]
    assert set(results["domain"]) == {"linear_dynamical_system"}
    assert set(results["method"]) == set(config.methods)
    assert np.isfinite(results[["distance", "performance"]]).all().all()
    assert results["performance"].between(0, 1).all()
    start = results[results["query"] == 0]
    assert start.groupby(["reward_index", "run"])["distance"].nunique().eq(1).all()
    last = results[results["query"] == config.queries]
    assert last["distance"].mean() < start["distance"].mean()
    goal = next(c for c in linear_domain.claims({"results": results}) if "goal" in c.claim)
    assert not goal.passed and "linear_combo" in goal.evidence
    assert linear_domain.plot({"results": results})


def test_the_restarts_are_the_agents_next_draws_and_leave_its_samples_unchanged(task):
    plain = lds.agent_samples(task, 1, 2, 30, 10, n_optimal=30)
    paired = lds.agent_samples(task, 1, 2, 30, 10, n_optimal=30, with_restarts=True)
    for _ in range(3):
        sample, restarts = next(paired)
        np.testing.assert_array_equal(sample.features, next(plain).features)
        assert restarts.shape == (10, N_FEATURES)
        np.testing.assert_allclose(np.linalg.norm(restarts, axis=1), 1.0, atol=1e-12)
    first, second = (next(lds.agent_samples(task, 0, 2, 30, 10, with_restarts=True))[1]
                     for _ in range(2))
    np.testing.assert_array_equal(first, second)


def test_inquires_learner_and_both_readings_run_in_this_domain(tmp_path):
    config = linear_domain.comparison_config(smoke_config(
        "linear_domain", tmp_path, "domain=linear_dynamical_system", "queries=3",
        "methods=[all_kinds,inquire_no_demos,inquire_binary]", "readings=[sample,pairwise]"))
    results = linear_domain.run(config)["results"]
    runs = config.runs + (config.true_rewards - 1) * config.runs_per_other_reward
    cells = results.groupby(["method", "reading"]).size()
    assert cells.to_dict() == {cell: runs * (config.queries + 1) for cell in [
        ("all_kinds", "pairwise"), ("all_kinds", "sample"), ("inquire_binary", "none"),
        ("inquire_no_demos", "pairwise"), ("inquire_no_demos", "sample")]}
    asked = results[(results["method"] == "inquire_binary") & (results["query"] > 0)]
    assert set(asked["kind"]) == {"binary"} and asked["answered"].all()
    assert results["performance"].between(0, 1).all()
    # both learners start from the same weight samples: one estimate at query 0 per run
    start = results[results["query"] == 0]
    spread = start.groupby(["reward_index", "run"])["distance"].agg(np.ptp)
    assert (spread < 1e-9).all()


def test_a_binary_answer_redraws_its_set_with_its_own_sampler():
    from pipelines.linear_domain.inquire_learner import InquireLearner

    rng = np.random.RandomState(0)
    features = rng.uniform(size=(20, N_FEATURES))
    calls = []

    def own(generator):
        calls.append(generator)
        return features

    learner = InquireLearner(rng.normal(size=(5, N_FEATURES)), 5.0, ["binary"])
    learner.record_binary(features[0], True, fresh=own)
    learner.update(rng)  # no update-wide sampler needed: the answer has its own
    learner.update(rng, fresh=lambda generator: pytest.fail("the answer's own sampler wins"))
    assert calls == [rng, rng]


def test_the_local_edit_is_the_best_of_the_nearest_by_this_domains_distance(task, sample):
    from pipelines.linear_domain.teachers import make_teacher

    at = LDSTeacher(task.reward, n_samples=N, n_optimal=N).at(sample)
    pool = at.binary_pool
    teacher = make_teacher("local_edit", task.reward, at, pool, beta=20.0,
                           rng=np.random.default_rng(0), neighbours=15,
                           distances=at.pool_distances)
    for index in range(0, N, 25):
        shown = sample.features[index]
        # the neighbourhood: the 15 pool trajectories nearest by the DTW of the state paths
        path = sample.states[index, :, :2]
        own = dtw_distance(next(lds._pool_batches(sample.start_state, N, at.seed, N, 1))
                           .states[:, :, :2], path)
        near = pool[np.argsort(own, kind="stable")[:15]]
        edit = teacher.correction(shown)
        rewards = near @ task.reward
        if rewards.max() > shown @ task.reward:
            np.testing.assert_array_equal(edit, near[np.argmax(rewards)])
        else:
            assert edit is None
        assert teacher.binary(shown) == at.binary(shown)  # labels are the optimal teacher's
    assert not np.allclose(at.pool_distances(sample.features[0]),
                           np.linalg.norm(pool - sample.features[0], axis=1))


def test_every_teacher_runs_in_this_domain_at_each_querys_state(tmp_path):
    config = linear_domain.comparison_config(smoke_config(
        "linear_domain", tmp_path, "domain=linear_dynamical_system", "queries=3",
        "methods=[all_kinds,inquire_no_demos]", "teachers=[optimal,boltzmann,local_edit]",
        "readings=[sample,pairwise]", "teacher_neighbours=10"))
    results = linear_domain.run(config)["results"]
    runs = config.runs + (config.true_rewards - 1) * config.runs_per_other_reward
    cells = results.groupby(["method", "teacher", "reading"]).size()
    assert len(cells) == 2 * 3 * 2 and (cells == runs * (config.queries + 1)).all()
    assert np.isfinite(results[["distance", "performance"]]).all().all()
    # both learners see the same start under every teacher
    start = results[results["query"] == 0]
    assert (start.groupby(["reward_index", "run"])["distance"].agg(np.ptp) < 1e-9).all()
    # the teachers answer differently: the curves of one learner differ between teachers
    mine = results[(results["method"] == "all_kinds") & (results["reading"] == "sample")]
    by_teacher = mine.pivot_table(index=["reward_index", "run", "query"], columns="teacher",
                                  values="distance")
    assert not np.allclose(by_teacher["optimal"], by_teacher["boltzmann"])
    assert linear_domain.plot({"results": results})
