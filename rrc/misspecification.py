"""Misspecified meta-rationality (Appendix D.3) and a robot that infers beta_0 from feedback.

A human with ground-truth reward r* and meta-rationality beta_0* picks a feedback type by Eq. 10
and an answer within it by Eq. 1; the probability of each (type, answer) pair is Eq. 11-12
(`rrc.meta`). A robot that updates its belief with beta_0 in place of beta_0* gets the posterior
Q_{beta_0}(r | a) instead of the correct P(r | a) = Q_{beta_0*}(r | a). This module measures the
cost of that misspecification exactly over the human's answers (D-13), with the answer
frequencies always taken at beta_0* and only the robot's posterior at beta_0 (D-14), and
vectorized over a grid of beta_0.

What one event at beta_0* = 0 does to the regret
------------------------------------------------
The regret of Appendix D.3 is posterior-weighted, ``sum_r regret(r*, r) Q_{beta_0}(r | a)``:
linear in the robot's posterior, whereas the KL is convex in it. At beta_0* = 0 the human picks
each type with probability ``1 / n_types`` whatever r* is; a robot with beta_0 > 0 multiplies its
posterior by ``P(C_i | r, beta_0)``, moving mass towards the rewards that prefer the type the
human used. Every answer moves the posterior, so the expected KL grows with beta_0; the regret's
first-order change in beta_0 at beta_0 = 0 is, for each answer, the covariance under the naive
posterior between a reward's regret and how strongly it prefers the type used, averaged over the
answers. It vanishes exactly when the within-type answers carry no information and every type's
prior-averaged ``P(C_i | r, beta_0)`` is ``1 / n_types`` (e.g. two types on an antipodally
symmetric reward circle); otherwise it can take either sign, and its size and sign depend on the
scene and on how the robot acts on its belief (``decision_weights``; D-15 in docs/DECISIONS.md
gives what the figures measure). ``MisspecificationCurves.regret_by_type`` holds the regret
conditional on the type chosen.

Beyond the paper: a robot that does not assume a beta_0 but infers it, jointly with the reward,
from a sequence of one human's independent feedback events (Eq. 6), and plans with the reward
marginal of that joint posterior. That joint posterior over a beta grid is the library's only
one: ``kind_joint_log_posterior`` extends it to several kinds, each with its own beta grid and
prior, and ``rrc.RationalityBelief`` computes its posteriors with it (D-40).

Array convention (one for the whole module): the likelihood of one feedback event is
``log_likelihood[beta0, reward, answer]`` = log P(a | r, beta_0) of Eq. 12 (``rrc.meta``'s
stacked ``answer`` axis enumerates the (type, answer) pairs); results per ground truth are
``[true, beta0]`` with ``true`` an index into the reward space; ``regret_matrix[true, reward]`` =
r*(xi_{r*}) - r*(xi_r) for the reward r the robot plans with. For sequences of feedback events,
answers are ``answers[sequence, event]`` and likelihoods and posteriors
``[sequence, (event,) beta0, reward]``: the reward axis last.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from rrc import meta

__all__ = [
    "DECISION_RULES",
    "MisspecificationCurves",
    "beta0_log_marginal",
    "beta0_log_posterior",
    "beta0_log_posterior_by_prefix",
    "decision_weights",
    "event_sequence_curves",
    "event_type_names",
    "expected_regret_under_rule",
    "fixed_beta0_log_posteriors",
    "joint_log_posterior",
    "kind_joint_log_posterior",
    "misspecification_curves",
    "posterior_expected_regret",
    "reward_log_evidence",
    "reward_log_marginal",
    "sample_answer_sequences",
    "sequence_log_likelihood",
]


class MisspecificationCurves(NamedTuple):
    """Cost of misspecified meta-rationality for each ground truth and each robot's beta_0.

    Attributes
    ----------
    kl : ndarray, shape (true, beta0)
        Expected KL(P_{beta_0*} || Q_{beta_0}) of the posteriors over rewards.
    expected_regret : ndarray, shape (true, beta0)
        Expected regret of the robot with beta_0 (Appendix D.3).
    type_frequency : ndarray, shape (true, type)
        ``P(C_i | r*, beta_0*)``: how often the human picks each type (Eq. 10).
    regret_by_type : ndarray, shape (true, beta0, type)
        Expected regret given that the human picked type ``i``,
        ``sum_{c in C_i} P(c | r*, C_i) sum_r regret(r*, r) Q_{beta_0}(r | i, c)``; NaN for a type
        of zero frequency. ``expected_regret = sum_i type_frequency[:, None, i] *
        regret_by_type[..., i]``.
    """

    kl: np.ndarray
    expected_regret: np.ndarray
    type_frequency: np.ndarray
    regret_by_type: np.ndarray


DECISION_RULES = ("posterior", "map", "mean")
"""How the robot acts on its belief (``decision_weights``): ``posterior``, the regret weighted by
the posterior (Appendix D.3's formula, the default); ``map``, it plans with its most probable
reward; ``mean``, with the reward of the space nearest its posterior-mean reward."""

# Rewards whose log posterior (map) or cosine with the posterior mean (mean) lie this close to
# the best share the robot's choice equally: exact ties (a symmetric posterior) are common.
_RULE_TIE_TOLERANCE = 1e-12


def decision_weights(
    log_posterior: np.ndarray, rule: str, rewards: np.ndarray | None = None, axis: int = -1
) -> np.ndarray:
    """Weights over rewards of the reward the robot acts on, under a decision ``rule``.

    ``sum_r regret(r*, r) weights[r]`` is then the robot's regret: for ``posterior`` the
    weights are the posterior itself (Appendix D.3); for ``map`` they are one on the most
    probable reward; for ``mean`` one on the reward of the space with the largest cosine to
    the posterior-mean reward ``sum_r P(r) w_r`` (planning is scale-free, so the direction is
    what matters). Ties (within 1e-12) share the weight equally; a posterior mean of length
    ~0 (a posterior symmetric about the origin) ties every reward.

    Parameters
    ----------
    log_posterior : ndarray, shape (..., reward, ...)
        Normalized over ``axis``.
    rule : str
        One of ``DECISION_RULES``.
    rewards : ndarray, shape (reward, feature)
        Needed by ``mean`` only.
    axis : int
        The reward axis of ``log_posterior``.

    Returns
    -------
    ndarray, same shape as ``log_posterior``, summing to 1 over ``axis``.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.misspecification import decision_weights
    >>> log_p = np.log([0.5, 0.3, 0.2])
    >>> decision_weights(log_p, "map").tolist()
    [1.0, 0.0, 0.0]
    >>> rewards = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    >>> decision_weights(np.log([0.2, 0.5, 0.3]), "mean", rewards).tolist()   # mean (-0.1, 0.5)
    [0.0, 1.0, 0.0]
    """
    if rule not in DECISION_RULES:
        raise ValueError(f"rule: got {rule!r}; allowed: one of {', '.join(DECISION_RULES)}")
    log_posterior = np.asarray(log_posterior, dtype=float)
    if rule == "posterior":
        return np.exp(log_posterior)
    moved = np.moveaxis(log_posterior, axis, -1)
    if rule == "map":
        score = moved
        best = np.max(score, axis=-1, keepdims=True)
        chosen = score >= best - _RULE_TIE_TOLERANCE
    else:
        if rewards is None:
            raise ValueError("rule 'mean' needs the rewards (shape (reward, feature))")
        rewards = np.asarray(rewards, dtype=float)
        if rewards.ndim != 2 or rewards.shape[0] != moved.shape[-1]:
            raise ValueError(f"rewards: got shape {rewards.shape}; allowed: (reward, feature) "
                             f"with {moved.shape[-1]} rewards")
        mean_reward = np.exp(moved) @ rewards  # (..., feature)
        score = mean_reward @ rewards.T  # (..., reward)
        length = np.linalg.norm(mean_reward, axis=-1, keepdims=True)
        best = np.max(score, axis=-1, keepdims=True)
        chosen = score >= best - _RULE_TIE_TOLERANCE * (1.0 + length)
    weights = chosen / chosen.sum(axis=-1, keepdims=True)
    return np.moveaxis(weights, -1, axis)


def expected_regret_under_rule(
    answer_frequencies: np.ndarray,
    log_posteriors: np.ndarray,
    regret_matrix: np.ndarray,
    rule: str = "posterior",
    rewards: np.ndarray | None = None,
) -> np.ndarray:
    """``E[Regret | r*] = sum_a P(a | r*) sum_r regret(r*, r) weights_a(r)`` with the weights of
    ``decision_weights`` after each answer ``a`` (D-13; ``posterior`` is Appendix D.3's
    ``rrc.meta.expected_regret_over_answers``).

    Parameters
    ----------
    answer_frequencies : ndarray, shape (..., true_reward, answer)
    log_posteriors : ndarray, shape (..., reward, answer)
    regret_matrix : ndarray, shape (true_reward, reward)
    rule : str
        One of ``DECISION_RULES``.
    rewards : ndarray, shape (reward, feature)
        Needed by ``mean`` only.

    Returns
    -------
    ndarray, shape (..., true_reward)
    """
    if rule == "posterior":
        return meta.expected_regret_over_answers(answer_frequencies, log_posteriors,
                                                 regret_matrix)
    weights = decision_weights(log_posteriors, rule, rewards, axis=-2)
    regret_after_answer = np.asarray(regret_matrix, dtype=float) @ weights
    return np.einsum("...ta,...ta->...t", answer_frequencies, regret_after_answer)


def _logsumexp(log_values: np.ndarray, axis, keepdims: bool = False) -> np.ndarray:
    """``log sum exp`` over ``axis`` (shifted by the maximum); an all -inf slice gives -inf.

    A lean numpy version: the sequence posteriors are the hot path of the adaptive robot and
    scipy's general one costs several extra passes over the array.
    """
    shift = np.max(log_values, axis=axis, keepdims=True)
    shift = np.where(np.isfinite(shift), shift, 0.0)
    with np.errstate(divide="ignore"):
        total = np.log(np.sum(np.exp(log_values - shift), axis=axis, keepdims=True)) + shift
    return total if keepdims else np.squeeze(total, axis=axis)


def _normalize(log_values: np.ndarray, axis) -> np.ndarray:
    """Normalize log weights over ``axis``; an all-impossible slice stays -inf (not NaN)."""
    log_total = _logsumexp(log_values, axis=axis, keepdims=True)
    safe_total = np.where(np.isfinite(log_total), log_total, 0.0)
    return log_values - safe_total


def _check_grid(beta0_grid) -> np.ndarray:
    grid = np.asarray(beta0_grid, dtype=float)
    if grid.ndim != 1 or grid.size == 0 or not np.isfinite(grid).all():
        raise ValueError(
            f"beta0_grid: got {beta0_grid!r}; allowed: a non-empty 1-D array of finite values"
        )
    return grid


def _check_indices(true_indices, n_rewards: int) -> np.ndarray:
    indices = np.asarray(true_indices)
    if indices.ndim != 1 or not np.issubdtype(indices.dtype, np.integer):
        raise ValueError(f"true_indices: got {indices!r:.60}; allowed: a 1-D array of integer "
                         "reward indices")
    if indices.size and (indices.min() < 0 or indices.max() >= n_rewards):
        raise ValueError(f"true_indices: got {indices}; allowed: indices in [0, {n_rewards})")
    return indices


def misspecification_curves(
    rewards: np.ndarray,
    types: Sequence,
    beta0_star: float,
    beta0_grid,
    true_indices,
    regret_matrix: np.ndarray,
    log_prior: np.ndarray | None = None,
    rule: str = "posterior",
) -> MisspecificationCurves:
    """KL and expected regret of robots with beta_0 on a grid, facing a human with beta_0*.

    For one feedback event (types ``C_1..C_n``), exact over the human's answers ``a = (i, c*)``
    (D-13), the answer frequencies at the human's beta_0* and the robot's posterior at beta_0
    (D-14):

    - ``P(r | a) ∝ P(a | r, beta_0*) Q(r)`` and ``Q_{beta_0}(r | a) ∝ P(a | r, beta_0) Q(r)``
      with ``P(a | r, beta)`` of Eq. 12 and the same prior on both sides;
    - ``KL[r*, beta_0] = sum_a P(a | r*, beta_0*) KL(P(. | a) || Q_{beta_0}(. | a))``: the
      paper's KL is defined for one answer, we take its expectation over the human's answers;
    - ``E[Regret | r*, beta_0] = sum_a P(a | r*, beta_0*) sum_r regret(r*, r) Q_{beta_0}(r | a)``:
      the formula of Appendix D.3 for one r* (its sum over r* is the caller's average over rows).

    Parameters
    ----------
    rewards : ndarray, shape (reward, feature)
        The reward space (D-10).
    types : sequence of feedback types (see ``rrc.meta``)
    beta0_star : float
        The human's meta-rationality.
    beta0_grid : ndarray, shape (beta0,)
        The robots' meta-rationalities.
    true_indices : int ndarray, shape (true,)
        Reward-space index of each ground truth r*.
    regret_matrix : ndarray, shape (true, reward)
        ``regret(r*, r) = r*(xi_{r*}) - r*(xi_r)``, e.g. averaged over held-out environments.
    log_prior : ndarray, shape (reward,), optional
        Uniform when omitted.
    rule : str
        How the robot acts on its posterior (``DECISION_RULES``; ``decision_weights``).

    Returns
    -------
    MisspecificationCurves
        ``kl`` and ``expected_regret``, each shape (true, beta0); ``kl`` is zero at
        ``beta0 == beta0_star``; ``type_frequency`` (true, type) and ``regret_by_type``
        (true, beta0, type) split the regret by the type the human chose.
    """
    return event_sequence_curves(rewards, [types], beta0_star, beta0_grid, true_indices,
                                 regret_matrix, log_prior, rule)


def event_sequence_curves(
    rewards: np.ndarray,
    events: Sequence[Sequence],
    beta0_star: float,
    beta0_grid,
    true_indices,
    regret_matrix: np.ndarray,
    log_prior: np.ndarray | None = None,
    rule: str = "posterior",
) -> MisspecificationCurves:
    """``misspecification_curves`` for one human's feedback in several independent events.

    Event ``k`` offers its own types ``events[k]``; the human answers every event by Eq. 10-12
    with r* and beta_0*, independently given r* (Eq. 6), and the robots update on all the answers
    at once. An observation is the tuple of the events' answers ``a = (a_1, .., a_K)``; the
    expectations are exact over all ``prod_k |answers_k|`` tuples (D-13), the frequencies at
    beta_0* and the posteriors at beta_0 (D-14):
    ``P(a | r, beta) = prod_k P(a_k | r, beta)`` and the KL and regret as in
    ``misspecification_curves``. A single event (``events = [types]``) is
    ``misspecification_curves``.

    Parameters
    ----------
    rewards : ndarray, shape (reward, feature)
    events : sequence of sequences of feedback types (see ``rrc.meta``), one per event
    beta0_star : float
    beta0_grid : ndarray, shape (beta0,)
    true_indices : int ndarray, shape (true,)
    regret_matrix : ndarray, shape (true, reward)
    log_prior : ndarray, shape (reward,), optional
    rule : str
        One of ``DECISION_RULES`` (default ``posterior``, Appendix D.3).

    Returns
    -------
    MisspecificationCurves
        As ``misspecification_curves``; the ``type`` axis of ``type_frequency`` and
        ``regret_by_type`` enumerates the tuples of the events' types in C order (the last
        event's type varying fastest; ``event_type_names`` names them).
    """
    rewards = np.asarray(rewards, dtype=float)
    grid = _check_grid(beta0_grid)
    if rule not in DECISION_RULES:
        raise ValueError(f"rule: got {rule!r}; allowed: one of {', '.join(DECISION_RULES)}")
    if not np.isfinite(beta0_star):
        raise ValueError(f"beta0_star: got {beta0_star!r}; allowed: a finite float")
    if len(events) == 0:
        raise ValueError("events: got none; allowed: at least one feedback event")
    indices = _check_indices(true_indices, len(rewards))
    regret_matrix = np.asarray(regret_matrix, dtype=float)
    if regret_matrix.shape != (len(indices), len(rewards)):
        raise ValueError(
            f"regret_matrix: got shape {regret_matrix.shape}; allowed: (true, reward) = "
            f"({len(indices)}, {len(rewards)})"
        )
    star = float(beta0_star)
    log_star = _product_over_events(
        [meta.metareasoning_log_likelihoods(rewards, types, star) for types in events]
    )  # (reward, answer)
    log_grid = _product_over_events(
        [meta.metareasoning_log_likelihoods(rewards, types, grid) for types in events]
    )  # (beta0, reward, answer)
    frequencies = np.exp(log_star[indices])  # (true, answer)
    log_p = meta.posterior_log_weights(log_star, log_prior)
    log_q = meta.posterior_log_weights(log_grid, log_prior)
    kl = meta.expected_kl_over_answers(frequencies, log_p, log_q)  # (beta0, true)
    acted = decision_weights(log_q, rule, rewards, axis=-2)  # (beta0, reward, answer)
    regret = expected_regret_under_rule(frequencies, log_q, regret_matrix, rule, rewards)
    type_of_answer = np.ravel_multi_index(
        np.meshgrid(*[meta.answer_index(types)[0] for types in events], indexing="ij"),
        [len(types) for types in events],
    ).ravel()
    type_frequency, regret_by_type = _regret_by_type(
        frequencies, acted, regret_matrix, type_of_answer, int(np.prod([len(t) for t in events]))
    )
    return MisspecificationCurves(kl=kl.T, expected_regret=regret.T,
                                  type_frequency=type_frequency, regret_by_type=regret_by_type)


def event_type_names(events: Sequence[Sequence], separator: str = "+") -> list[str]:
    """Names of the type tuples of ``event_sequence_curves``' type axis, e.g. ``"off+correction"``.

    Returns
    -------
    list of str, length prod_k n_types_k
    """
    names = [""]
    for types in events:
        names = [f"{head}{separator}{t.kind}" if head else t.kind for head in names
                 for t in types]
    return names


def _product_over_events(log_likelihoods: Sequence[np.ndarray]) -> np.ndarray:
    """``log P(a_1..a_K | ...) = sum_k log P(a_k | ...)`` for every tuple of answers.

    Each input ``[..., reward, answer_k]``; the output ``[..., reward, answer]`` with the tuples
    in C order (the last event's answer varying fastest).
    """
    total = log_likelihoods[0]
    for log_likelihood in log_likelihoods[1:]:
        total = total[..., :, None] + log_likelihood[..., None, :]
        total = total.reshape(*total.shape[:-2], -1)
    return total


def _regret_by_type(frequencies, acted, regret_matrix, type_of_answer, n_types):
    """``P(type | r*)`` (true, type) and the regret given the type (true, beta0, type).

    ``frequencies[true, answer]``, ``acted[beta0, reward, answer]`` (``decision_weights``),
    ``type_of_answer[answer]``.
    """
    after_answer = regret_matrix @ acted  # (beta0, true, answer)
    type_frequency = np.stack(
        [frequencies[:, type_of_answer == i].sum(axis=-1) for i in range(n_types)], axis=-1
    )
    weighted = np.stack(
        [np.einsum("ta,bta->tb", frequencies[:, type_of_answer == i],
                   after_answer[..., type_of_answer == i]) for i in range(n_types)], axis=-1
    )  # (true, beta0, type)
    with np.errstate(invalid="ignore", divide="ignore"):
        by_type = weighted / type_frequency[:, None, :]
    return type_frequency, np.where(type_frequency[:, None, :] > 0, by_type, np.nan)


def sample_answer_sequences(
    answer_frequencies: Sequence[np.ndarray], n_sequences: int, rng: np.random.Generator
) -> np.ndarray:
    """Draw sequences of one simulated human's answers to independent feedback events.

    Event ``k`` is answered from its own ``P(i, c | r*, beta_0*)`` (Eq. 12), independently of
    the others (Eq. 6).

    Parameters
    ----------
    answer_frequencies : sequence of ndarray, each shape (answer_k,)
        The human's answer distribution at each event (``rrc.meta.answer_probabilities`` for
        the ground truth and beta_0*).
    n_sequences : int
        Number of independent sequences (humans sharing r* and beta_0*).
    rng : numpy.random.Generator

    Returns
    -------
    int ndarray, shape (sequence, event)
        The answer index of every event.
    """
    if n_sequences < 1:
        raise ValueError(f"n_sequences: got {n_sequences}; allowed: an integer >= 1")
    if len(answer_frequencies) == 0:
        raise ValueError("answer_frequencies: got no feedback event; allowed: at least one")
    answers = np.empty((n_sequences, len(answer_frequencies)), dtype=np.int64)
    for event, frequencies in enumerate(answer_frequencies):
        cumulative = np.cumsum(np.asarray(frequencies, dtype=float))
        draws = rng.random(n_sequences) * cumulative[-1]
        # side="right" never picks an answer of zero frequency; the clip guards rounding at 1.
        answers[:, event] = np.minimum(
            np.searchsorted(cumulative, draws, side="right"), len(cumulative) - 1
        )
    return answers


def _sequence_shape(answers, event_log_likelihoods) -> tuple[np.ndarray, tuple[int, ...]]:
    """``answers`` as an array checked to be ``(sequence, event)``, and the sizes
    ``(sequence, event, beta0, reward)`` of the per-event log-likelihoods."""
    answers = np.asarray(answers)
    if answers.ndim != 2 or answers.shape[1] != len(event_log_likelihoods):
        raise ValueError(
            f"answers: got shape {answers.shape}; allowed: (sequence, event) with "
            f"{len(event_log_likelihoods)} events"
        )
    n_beta0, n_rewards = np.shape(event_log_likelihoods[0])[:2]
    return answers, (*answers.shape, n_beta0, n_rewards)


def sequence_log_likelihood(
    event_log_likelihoods: Sequence[np.ndarray], answers: np.ndarray, cumulative: bool = False
) -> np.ndarray:
    """log-likelihood of each answer sequence under every (beta_0, reward) (Eq. 6 with Eq. 12).

    ``log P(a_1..a_K | r, beta_0) = sum_k log P(a_k | r, beta_0)``: the events are independent
    given the reward and the human's beta_0.

    Parameters
    ----------
    event_log_likelihoods : sequence of ndarray, each shape (beta0, reward, answer_k)
        ``rrc.meta.metareasoning_log_likelihoods`` of each event on the beta_0 grid.
    answers : int ndarray, shape (sequence, event)
    cumulative : bool
        If true, return the log-likelihood after each prefix of the sequence.

    Returns
    -------
    ndarray, shape (sequence, beta0, reward), or (sequence, event, beta0, reward) if cumulative
        Entry ``[s, k]`` of the cumulative form uses events ``0..k``.
    """
    answers, (n_sequences, n_events, n_beta0, n_rewards) = _sequence_shape(
        answers, event_log_likelihoods)
    shape = (n_sequences, n_events, n_beta0, n_rewards) if cumulative else (
        n_sequences, n_beta0, n_rewards)
    total = np.zeros(shape)
    running = np.zeros((n_sequences, n_beta0, n_rewards))
    for event, log_likelihood in enumerate(event_log_likelihoods):
        # answer-major and contiguous, so that picking each sequence's answer is one block copy
        by_answer = np.ascontiguousarray(np.moveaxis(np.asarray(log_likelihood, float), -1, 0))
        running += by_answer[answers[:, event]]
        if cumulative:
            total[:, event] = running
    return total if cumulative else running


def fixed_beta0_log_posteriors(log_likelihood: np.ndarray, log_prior: np.ndarray) -> np.ndarray:
    """Posterior over rewards of each robot that assumes one beta_0 of the grid.

    ``log Q_{beta_0}(r | a_1..a_K) = log P(a_1..a_K | r, beta_0) + log Q(r) - const``.

    Parameters
    ----------
    log_likelihood : ndarray, shape (..., beta0, reward)
    log_prior : ndarray, shape (reward,)

    Returns
    -------
    ndarray, shape (..., beta0, reward), normalized over ``reward``.
    """
    return _normalize(np.asarray(log_likelihood, dtype=float) + log_prior, axis=-1)


def joint_log_posterior(
    log_likelihood: np.ndarray, log_prior_beta0: np.ndarray, log_prior_reward: np.ndarray
) -> np.ndarray:
    """Joint posterior over (beta_0, reward) of the robot that infers beta_0.

    ``log P(beta_0, r | a_1..a_K) = log P(a_1..a_K | r, beta_0) + log P(beta_0) + log P(r)
    - const``: beta_0 is one more unknown of the human, shared by all the events.

    Parameters
    ----------
    log_likelihood : ndarray, shape (..., beta0, reward)
    log_prior_beta0 : ndarray, shape (beta0,)
    log_prior_reward : ndarray, shape (reward,)

    Returns
    -------
    ndarray, shape (..., beta0, reward), normalized over the last two axes.
    """
    log_likelihood = np.asarray(log_likelihood, dtype=float)
    if log_likelihood.shape[-2:] != (len(log_prior_beta0), len(log_prior_reward)):
        raise ValueError(
            f"log_likelihood: got shape {log_likelihood.shape}; allowed: trailing shape "
            f"[beta0, reward] = ({len(log_prior_beta0)}, {len(log_prior_reward)})"
        )
    joint = log_likelihood + np.asarray(log_prior_beta0)[:, None] + np.asarray(log_prior_reward)
    return _normalize(joint, axis=(-2, -1))


def reward_log_evidence(log_likelihood: np.ndarray, log_prior_beta0: np.ndarray) -> np.ndarray:
    """``log sum_{beta_0} P(beta_0) P(a_1..a_K | r, beta_0)``: what one kind's answers, their
    beta summed out under its prior, say about each reward.

    Parameters
    ----------
    log_likelihood : ndarray, shape (..., beta0, reward)
    log_prior_beta0 : ndarray, shape (beta0,)

    Returns
    -------
    ndarray, shape (..., reward), not normalized.
    """
    log_likelihood = np.asarray(log_likelihood, dtype=float)
    return _logsumexp(log_likelihood + np.asarray(log_prior_beta0)[:, None], axis=-2)


def kind_joint_log_posterior(
    log_likelihoods: Sequence[np.ndarray],
    log_priors_beta: Sequence[np.ndarray],
    log_prior_reward: np.ndarray,
    kind: int,
) -> np.ndarray:
    """Joint posterior over (beta of one kind, reward) when several kinds of feedback each have
    their own beta, independent given the reward (``rrc.RationalityBelief``, D-31, D-40).

    ``P(beta_k, r | data) ∝ P(beta_k) L_k(r, beta_k) P(r) prod_{j != k} E_j(r)``, with
    ``E_j = reward_log_evidence(L_j, P(beta_j))`` the other kinds' betas summed out: the other
    kinds' evidence enters as part of the reward prior, and the joint is
    ``joint_log_posterior``'s. With one kind it is ``joint_log_posterior`` itself, to the bit.

    Parameters
    ----------
    log_likelihoods : sequence of ndarray, each shape (beta_j, reward)
        ``L_j``: the summed log-likelihood of kind j's answers at each beta of its grid.
    log_priors_beta : sequence of ndarray, each shape (beta_j,)
    log_prior_reward : ndarray, shape (reward,)
    kind : int
        The index ``k`` of the kind whose beta the joint keeps.

    Returns
    -------
    ndarray, shape (beta_k, reward), normalized over both axes: ``reward_log_marginal`` of it
    is the reward's posterior (whichever ``kind``), ``beta0_log_marginal`` kind k's beta's.
    """
    if len(log_likelihoods) != len(log_priors_beta) or not 0 <= kind < len(log_likelihoods):
        raise ValueError(f"kind: got {kind} of {len(log_likelihoods)} tables and "
                         f"{len(log_priors_beta)} beta priors; allowed: an index into as many "
                         "tables as priors")
    others = np.asarray(log_prior_reward, dtype=float)
    for j, (table, log_prior_beta) in enumerate(zip(log_likelihoods, log_priors_beta,
                                                      strict=True)):
        if j != kind:
            others = others + reward_log_evidence(table, log_prior_beta)
    return joint_log_posterior(log_likelihoods[kind], log_priors_beta[kind], others)


def beta0_log_marginal(joint: np.ndarray) -> np.ndarray:
    """``log P(beta_0 | a_1..a_K) = log sum_r P(beta_0, r | ...)``; returns ``[..., beta0]``."""
    return _logsumexp(joint, axis=-1)


def beta0_log_posterior(
    log_likelihood: np.ndarray, log_prior_beta0: np.ndarray, log_prior_reward: np.ndarray
) -> np.ndarray:
    """``log P(beta_0 | a_1..a_K)`` straight from the likelihood, without the joint.

    ``P(beta_0 | a) ∝ P(beta_0) sum_r P(a | r, beta_0) P(r)``: equal to
    ``beta0_log_marginal(joint_log_posterior(...))`` with one pass over the reward axis.

    Parameters
    ----------
    log_likelihood : ndarray, shape (..., beta0, reward)
    log_prior_beta0 : ndarray, shape (beta0,)
    log_prior_reward : ndarray, shape (reward,)

    Returns
    -------
    ndarray, shape (..., beta0), normalized over ``beta0``.
    """
    evidence = _logsumexp(np.asarray(log_likelihood, dtype=float) + log_prior_reward, axis=-1)
    return _normalize(evidence + log_prior_beta0, axis=-1)


def beta0_log_posterior_by_prefix(
    event_log_likelihoods: Sequence[np.ndarray],
    answers: np.ndarray,
    log_prior_beta0: np.ndarray,
    log_prior_reward: np.ndarray,
) -> np.ndarray:
    """``log P(beta_0 | a_1..a_k)`` after every prefix ``k`` of every answer sequence.

    The same numbers as ``beta0_log_posterior(sequence_log_likelihood(..., cumulative=True),
    ...)`` without the (sequence, event, beta0, reward) array: the likelihood of the prefix is
    kept in the linear domain, rescaled after every event so that its largest entry per
    sequence is 1, and the sum over rewards is a matrix-vector product. Entries more than
    ~1e-308 below a sequence's largest (beta_0, reward) weight flush to zero; their posterior
    mass is below that anyway.

    Parameters
    ----------
    event_log_likelihoods : sequence of ndarray, each shape (beta0, reward, answer_k)
    answers : int ndarray, shape (sequence, event)
    log_prior_beta0 : ndarray, shape (beta0,)
    log_prior_reward : ndarray, shape (reward,)

    Returns
    -------
    ndarray, shape (sequence, event, beta0), normalized over ``beta0``.
    """
    answers, (n_sequences, n_events, n_beta0, n_rewards) = _sequence_shape(
        answers, event_log_likelihoods)
    prior_reward = np.exp(np.asarray(log_prior_reward, dtype=float))
    weights = np.ones((n_sequences, n_beta0, n_rewards))
    rows = weights.reshape(n_sequences, -1)  # a view: each sequence's weights as one row
    result = np.empty((n_sequences, n_events, n_beta0))
    # events often repeat a scene (the same array): its likelihoods are exponentiated once
    factors: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # id -> (array, factor[answer])
    for event, log_likelihood in enumerate(event_log_likelihoods):
        if id(log_likelihood) not in factors:
            by_answer = np.moveaxis(np.asarray(log_likelihood, dtype=float), -1, 0)
            # a per-answer shift keeps exp() in range; it cancels in the normalization over
            # beta_0
            shift = np.max(by_answer, axis=(1, 2), keepdims=True)
            factors[id(log_likelihood)] = (log_likelihood, np.exp(
                by_answer - np.where(np.isfinite(shift), shift, 0.0)))
        weights *= factors[id(log_likelihood)][1][answers[:, event]]
        weights /= np.maximum(rows.max(axis=1), np.finfo(float).tiny)[:, None, None]
        with np.errstate(divide="ignore"):
            log_evidence = np.log(weights @ prior_reward)
        result[:, event] = _normalize(log_evidence + log_prior_beta0, axis=-1)
    return result


def reward_log_marginal(joint: np.ndarray) -> np.ndarray:
    """``log P(r | a_1..a_K) = log sum_{beta_0} P(beta_0, r | ...)``; returns ``[..., reward]``.

    The adaptive robot plans with this marginal: it is the mixture of the fixed-beta_0
    posteriors weighted by the posterior over beta_0.
    """
    return _logsumexp(joint, axis=-2)


def posterior_expected_regret(log_posterior: np.ndarray, regret_row: np.ndarray) -> np.ndarray:
    """``sum_r (r*(xi_{r*}) - r*(xi_r)) P(r | ...)``, the regret of Appendix D.3 for one r*.

    Parameters
    ----------
    log_posterior : ndarray, shape (..., reward)
    regret_row : ndarray, shape (reward,)
        regret of planning with each reward, for one ground truth.

    Returns
    -------
    ndarray, shape (...)
    """
    return np.exp(log_posterior) @ np.asarray(regret_row, dtype=float)
