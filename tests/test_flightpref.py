"""FlightPref (D-35): the data and its checksums, the two readings of an utterance, the exact
posterior, the paper's evaluation, and the pipeline on its smoke preset."""

from __future__ import annotations

import hashlib
import itertools
import shutil

import numpy as np
import pytest
from conftest import REPO_ROOT, smoke_config
from scipy.special import logsumexp

import rrc
from pipelines import flightpref
from pipelines.framework import ConfigError

DATA = REPO_ROOT / "data" / "flightpref"


@pytest.fixture(scope="module")
def data():
    return flightpref.data.load(DATA)


@pytest.fixture(scope="module")
def small(data):
    """A grounding fitted on 40 train games (few iterations), with its smoke config."""
    config = flightpref.validate(smoke_config("flightpref", "unused"))
    grounding = flightpref.grounding.fit(data.train[:40], config, np.random.default_rng(0))
    return config, grounding


# --- the data -----------------------------------------------------------------------------------

def test_the_loader_reads_the_release(data):
    assert len(data.train) == 722 and len(data.eval) == 90
    assert sum(len([r for r in g.rounds if r.utterance]) for g in data.train) == 2248
    assert sum(len(flightpref.data.scored_rounds(g)) for g in data.eval) == 268
    assert data.eval_sets.shape == (1000, 3, 8)
    levels = set(flightpref.grounding.reward_grid((-1.0, -0.5, 0.0, 0.5, 1.0)).ravel())
    assert all(set(g.reward) <= levels for g in (*data.train, *data.eval))
    assert max(len(flightpref.data.scored_rounds(g)) for g in data.eval) <= 6


def test_the_recorded_checksums_are_the_files_and_the_release_list():
    listed = dict(line.split()[::-1] for line in (DATA / "SHA256SUMS").read_text().splitlines())
    assert listed == flightpref.data.CHECKSUMS
    for name, digest in flightpref.data.CHECKSUMS.items():
        assert hashlib.sha256((DATA / name).read_bytes()).hexdigest() == digest
    assert (DATA / "LICENSE").read_text().startswith("MIT License")


def test_an_altered_or_missing_file_is_one_line(tmp_path):
    for name in flightpref.data.CHECKSUMS:
        shutil.copy(DATA / name, tmp_path / name)
    altered = bytearray((tmp_path / "eval.json").read_bytes())
    altered[-2] ^= 1
    (tmp_path / "eval.json").write_bytes(bytes(altered))
    with pytest.raises(ConfigError, match=r"eval\.json: got sha256 \w+\.\.\.; allowed: ") as bad:
        flightpref.data.load(tmp_path)
    assert "\n" not in str(bad.value)
    (tmp_path / "eval.json").unlink()
    with pytest.raises(ConfigError, match=r"eval\.json: got .*; allowed: the FlightPref") as gone:
        flightpref.data.load(tmp_path)
    assert "\n" not in str(gone.value)


# --- the readings -------------------------------------------------------------------------------

def test_the_listener_and_both_readings_are_distributions_over_the_utterances(small, data):
    config, grounding = small
    grid = flightpref.grounding.reward_grid(tuple(config.levels))
    log_z = flightpref.grounding.log_normaliser(
        grid, np.asarray(grounding.x_norm @ grounding.speaker), config.beta_reward)
    options = data.eval[0].rounds[0].options
    listener = flightpref.grounding.listener_probabilities(grounding, grounding.x_norm, options)
    np.testing.assert_allclose(listener.sum(axis=1), 1.0, rtol=1e-12)
    readings = [flightpref.grounding.reading_log_likelihoods(grounding, grounding.x_norm[[u]],
                                                             options, grid, log_z, config)
                for u in range(grounding.x_norm.shape[0])]
    for reading in ("action", "reward", "mixed"):
        table = np.stack([r[reading] for r in readings])  # [utterance, reward]
        assert np.isfinite(table).all()
        # float32 products in the normaliser: the sums are one to that precision
        np.testing.assert_allclose(np.exp(logsumexp(table, axis=0)), 1.0, atol=1e-5)


def test_the_fit_is_deterministic_for_a_seed(data):
    config = flightpref.validate(smoke_config("flightpref", "unused"))
    first, again = (flightpref.grounding.fit(data.train[:20], config, np.random.default_rng(3))
                    for _ in range(2))
    for name in ("listener", "speaker", "regression"):
        np.testing.assert_array_equal(getattr(first, name), getattr(again, name))
    np.testing.assert_array_equal(first.x_norm.toarray(), again.x_norm.toarray())
    other = flightpref.grounding.fit(data.train[:20], config, np.random.default_rng(4))
    assert not np.array_equal(first.x_norm.toarray(), other.x_norm.toarray())


def test_the_exact_posterior_matches_a_brute_force_loop(small, data):
    """On the grid {-1, 1}^8 (256 rewards): Eq. 1, the action reading and their mixture
    written reward by reward, utterance by utterance, then Bayes' rule by hand."""
    config, grounding = small
    config = config.model_copy(update={"levels": [-1.0, 1.0], "mixture": 0.3})
    grid = np.array(list(itertools.product([-1.0, 1.0], repeat=8)))
    phi = np.asarray(grounding.x_norm @ grounding.speaker)
    log_z = flightpref.grounding.log_normaliser(grid, phi, config.beta_reward)
    game = data.eval[1]
    rounds = flightpref.data.scored_rounds(game)[:3]
    belief = rrc.GridBelief.uniform(grid)
    brute = np.ones(len(grid))
    for round_ in rounds:
        x = grounding.vocabulary.encode([round_.utterance])
        belief = belief.condition(flightpref.grounding.reading_log_likelihoods(
            grounding, x, round_.options, grid, log_z, config)["mixed"])
        asked = flightpref.grounding.listener_probabilities(grounding, x, round_.options)[0]
        typical = flightpref.grounding.listener_probabilities(grounding, grounding.x_norm,
                                                    round_.options).sum(axis=0)
        direction = np.asarray(x @ grounding.speaker).ravel()
        for i, reward in enumerate(grid):
            values = config.beta_action * (round_.options @ reward)
            policy = np.exp(values - values.max()) / np.exp(values - values.max()).sum()
            action = (policy * asked).sum() / (policy * typical).sum()
            words = np.exp(config.beta_reward * reward @ direction) / np.sum(
                [np.exp(config.beta_reward * reward @ p) for p in phi])
            brute[i] *= config.mixture * action + (1 - config.mixture) * words
    brute /= brute.sum()
    np.testing.assert_allclose(belief.probabilities, brute, rtol=1e-4, atol=1e-12)
    np.testing.assert_allclose(belief.mean(), brute @ grid, atol=1e-6)


# --- the evaluation -----------------------------------------------------------------------------

def test_the_true_reward_scores_everything_and_a_uniform_belief_the_tie_breaking_rate(data):
    truth = data.eval[0].reward
    perfect = flightpref.tasks.score(truth, truth, data.eval_sets)
    assert perfect == {"accuracy": 1.0, "regret": 0.0, "l2": 0.0}
    grid = flightpref.grounding.reward_grid((-1.0, -0.5, 0.0, 0.5, 1.0))
    uniform = rrc.GridBelief.uniform(grid).mean()  # zero up to rounding: every option ties
    assert np.abs(uniform).max() < 1e-9
    best, values = flightpref.tasks.picks(data.eval_sets, truth)
    first_is_best = float((best == 0).mean())
    scored = flightpref.tasks.score(uniform, truth, data.eval_sets)
    assert scored["accuracy"] == pytest.approx(first_is_best)
    assert scored["regret"] == pytest.approx(float((values.max(axis=1) - values[:, 0]).mean()))
    assert scored["l2"] == pytest.approx(float(np.linalg.norm(truth)), abs=1e-9)


def test_a_hand_computed_case():
    sets = np.zeros((2, 3, 8))
    sets[0, :, 7] = [0.9, 0.1, 0.5]       # prices: the second flight is the cheapest
    sets[1, :, 0] = [0.2, 0.6, 0.6]       # arrivals: the last two tie for the earliest... latest
    truth = np.zeros(8)
    truth[7] = -1.0                        # cheap, and nothing else matters
    estimate = np.zeros(8)
    estimate[0] = 1.0                      # reads "arrive early" instead
    result = flightpref.tasks.score(estimate, truth, sets)
    # set 0: the estimate ties all three (picks the first, 0.9), truth picks 1: wrong, regret
    # 0.8; set 1: the estimate picks option 1 (first of the tie), truth ties all (picks 0)
    assert result["accuracy"] == 0.0
    assert result["regret"] == pytest.approx((0.8 + 0.0) / 2)
    assert result["l2"] == pytest.approx(np.sqrt(2))


# --- the pipeline -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    outputs = tmp_path_factory.mktemp("flightpref")
    config = flightpref.validate(smoke_config("flightpref", outputs))
    return config, flightpref.run(config)


def test_the_smoke_run_scores_every_reading_after_every_utterance(smoke, data):
    config, tables = smoke
    results = tables["results"]
    expected = sum(len(flightpref.data.scored_rounds(g)) for g in data.eval[:config.games])
    assert len(results) == expected * len(flightpref.config.READINGS)
    assert set(results["reading"]) == set(flightpref.config.READINGS)
    assert results["accuracy"].between(0, 1).all() and (results["regret"] >= -1e-12).all()
    assert results.groupby(["game", "reading"])["utterances"].apply(
        lambda s: list(s) == list(range(1, len(s) + 1))).all()
    headline = tables["headline"].set_index("reading")
    for reading in flightpref.config.READINGS:
        part = results[results["reading"] == reading]
        assert headline.loc[reading, "accuracy"] == pytest.approx(part["accuracy"].mean())
        assert headline.loc[reading, "rounds"] == expected


def test_the_smoke_figure_and_claims(smoke):
    _, tables = smoke
    assert list(flightpref.plot(tables)) == ["flightpref"]
    claims = flightpref.claims(tables)
    assert len(claims) == 3
    assert all("games" in c.evidence for c in claims[:2])
    assert "rounds" in claims[2].evidence and "59.1%" in claims[2].evidence


def test_the_pipeline_entry_writes_the_tables_and_the_report(tmp_path):
    import subprocess
    import sys

    run = subprocess.run(
        [sys.executable, "-m", "pipelines.flightpref", "experiment=flightpref_smoke",
         f"paths.outputs={tmp_path}", "n_jobs=1", "progress=false", "games=2"],
        cwd=REPO_ROOT, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    folder = tmp_path / "results" / "flightpref"
    assert (folder / "results.csv").is_file() and (folder / "headline.csv").is_file()
    assert (tmp_path / "figures").is_dir() and (tmp_path / "report" / "claims.csv").is_file()


def test_a_bad_data_folder_stops_the_entry_with_one_line(tmp_path):
    import subprocess
    import sys

    run = subprocess.run(
        [sys.executable, "-m", "pipelines.flightpref", "experiment=flightpref_smoke",
         f"paths.outputs={tmp_path / 'out'}", f"data={tmp_path}", "n_jobs=1"],
        cwd=REPO_ROOT, capture_output=True, text=True, timeout=600)
    assert run.returncode == 2
    assert run.stderr.strip().splitlines()[-1].startswith(f"error: {tmp_path}")


def test_the_full_and_the_smoke_sizes_pass_the_estimate_and_a_huge_grid_does_not():
    from conftest import compose_config

    from pipelines.framework import check_resources

    paper = flightpref.validate(compose_config("flightpref"))
    smoke = flightpref.validate(compose_config("flightpref", ["experiment=flightpref_smoke"]))
    for config in (paper, smoke):
        assert check_resources(config, flightpref.estimate, paper).memory > 0
    assert flightpref.estimate(smoke).work < flightpref.estimate(paper).work
    huge = flightpref.validate(compose_config("flightpref", [
        "levels=[-1.0,-0.75,-0.5,-0.25,0.0,0.25,0.5,0.75,1.0,1.25,1.5]"]))
    with pytest.raises(ConfigError, match=r"; allowed: a smaller .*allow_large=true"):
        check_resources(huge, flightpref.estimate, paper)


@pytest.mark.parametrize(("override", "message"), [
    ("beta_action=-1", r"^beta_action: got -1.0; allowed: a beta >= 0 \(or set allow_negative"),
    ("beta_reward=0", r"^beta_reward: got 0; allowed: a number > 0$"),
    ("beta_reward=1e5", r"^beta_reward: got 100000.0; allowed: a number <= 10000$"),
])
def test_the_betas_are_the_configs_shared_beta_type(override, message):
    """beta_action and beta_reward are ``pipelines.framework.Beta`` (beta_reward also > 0):
    a refusal is one line naming the key."""
    from conftest import compose_config

    with pytest.raises(ConfigError, match=message) as refused:
        flightpref.validate(compose_config("flightpref", [override]))
    assert "\n" not in str(refused.value)
