"""Meta-choice: the human's choice of a feedback type is itself a reward-rational choice.

Appendix D of Jeon, Milli & Dragan (2020). The human has ``n`` feedback types, each a choice set
``C_i`` with a deterministic grounding ``psi_i`` and a within-type rationality ``beta_i``. In the
first stage the human picks a type with rationality ``beta_0``; in the second, an answer within it.

- Eq. 1 (within a type):  ``P(c | r, C_i) ∝ exp(beta_i * r(psi_i(c)))``.
- Eq. 9 (grounding of a type): ``psi_0(C_i) = P(xi | r, C_i)``, the trajectory distribution of
  answering within type ``i``; its expected return is ``sum_c P(c | r, C_i) r(psi_i(c))``, so
  answers whose groundings coincide are handled by summing over answers, not trajectories.
- Eq. 10 (the type):      ``P(C_i | r) ∝ exp(beta_0 * E_{xi ~ psi_0(C_i)}[r(xi)])``.
- Eq. 11-12 (the answer): ``P(i, c | r) = P(c | r, C_i) P(C_i | r)``. The robot sees which channel
  the human used, so an observation is the pair ``(i, c)``; Eq. 11's sum over types has exactly one
  non-zero term when the choice sets are disjoint, which is how they are treated here.

A *naive* robot uses ``P(c | r, C_i)`` alone; a *metareasoning* robot uses ``P(i, c | r)``.

Array conventions (one for the whole module)
--------------------------------------------
- ``rewards[reward, feature]``: the reward space (e.g. ``rrc.reward_space.circle(n)``).
- A feedback type is an :class:`rrc.feedback.Feedback` (unanswered): its ``choice_features
  [choice, feature]`` (the feature vector of each answer's grounding), its ``beta`` (the
  within-type rationality, D-12) and its ``kind``; ``types`` is a sequence of them.
- ``beta0`` is a float, giving results without a leading axis, or a 1-D array (a grid of
  meta-rationalities), giving results with a leading ``[beta0, ...]`` axis.
- Per-type results are lists with one array per type, ``[..., reward, choice_i]``; results over all
  answers stack the types' answers in order along one ``answer`` axis (see ``answer_index``):
  ``[beta0?, reward, answer]``.
- Expectations over the human's answers are exact sums over the answers (D-13): the answer
  frequencies ``P(i, c | r*)`` come from ``answer_probabilities`` and the robot's posteriors for
  every possible answer from ``posterior_log_weights``; ``expected_regret_over_answers`` and
  ``expected_kl_over_answers`` combine them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.special import logsumexp

from rrc.choice import log_choice_probabilities

__all__ = [
    "within_type_values",
    "within_type_log_probabilities",
    "type_values",
    "type_log_probabilities",
    "joint_log_probabilities",
    "answer_index",
    "metareasoning_log_likelihoods",
    "naive_log_likelihoods",
    "metareasoning_log_likelihood",
    "naive_log_likelihood",
    "answer_probabilities",
    "posterior_log_weights",
    "expected_regret_over_answers",
    "expected_kl_over_answers",
]


def _check_types(rewards: np.ndarray, types: Sequence) -> np.ndarray:
    rewards = np.asarray(rewards, dtype=float)
    if rewards.ndim != 2:
        raise ValueError(f"rewards: got shape {rewards.shape}; allowed: a (reward, feature) matrix")
    if len(types) == 0:
        raise ValueError("types: got none; allowed: at least one feedback type")
    for index, feedback_type in enumerate(types):
        features = np.asarray(feedback_type.choice_features)
        if features.ndim != 2 or features.shape[1] != rewards.shape[1]:
            raise ValueError(
                f"types[{index}].choice_features has shape {features.shape}; allowed: "
                f"(choice, {rewards.shape[1]}) to match rewards' feature count"
            )
    return rewards


def _beta0_array(beta0) -> tuple[np.ndarray, bool]:
    """``beta0`` as a 1-D array, and whether the caller gave a grid (keep the leading axis)."""
    beta0_array = np.asarray(beta0, dtype=float)
    if beta0_array.ndim > 1:
        raise ValueError(f"beta0: got shape {beta0_array.shape}; allowed: a float or a 1-D grid")
    if beta0_array.size == 0:
        raise ValueError("beta0: got an empty grid; allowed: a float or a non-empty 1-D grid")
    if np.isnan(beta0_array).any():
        raise ValueError("beta0 must not be NaN; allowed: any real value or +-inf")
    return np.atleast_1d(beta0_array), beta0_array.ndim == 1


def within_type_values(rewards: np.ndarray, types: Sequence) -> list[np.ndarray]:
    """Return of every answer's grounding: ``r(psi_i(c))``.

    Returns
    -------
    list of ndarray, each shape (reward, choice_i)
    """
    rewards = _check_types(rewards, types)
    return [rewards @ np.asarray(t.choice_features, dtype=float).T for t in types]


def within_type_log_probabilities(rewards: np.ndarray, types: Sequence) -> list[np.ndarray]:
    """Eq. 1 within each type: ``log P(c | r, C_i)`` with the type's own ``beta_i``.

    Returns
    -------
    list of ndarray, each shape (reward, choice_i)
        Each row sums (in probability) to one.
    """
    return _within_types(rewards, types)[1]


def _within_types(rewards, types) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Each type's ``values[reward, choice_i]`` and Eq. 1 ``log P(c | r, C_i)``."""
    values = within_type_values(rewards, types)
    log_probabilities = [
        log_choice_probabilities(v, t.beta) for v, t in zip(values, types, strict=True)
    ]
    return values, log_probabilities


def _type_values(values, log_probabilities) -> np.ndarray:
    # Answers of zero probability (constraint limit) may sit beside infinite values: drop them.
    columns = [
        np.where(np.isneginf(lp), 0.0, np.exp(lp) * v).sum(axis=-1)
        for v, lp in zip(values, log_probabilities, strict=True)
    ]
    return np.stack(columns, axis=-1)


def type_values(rewards: np.ndarray, types: Sequence) -> np.ndarray:
    """Eq. 9: expected return of answering within each type, ``E_{xi ~ psi_0(C_i)}[r(xi)]``.

    ``sum_c P(c | r, C_i) r(psi_i(c))``: the expectation is over the within-type answer
    distribution, which equals the expectation over the trajectory distribution ``psi_0(C_i)``
    even when several answers ground to the same trajectory.

    Returns
    -------
    ndarray, shape (reward, type)

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Feedback, circle, type_values
    >>> off = Feedback("off", np.array([[0.0, 0.0], [1.0, -1.0]]), labels=("off", "continue"))
    >>> correction = Feedback("correction", np.array([[1.0, 0.0], [0.5, 0.5]]))
    >>> type_values(circle(4), [off, correction]).shape          # [reward, type]
    (4, 2)
    """
    return _type_values(*_within_types(rewards, types))


def _type_log_probabilities(values: np.ndarray, beta0) -> np.ndarray:
    beta0_grid, keep_axis = _beta0_array(beta0)
    stacked = np.broadcast_to(values, (beta0_grid.size, *values.shape))
    log_probabilities = log_choice_probabilities(stacked, beta0_grid[:, None])
    return log_probabilities if keep_axis else log_probabilities[0]


def type_log_probabilities(rewards: np.ndarray, types: Sequence, beta0) -> np.ndarray:
    """Eq. 10: ``log P(C_i | r)``, a Boltzmann choice of type with meta-rationality ``beta0``.

    Parameters
    ----------
    beta0 : float or ndarray, shape (beta0,)

    Returns
    -------
    ndarray, shape (beta0, reward, type) for a grid of ``beta0``, else (reward, type)

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Feedback, circle, type_log_probabilities
    >>> types = [Feedback("off", np.array([[0.0, 0.0], [1.0, -1.0]])),
    ...          Feedback("correction", np.array([[1.0, 0.0], [0.5, 0.5]]))]
    >>> p = np.exp(type_log_probabilities(circle(4), types, beta0=np.array([0.0, 10.0])))
    >>> p.shape, bool(np.allclose(p.sum(axis=-1), 1.0)), bool(np.allclose(p[0], 0.5))
    ((2, 4, 2), True, True)
    """
    return _type_log_probabilities(type_values(rewards, types), beta0)


def joint_log_probabilities(rewards: np.ndarray, types: Sequence, beta0) -> list[np.ndarray]:
    """Eq. 11-12: ``log P(i, c | r) = log P(c | r, C_i) + log P(C_i | r)``.

    For every reward (and every ``beta0``) the probabilities sum to one over all pairs ``(i, c)``.

    Returns
    -------
    list of ndarray, each shape (beta0, reward, choice_i) for a grid of ``beta0``,
    else (reward, choice_i)

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Feedback, circle, joint_log_probabilities
    >>> types = [Feedback("off", np.array([[0.0, 0.0], [1.0, -1.0]])),
    ...          Feedback("correction", np.array([[1.0, 0.0], [0.5, 0.5], [0.0, 1.0]]))]
    >>> joint = joint_log_probabilities(circle(8), types, beta0=2.0)
    >>> total = sum(np.exp(per_type).sum(axis=-1) for per_type in joint)
    >>> bool(np.allclose(total, 1.0))                            # over every (type, answer) pair
    True
    """
    values, within = _within_types(rewards, types)
    log_type = _type_log_probabilities(_type_values(values, within), beta0)
    return [lp + log_type[..., i, None] for i, lp in enumerate(within)]


def answer_index(types: Sequence) -> tuple[np.ndarray, np.ndarray]:
    """Which type and which choice each column of the stacked ``answer`` axis is.

    Returns
    -------
    type_of_answer, choice_of_answer : ndarray of int, shape (answer,)
    """
    counts = [np.asarray(t.choice_features).shape[0] for t in types]
    type_of_answer = np.repeat(np.arange(len(types)), counts)
    choice_of_answer = np.concatenate([np.arange(count) for count in counts])
    return type_of_answer, choice_of_answer


def metareasoning_log_likelihoods(rewards: np.ndarray, types: Sequence, beta0) -> np.ndarray:
    """Eq. 12 for every possible answer at once, stacked: ``log P(i, c | r)``.

    Returns
    -------
    ndarray, shape (beta0, reward, answer) for a grid of ``beta0``, else (reward, answer)
    """
    return np.concatenate(joint_log_probabilities(rewards, types, beta0), axis=-1)


def naive_log_likelihoods(rewards: np.ndarray, types: Sequence) -> np.ndarray:
    """The naive model for every possible answer, stacked: ``log P(c | r, C_i)`` (Eq. 1 alone).

    Returns
    -------
    ndarray, shape (reward, answer)
    """
    return np.concatenate(within_type_log_probabilities(rewards, types), axis=-1)


def _check_answer(types: Sequence, type_index: int, answer: int) -> None:
    if not 0 <= type_index < len(types):
        raise ValueError(f"type_index {type_index} out of range; allowed: 0..{len(types) - 1}")
    n_choices = np.asarray(types[type_index].choice_features).shape[0]
    if not 0 <= answer < n_choices:
        raise ValueError(
            f"answer {answer} out of range for type {type_index}; allowed: 0..{n_choices - 1}"
        )


def metareasoning_log_likelihood(
    rewards: np.ndarray, types: Sequence, type_index: int, answer: int, beta0
) -> np.ndarray:
    """Eq. 12 for one observed feedback: ``log P(type_index, answer | r)``.

    Returns
    -------
    ndarray, shape (beta0, reward) for a grid of ``beta0``, else (reward,)

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Feedback, circle, metareasoning_log_likelihood, naive_log_likelihood
    >>> types = [Feedback("off", np.array([[0.0, 0.0], [1.0, -1.0]])),
    ...          Feedback("correction", np.array([[1.0, 0.0], [0.5, 0.5]]))]
    >>> rewards = circle(8)
    >>> meta = metareasoning_log_likelihood(rewards, types, type_index=0, answer=0, beta0=5.0)
    >>> naive = naive_log_likelihood(rewards, types, type_index=0, answer=0)
    >>> bool((meta <= naive).all())    # the type's probability, at most 1, multiplies the answer's
    True
    """
    _check_answer(types, type_index, answer)
    values, within = _within_types(rewards, types)
    log_type = _type_log_probabilities(_type_values(values, within), beta0)
    return within[type_index][:, answer] + log_type[..., type_index]


def naive_log_likelihood(
    rewards: np.ndarray, types: Sequence, type_index: int, answer: int
) -> np.ndarray:
    """The naive robot's likelihood of one observed feedback: ``log P(answer | r, C_type_index)``.

    Returns
    -------
    ndarray, shape (reward,)

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Feedback, circle, naive_log_likelihood
    >>> types = [Feedback("off", np.array([[0.0, 0.0], [1.0, -1.0]])),
    ...          Feedback("correction", np.array([[1.0, 0.0], [0.5, 0.5]]))]
    >>> naive = naive_log_likelihood(circle(8), types, type_index=1, answer=0)
    >>> bool(np.allclose(naive, types[1].log_likelihood(circle(8), answer=0)))   # Eq. 1 alone
    True
    """
    _check_answer(types, type_index, answer)
    return within_type_log_probabilities(rewards, [types[type_index]])[0][:, answer]


def answer_probabilities(true_rewards: np.ndarray, types: Sequence, beta0_star) -> np.ndarray:
    """The simulated human's answer frequencies ``P(i, c | r*)`` under ``beta0_star`` (D-13, D-14).

    Parameters
    ----------
    true_rewards : ndarray, shape (true_reward, feature) or (feature,)
    beta0_star : float or ndarray, shape (beta0,)
        The human's meta-rationality.

    Returns
    -------
    ndarray, shape ([beta0,] [true_reward,] answer)
        Sums to one over ``answer``; axes present as in the inputs.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import Feedback, answer_probabilities
    >>> types = [Feedback("off", np.array([[0.0, 0.0], [1.0, -1.0]])),
    ...          Feedback("correction", np.array([[1.0, 0.0], [0.5, 0.5]]))]
    >>> frequencies = answer_probabilities(np.array([1.0, 0.0]), types, beta0_star=2.5)
    >>> frequencies.shape, round(float(frequencies.sum()), 12)   # [answer]: 2 off + 2 correction
    ((4,), 1.0)
    """
    true_rewards = np.asarray(true_rewards, dtype=float)
    single = true_rewards.ndim == 1
    stacked = metareasoning_log_likelihoods(np.atleast_2d(true_rewards), types, beta0_star)
    probabilities = np.exp(stacked)
    return probabilities[..., 0, :] if single else probabilities


def posterior_log_weights(log_likelihoods: np.ndarray, log_prior: np.ndarray | None = None):
    """Eq. 6 for every possible answer at once: ``log b(r | answer)``, normalized over rewards.

    Parameters
    ----------
    log_likelihoods : ndarray, shape (..., reward, answer)
    log_prior : ndarray, shape (reward,), optional
        Uniform when omitted (D-10).

    Returns
    -------
    ndarray, shape (..., reward, answer)
        ``-inf`` columns (an answer no reward explains) stay ``-inf``.
    """
    log_likelihoods = np.asarray(log_likelihoods, dtype=float)
    if log_prior is not None:
        log_prior = np.asarray(log_prior, dtype=float)
        if log_prior.shape != (log_likelihoods.shape[-2],):
            raise ValueError(
                f"log_prior has shape {log_prior.shape}; allowed: "
                f"({log_likelihoods.shape[-2]},), one weight per reward"
            )
        log_likelihoods = log_likelihoods + log_prior[:, None]
    normalizer = logsumexp(log_likelihoods, axis=-2, keepdims=True)
    with np.errstate(invalid="ignore"):
        posterior = log_likelihoods - normalizer
    return np.where(np.isneginf(normalizer), -np.inf, posterior)


def expected_regret_over_answers(
    answer_frequencies: np.ndarray, log_posteriors: np.ndarray, regret_matrix: np.ndarray
) -> np.ndarray:
    """Expected regret of the robot's belief, averaged exactly over the human's answers (D-13).

    ``E[Regret | r*] = sum_{(i, c)} P(i, c | r*) sum_r b(r | i, c) regret(r*, r)``, the formula
    of Appendix D.3.

    Parameters
    ----------
    answer_frequencies : ndarray, shape (..., true_reward, answer)
        ``P(i, c | r*)`` (``answer_probabilities``).
    log_posteriors : ndarray, shape (..., reward, answer)
        The robot's posterior after each answer (``posterior_log_weights``).
    regret_matrix : ndarray, shape (true_reward, reward)
        ``regret(r*, r)``: the loss of acting on ``r`` when the truth is ``r*``.

    Returns
    -------
    ndarray, shape (..., true_reward)
        Leading axes broadcast between the two inputs.
    """
    regret_after_answer = np.asarray(regret_matrix, dtype=float) @ np.exp(log_posteriors)
    return np.einsum("...ta,...ta->...t", answer_frequencies, regret_after_answer)


def expected_kl_over_answers(
    answer_frequencies: np.ndarray, log_posteriors_p: np.ndarray, log_posteriors_q: np.ndarray
) -> np.ndarray:
    """``E_{(i, c) ~ P(. | r*)}[KL(P(r | i, c) || Q(r | i, c))]``, exact over answers (D-13).

    Parameters
    ----------
    answer_frequencies : ndarray, shape (..., true_reward, answer)
    log_posteriors_p, log_posteriors_q : ndarray, shape (..., reward, answer)

    Returns
    -------
    ndarray, shape (..., true_reward)
        ``inf`` where ``Q`` rules out a reward ``P`` keeps after an answer of positive frequency.
    """
    # P keeps a reward when log P > -inf, even where exp(log P) underflows to 0: if Q rules that
    # reward out the KL is +inf (not 0 * inf = nan, nor 0).
    log_p, log_q = np.broadcast_arrays(log_posteriors_p, log_posteriors_q)
    has_mass = log_p > -np.inf
    ruled_out = has_mass & (log_q == -np.inf)
    log_ratio = np.where(has_mass, log_p, 0.0) - np.where(has_mass & ~ruled_out, log_q, 0.0)
    kl_terms = np.where(ruled_out, np.inf, np.exp(log_p) * log_ratio)
    kl_per_answer = kl_terms.sum(axis=-2)
    # An answer of frequency 0 adds 0 even where its KL is inf (not 0 * inf = nan).
    kl_where_seen = np.where(answer_frequencies > 0, kl_per_answer[..., None, :], 0.0)
    weighted = answer_frequencies * kl_where_seen
    return weighted.sum(axis=-1)
