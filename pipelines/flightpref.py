"""Beyond the paper: real people's words, FlightPref (Lin, Fried, Klein & Dragan, ACL 2022; D-35).

People were given a reward over 8 flight features, saw 3 flights, and wrote what they wanted in
their own words; the reward behind every sentence is known. The data (data/flightpref/, MIT, as
released) is loaded with its checksums checked (:func:`load`).

**The grounding**, fitted on train.json's rounds only (CPU, no pretrained weights): an
utterance is a bag of its words and word pairs (:class:`Vocabulary`), and two readings of it:

- the **action** reading, a listener ``L0(a | u, C)``: a softmax over the 3 options of
  ``x(u)^T M g(a, C)``, ``g`` an option's features, their difference from the options' mean and
  which option is the lowest / highest on each numeric feature; fitted on the flight each round
  asks for (``optimal_index``). As a reading of the reward it is instruction following, then
  inverse RL: ``P(u | r, C) = sum_a L0(a | u, C) pi(a | r, C) / sum_a pi(a | r, C) S_a(C)``,
  ``pi`` Boltzmann over the options with ``beta_action``, ``S_a(C)`` the listener's sum over the
  normalising utterances (so that it is a distribution over the same utterances as the other);
- the **reward** reading, a literal speaker, Eq. 1 over utterances:
  ``P(u | r) = exp(beta_reward r . phi(u)) / sum_u' exp(beta_reward r . phi(u'))``,
  ``phi(u) = W^T x(u)`` what ``u`` reveals about ``r``; ``W`` is fitted by maximum likelihood with
  every train utterance in the normaliser, which at evaluation is the sum over a fixed draw of
  ``normaliser_utterances`` of them;
- the **mixed** reading, as the paper's nearsightedness mixes them:
  ``lambda P_action + (1 - lambda) P_reward`` (``mixture`` is lambda);
- the **regression** baseline: ridge regression from the words to the reward's weights, the
  mean of a game's predictions so far.

The belief is exact (:class:`rrc.GridBelief`) over the 5^8 = 390,625 rewards of the grid
``{-1, -0.5, 0, 0.5, 1}^8`` the rewards were drawn from, uniform before the first utterance.

**The evaluation** is the paper's script's (``evaluate_l0.py``): one belief per eval game; only
the rounds with an utterance and ``final_correct``; after each one, the posterior mean rates the
1000 held-out option sets, correct when it picks the flight the true reward picks (the first of
ties, both, within ``TIE``), with the regret (the true reward's loss) and the L2 distance of the
mean to the true reward. Table ``results``: one row per (game, reading, utterances observed):
``game``, ``reading``, ``utterances``, ``accuracy``, ``regret``, ``l2``. The paper's headline
number is the mean over every evaluation round (:func:`headline`); the claims (D-35) were fixed
before the full-size run.
"""

from __future__ import annotations

import hashlib
import io
import itertools
import json
import re
from collections import Counter
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Annotated

import numpy as np
import scipy.sparse
from pydantic import AfterValidator, Field
from scipy.special import log_softmax

import rrc
from pipelines.framework import (
    CONF_DIR,
    Base,
    Claim,
    ConfigError,
    Resources,
    Schema,
    distinct,
    hydra_entry,
    lazy,
    run_tasks,
    validator,
    verdict,
)
from rrc.stats import NOISE_STDERRS, paired_difference

pd = lazy("pandas")

FIGURE = "flightpref"
GROUP = "beyond"
KNOWN_FAILURES = ("goal: the mixed reading",)  # D-35
READINGS = ("action", "reward", "mixed", "regression")
FEATURES = ("arrival", "american", "delta", "jetblue", "southwest", "longest_stop", "stops",
            "price")
NUMERIC = (0, 5, 6, 7)
"""The features that are not one-hot (arrival, longest stop, stops, price)."""
CHECKSUMS = {
    "train.json": "d270986be41fbdc1a058e19ef08d2371b77b7b1d570d92b3295b4d9091a7f8e3",
    "eval.json": "5b504b16453dac64ed80aa426de2c75f843621245251289b83e74a83bc7502f5",
    "eval_sets.npy": "a65f3167edd7fc585f55ef0ba16f3f71d81c745c24777c92f6b4c86f9523368c",
}
"""sha256 of the released files (data/flightpref/SHA256SUMS)."""
PAPER = {"mixed": 0.591, "reward": 0.578, "action": 0.528}
"""The paper's held-out accuracy: full (action + reward), reward-only, action-only."""
GOAL = PAPER["mixed"]
TIE = 1e-9
"""Option values within this of the best count as tied (the first of them is picked)."""
REPO_ROOT = CONF_DIR.parent


# --- config -----------------------------------------------------------------------------------

class Grounding(Schema):
    min_count: int = Field(ge=1)          # a word or word pair kept if in this many train rounds
    l2_listener: float = Field(ge=0)      # the action listener's ridge penalty (mean loss)
    l2_speaker: float = Field(ge=0)       # the reward speaker's ridge penalty (mean loss)
    ridge: float = Field(gt=0)            # the regression baseline's ridge penalty
    max_iterations: int = Field(ge=1)     # L-BFGS iterations of each fit
    normaliser_utterances: int = Field(ge=2)  # train utterances in the speaker's normaliser


class Config(Base):
    data: str = Field(min_length=1)       # the data folder, relative to the repository
    grounding: Grounding
    beta_action: float = Field(ge=0)      # pi(a | r, C): the speaker's choice among the options
    beta_reward: float = Field(gt=0)      # Eq. 1's beta over utterances (1: the fitted scale)
    mixture: float = Field(ge=0, le=1)    # lambda: the action reading's weight (nearsightedness)
    levels: Annotated[list[float], Field(min_length=2), AfterValidator(distinct)]
    games: int | None = Field(default=None, ge=1)  # the first eval games (None: all)
    validation: bool = False              # true: train minus a validation split, scored on it
    validation_share: float = Field(default=0.2, gt=0, lt=1)


validate = validator(Config)


def estimate(config: Config) -> Resources:
    """Peak memory and work: the grid's rewards and the normaliser over it."""
    n = len(config.levels) ** len(FEATURES)
    m = config.grounding.normaliser_utterances
    return Resources(8.0 * n * (len(FEATURES) + 8) + 4.0 * 20_000 * m, n * m * 4,
                     ("levels", "grounding.normaliser_utterances"))


# --- the data ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class Round:
    options: np.ndarray          # (3, 8)
    utterance: str | None
    optimal_index: int
    final_correct: bool          # train.json has no such key: True


@dataclass(frozen=True)
class Game:
    reward: np.ndarray           # (8,)
    rounds: tuple[Round, ...]


@dataclass(frozen=True)
class FlightPref:
    train: tuple[Game, ...]
    eval: tuple[Game, ...]
    eval_sets: np.ndarray        # (1000, 3, 8)


def data_folder(path: str) -> Path:
    folder = Path(path)
    return folder if folder.is_absolute() else REPO_ROOT / folder


def _checked_bytes(folder: Path, name: str) -> bytes:
    path = folder / name
    try:
        data = path.read_bytes()
    except OSError as error:
        raise ConfigError(f"{path}: got {error.strerror or 'an unreadable file'}; allowed: the "
                          f"FlightPref release's {name} (sha256 {CHECKSUMS[name][:12]}...)"
                          ) from None
    digest = hashlib.sha256(data).hexdigest()
    if digest != CHECKSUMS[name]:
        raise ConfigError(f"{path}: got sha256 {digest[:12]}...; allowed: the FlightPref "
                          f"release's {name} (sha256 {CHECKSUMS[name][:12]}...)")
    return data


def _games(data: bytes) -> tuple[Game, ...]:
    return tuple(Game(np.asarray(game["reward_function"], dtype=float), tuple(
        Round(np.asarray(r["options"], dtype=float), r["utterance"], int(r["optimal_index"]),
              bool(r.get("final_correct", True))) for r in game["rounds"]))
        for game in json.loads(data))


def load(folder: str | Path) -> FlightPref:
    """The three files of ``folder``, each checked against :data:`CHECKSUMS` (a missing or
    altered file is one line, a :class:`ConfigError`)."""
    folder = data_folder(str(folder))
    train, held_out = (_games(_checked_bytes(folder, name)) for name in ("train.json",
                                                                         "eval.json"))
    sets = np.load(io.BytesIO(_checked_bytes(folder, "eval_sets.npy")))
    return FlightPref(train, held_out, sets)


def scored_rounds(game: Game) -> list[Round]:
    """The rounds the paper's script scores: an utterance and ``final_correct``."""
    return [r for r in game.rounds if r.utterance is not None and r.final_correct]


# --- the words --------------------------------------------------------------------------------

_TOKEN = re.compile(r"[a-z]+|\d+")


def tokens(utterance: str) -> list[str]:
    """Lower-case words and numbers, then the word pairs (``a_b``)."""
    words = _TOKEN.findall(utterance.lower())
    return words + [f"{a}_{b}" for a, b in itertools.pairwise(words)]


@dataclass(frozen=True)
class Vocabulary:
    """The words and word pairs of at least ``min_count`` train rounds; the last column of
    :meth:`encode` is a constant 1."""

    index: dict

    @classmethod
    def fit(cls, utterances, min_count: int) -> Vocabulary:
        counts = Counter(token for u in utterances for token in set(tokens(u)))
        kept = sorted(token for token, count in counts.items() if count >= min_count)
        return cls({token: i for i, token in enumerate(kept)})

    def __len__(self) -> int:
        return len(self.index) + 1

    def encode(self, utterances) -> scipy.sparse.csr_matrix:
        """``x[utterance, word]``, 1 where the word occurs, shape (n, len(self))."""
        rows, columns = [], []
        for row, utterance in enumerate(utterances):
            known = sorted({self.index[t] for t in tokens(utterance) if t in self.index})
            rows += [row] * (len(known) + 1)
            columns += [*known, len(self.index)]
        return scipy.sparse.csr_matrix((np.ones(len(rows)), (rows, columns)),
                                       shape=(len(utterances), len(self)))


def option_features(options: np.ndarray) -> np.ndarray:
    """``g[..., option, k]``: the features, their difference from the options' mean, and
    whether the option is the lowest / the highest on each numeric feature (K = 24)."""
    options = np.asarray(options, dtype=float)
    numeric = options[..., NUMERIC]
    lowest = numeric <= numeric.min(axis=-2, keepdims=True) + TIE
    highest = numeric >= numeric.max(axis=-2, keepdims=True) - TIE
    return np.concatenate([options, options - options.mean(axis=-2, keepdims=True),
                           lowest, highest], axis=-1)


# --- the grounding ----------------------------------------------------------------------------

def _lbfgs(loss, size: int, iterations: int) -> np.ndarray:
    from scipy.optimize import minimize

    return minimize(loss, np.zeros(size), jac=True, method="L-BFGS-B",
                    options={"maxiter": iterations}).x


def fit_listener(x, contexts: np.ndarray, chosen: np.ndarray, l2: float,
                 iterations: int) -> np.ndarray:
    """``M[word, k]`` of ``L0(a | u, C) = softmax_a x(u)^T M g(a, C)`` by maximum likelihood of
    the ``chosen[round]`` options (``contexts[round, option, k]``), ridge ``l2``."""
    n, (vocabulary, k) = x.shape[0], (x.shape[1], contexts.shape[-1])
    rows = np.arange(n)

    def loss(flat):
        m = flat.reshape(vocabulary, k)
        log_p = log_softmax(np.einsum("nk,nak->na", x @ m, contexts), axis=1)
        p = np.exp(log_p)
        p[rows, chosen] -= 1.0
        gradient = x.T @ np.einsum("na,nak->nk", p / n, contexts) + 2 * l2 * m
        return -log_p[rows, chosen].mean() + l2 * (m ** 2).sum(), gradient.ravel()

    return _lbfgs(loss, vocabulary * k, iterations).reshape(vocabulary, k)


def fit_speaker(x, rewards: np.ndarray, l2: float, iterations: int) -> np.ndarray:
    """``W[word, feature]`` of Eq. 1 over utterances, ``P(u_j | r_i) ∝ exp(r_i . W^T x(u_j))``,
    by maximum likelihood of each round's own utterance among all of them, ridge ``l2``."""
    n, vocabulary = x.shape
    rows = np.arange(n)

    def loss(flat):
        w = flat.reshape(vocabulary, len(FEATURES))
        log_p = log_softmax(rewards @ (x @ w).T, axis=1)  # [round's reward, utterance]
        p = np.exp(log_p)
        p[rows, rows] -= 1.0
        gradient = x.T @ (p.T @ rewards / n) + 2 * l2 * w
        return -log_p[rows, rows].mean() + l2 * (w ** 2).sum(), gradient.ravel()

    return _lbfgs(loss, vocabulary * len(FEATURES), iterations).reshape(vocabulary,
                                                                          len(FEATURES))


@dataclass(frozen=True, eq=False)
class FittedGrounding:
    """The fitted readings: the vocabulary, the listener ``M``, the speaker ``W``, the baseline
    ``B`` and the normalising utterances' encodings ``x_norm``."""

    vocabulary: Vocabulary
    listener: np.ndarray      # (word, K)
    speaker: np.ndarray       # (word, feature)
    regression: np.ndarray    # (word, feature)
    x_norm: scipy.sparse.csr_matrix


def fit(games, config: Config, rng: np.random.Generator) -> FittedGrounding:
    """The grounding fitted on ``games``' rounds with an utterance (train.json's)."""
    setting = config.grounding
    rounds = [(game.reward, r) for game in games for r in game.rounds if r.utterance]
    utterances = [r.utterance for _, r in rounds]
    vocabulary = Vocabulary.fit(utterances, setting.min_count)
    x = vocabulary.encode(utterances)
    rewards = np.array([reward for reward, _ in rounds])
    contexts = option_features(np.array([r.options for _, r in rounds]))
    chosen = np.array([r.optimal_index for _, r in rounds])
    listener = fit_listener(x, contexts, chosen, setting.l2_listener, setting.max_iterations)
    speaker = fit_speaker(x, rewards, setting.l2_speaker, setting.max_iterations)
    dense = x.toarray()
    regression = np.linalg.solve(dense.T @ dense + setting.ridge * np.eye(len(vocabulary)),
                                 dense.T @ rewards)
    draw = np.sort(rng.choice(len(rounds), size=min(setting.normaliser_utterances, len(rounds)),
                              replace=False))
    return FittedGrounding(vocabulary, listener, speaker, regression, x[draw])


@lru_cache(maxsize=2)
def reward_grid(levels: tuple[float, ...]) -> np.ndarray:
    """Every reward of ``levels^8``, shape (len(levels)^8, 8), read-only."""
    grid = np.asfortranarray(np.array(list(itertools.product(levels, repeat=len(FEATURES))),
                                      dtype=float))  # grid.T is contiguous: (8, reward) products
    grid.flags.writeable = False
    return grid


def log_normaliser(grid: np.ndarray, directions: np.ndarray, beta: float,
                   chunk: int = 20_000) -> np.ndarray:
    """``log sum_u exp(beta r . phi(u))`` for every reward of ``grid`` (reward,), over the
    normalising utterances' ``directions[u, feature]`` (in float32, the sums in float64)."""
    directions = np.ascontiguousarray((beta * directions).T, dtype=np.float32)
    parts = []
    for start in range(0, len(grid), chunk):
        scores = grid[start:start + chunk].astype(np.float32) @ directions
        top = scores.max(axis=1, keepdims=True)
        np.exp(scores - top, out=scores)
        parts.append(np.log(scores.sum(axis=1, dtype=float)) + top[:, 0])
    return np.concatenate(parts)


def listener_probabilities(grounding: FittedGrounding, x, options: np.ndarray) -> np.ndarray:
    """``L0(a | u, C)`` for each encoded utterance ``x[u]`` among ``options`` (u, option)."""
    scores = (x @ grounding.listener) @ option_features(options).T
    return np.exp(log_softmax(scores, axis=-1))


def reading_log_likelihoods(grounding: FittedGrounding, x, options: np.ndarray,
                            grid: np.ndarray, log_z: np.ndarray,
                            config: Config) -> dict[str, np.ndarray]:
    """``log P(u | r, C)`` over ``grid``'s rewards (reward,) for the action, reward and mixed
    readings of one encoded utterance ``x`` (1, word), among ``options`` (3, 8); each is a
    distribution over the normalising utterances (``log_z``: :func:`log_normaliser`)."""
    values = config.beta_action * (options @ grid.T)              # (option, reward)
    # pi(a | r, C)'s normaliser cancels between the two sums
    weights = np.exp(values - np.maximum(np.maximum(values[0], values[1]), values[2]))
    asked = listener_probabilities(grounding, x, options)[0]
    typical = listener_probabilities(grounding, grounding.x_norm, options).sum(axis=0)
    action = np.log(asked @ weights) - np.log(typical @ weights)
    direction = np.asarray(x @ grounding.speaker).ravel()
    reward = config.beta_reward * (direction @ grid.T) - log_z
    lam = config.mixture
    if lam in (0.0, 1.0):
        mixed = action if lam == 1.0 else reward
    else:
        mixed = np.logaddexp(np.log(lam) + action, np.log1p(-lam) + reward)
    return {"action": action, "reward": reward, "mixed": mixed}


# --- the evaluation ---------------------------------------------------------------------------

def picks(option_sets: np.ndarray, reward: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(pick[set], values[set, option])``: the option ``reward`` rates highest in each set,
    the first of those within :data:`TIE` of the best."""
    values = option_sets @ np.asarray(reward, dtype=float)
    return np.argmax(values >= values.max(axis=1, keepdims=True) - TIE, axis=1), values


def score(estimate: np.ndarray, truth: np.ndarray, option_sets: np.ndarray) -> dict:
    """The paper's ``sim_regret`` and L2: accuracy (the estimate picks the true reward's pick),
    regret under the true reward, and ``||estimate - truth||``."""
    chosen, _ = picks(option_sets, estimate)
    best, values = picks(option_sets, truth)
    rows = np.arange(len(option_sets))
    return {"accuracy": float((chosen == best).mean()),
            "regret": float((values[rows, best] - values[rows, chosen]).mean()),
            "l2": float(np.linalg.norm(np.asarray(estimate) - truth))}


@dataclass(frozen=True, eq=False)
class Context:
    """What every game shares: the grounding, the grid's log-normaliser and the option sets."""

    grounding: FittedGrounding
    log_z: np.ndarray
    option_sets: np.ndarray
    config: Config


def posterior_mean(log_weights: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """``sum_r b(r) r`` (feature,) of the belief ``b ∝ exp(log_weights)`` over ``grid``'s rewards:
    Bayes' rule exactly, as :class:`rrc.GridBelief` does it, without its checks and copies."""
    weights = np.exp(log_weights - log_weights.max())
    return (grid.T @ weights) / weights.sum()


def listen(task: dict, rng: np.random.Generator, context: Context) -> pd.DataFrame:
    """One game: a belief per reading, updated utterance by utterance, scored after each."""
    config, game = context.config, context_games(context.config)[task["game"]]
    grid = reward_grid(tuple(config.levels))
    log_posteriors = dict.fromkeys(READINGS[:3], np.zeros(len(grid)))  # uniform prior
    predictions, rows = [], []
    for count, round_ in enumerate(scored_rounds(game), start=1):
        x = context.grounding.vocabulary.encode([round_.utterance])
        likelihoods = reading_log_likelihoods(context.grounding, x, round_.options, grid,
                                              context.log_z, config)
        estimates = {}
        for reading, log_likelihood in likelihoods.items():
            log_posteriors[reading] = log_posteriors[reading] + log_likelihood
            estimates[reading] = posterior_mean(log_posteriors[reading], grid)
        predictions.append(np.asarray(x @ context.grounding.regression).ravel())
        estimates["regression"] = np.mean(predictions, axis=0)
        rows += [{"reading": reading, "utterances": count,
                  **score(estimates[reading], game.reward, context.option_sets)}
                 for reading in READINGS]
    return pd.DataFrame(rows, columns=["reading", "utterances", "accuracy", "regret", "l2"])


@lru_cache(maxsize=2)
def _split(config_json: str) -> tuple[tuple[Game, ...], tuple[Game, ...], np.ndarray]:
    """(fit games, scored games, option sets) of a config: train and eval, or in validation
    train minus a seeded share of its games, those games, and train's option sets."""
    config = Config.model_validate_json(config_json)
    data = load(config.data)
    if not config.validation:
        return data.train, data.eval, data.eval_sets
    order = np.random.default_rng([config.seed, 35]).permutation(len(data.train))
    held = set(order[:round(config.validation_share * len(data.train))].tolist())
    fitted = tuple(g for i, g in enumerate(data.train) if i not in held)
    scored = tuple(g for i, g in enumerate(data.train) if i in held)
    sets = np.array([r.options for g in fitted for r in g.rounds])
    return fitted, scored, sets


def context_games(config: Config) -> tuple[Game, ...]:
    return _split(config.model_dump_json())[1]


def run(config: Config) -> dict[str, pd.DataFrame]:
    fitted, scored, option_sets = _split(config.model_dump_json())
    grounding = fit(fitted, config, np.random.default_rng([config.seed, 35, 1]))
    grid = reward_grid(tuple(config.levels))
    log_z = log_normaliser(grid, np.asarray(grounding.x_norm @ grounding.speaker),
                           config.beta_reward)
    count = len(scored) if config.games is None else min(config.games, len(scored))
    tasks = [{"game": g} for g in range(count) if scored_rounds(scored[g])]
    results = run_tasks(listen, tasks, cfg=config,
                        context=Context(grounding, log_z, option_sets, config), desc=FIGURE)
    return {"results": results, "headline": headline(results)}


# --- summary, figure and claims (from the tables only) -----------------------------------------

def headline(results: pd.DataFrame) -> pd.DataFrame:
    """Per reading: the mean over every evaluation round (the paper's aggregation), the mean
    over the per-count means (1-6), the rounds and games counted."""
    rows = []
    for reading, part in results.groupby("reading", sort=False):
        per_game = part.groupby("game")["accuracy"].mean()
        rows.append({"reading": reading, "rounds": len(part), "games": len(per_game),
                     "accuracy": float(part["accuracy"].mean()),
                     "accuracy_stderr": float(rrc.stats.stderr(part["accuracy"])),
                     "accuracy_mean_over_counts": float(
                         part.groupby("utterances")["accuracy"].mean().mean()),
                     "regret": float(part["regret"].mean()), "l2": float(part["l2"].mean()),
                     "paper": PAPER.get(reading, np.nan)})
    return pd.DataFrame(rows)


def curves(results: pd.DataFrame, metric: str) -> pd.DataFrame:
    """Mean and standard error of ``metric`` per (reading, utterances) over the games."""
    rows = []
    for (reading, count), part in results.groupby(["reading", "utterances"], sort=False):
        values = part[metric].to_numpy()
        error = float(rrc.stats.stderr(values)) if len(values) > 1 else np.nan
        rows.append({"reading": reading, "utterances": int(count), "mean": float(values.mean()),
                     "stderr": error, "games": len(values)})
    return pd.DataFrame(rows).sort_values(["reading", "utterances"], kind="stable")


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.style import COLORS, mean_and_band, new_figure

    results = tables["results"]
    colours = {"action": COLORS["demonstrations"], "reward": COLORS["comparisons"],
               "mixed": COLORS["both"], "regression": COLORS["neutral"]}
    fig, axes = new_figure(1, 3, panel_size=(3.8, 3.2))
    labels = {"accuracy": "held-out accuracy", "l2": "L2 to the true reward",
              "regret": "regret on held-out sets"}
    for ax, metric in zip(axes, labels, strict=True):
        table = curves(results, metric)
        for reading in READINGS:
            part = table[table["reading"] == reading]
            if not part.empty:
                mean_and_band(ax, part["utterances"], part["mean"], part["stderr"],
                              colours[reading], reading)
        ax.set(xlabel="utterances observed", ylabel=labels[metric])
    for reading, value in PAPER.items():
        axes[0].axhline(value, color=colours[reading], linestyle=":", linewidth=1)
        axes[0].annotate(f"paper {reading} {value:.1%}", (1.0, value), xycoords=(
            "axes fraction", "data"), ha="right", va="bottom", fontsize=7,
            color=colours[reading])
    axes[0].axhline(1 / 3, color="grey", linestyle="--", linewidth=1, label="chance")
    axes[0].set_title("FlightPref eval games")
    axes[0].legend(fontsize=7, loc="lower left")
    return {FIGURE: fig}


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    results = tables["results"]
    return [
        Claim.check(FIGURE, "the mixed reading's held-out accuracy is above the action-only "
                    "reading's beyond 2 SE of the paired difference over games",
                    lambda: claim_above(results, "mixed", "action")),
        Claim.check(FIGURE, "the reward reading's held-out accuracy is above the regression "
                    "from words to reward weights beyond 2 SE of the paired difference over "
                    "games", lambda: claim_above(results, "reward", "regression")),
        Claim.check(FIGURE, f"goal: the mixed reading's held-out accuracy (mean over every "
                    f"evaluation round) at or above the paper's {GOAL:.1%}",
                    lambda: claim_goal(results)),
    ]


def per_game(results: pd.DataFrame, metric: str = "accuracy") -> pd.DataFrame:
    """``metric`` averaged over each game's rounds, ``[game, reading]``."""
    return results.pivot_table(index="game", columns="reading", values=metric, aggfunc="mean")


def claim_above(results: pd.DataFrame, first: str, second: str) -> tuple[bool, str]:
    paired = per_game(results)
    missing = [r for r in (first, second) if r not in paired.columns]
    if missing:
        return False, f"readings {', '.join(missing)} not run"
    difference = paired_difference(paired[first], paired[second])
    pooled = results.groupby("reading")["accuracy"].mean()
    return verdict(difference.mean > NOISE_STDERRS * difference.stderr, (
        f"{first} {pooled[first]:.1%}, {second} {pooled[second]:.1%} (every round); per game, "
        f"paired difference {float(difference.mean):+.4f} +/- {float(difference.stderr):.4f} "
        f"(SE, {len(paired)} games)"), difference)


def claim_goal(results: pd.DataFrame) -> tuple[bool, str]:
    mixed = results[results["reading"] == "mixed"]
    if mixed.empty:
        return False, "the mixed reading not run"
    accuracy = float(mixed["accuracy"].mean())
    return accuracy >= GOAL, (
        f"mixed {accuracy:.1%} +/- {float(rrc.stats.stderr(mixed['accuracy'])):.1%} (SE over "
        f"{len(mixed)} rounds) against the paper's {GOAL:.1%}; reward "
        f"{results[results['reading'] == 'reward']['accuracy'].mean():.1%} "
        f"({PAPER['reward']:.1%}), action "
        f"{results[results['reading'] == 'action']['accuracy'].mean():.1%} "
        f"({PAPER['action']:.1%})")


main = hydra_entry(__name__, config_name="flightpref")

if __name__ == "__main__":
    main()
