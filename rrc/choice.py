"""Boltzmann-rational choice (Eq. 1) in log space, its constraint limit, and Appendix A.

Array convention: ``values[..., choice]``. The last axis enumerates the choice set C; every
leading axis (typically ``reward``, optionally a grid of betas in front of it) is a batch axis.
``values[r, c]`` is the expected return of choice c's grounding under reward r,

    values[r, c] = E_{xi ~ psi(c)}[r(xi)],

the return of the trajectory itself for a deterministic grounding, and the expectation over the
grounding's trajectory distribution for a stochastic one (for a linear reward
``r(xi) = w . phi(xi)`` this is ``w . E[phi(xi)]``, the reward times the feature expectation).

A value of ``-inf`` marks a choice that is not reachable in that row: it gets probability zero
for every beta (including beta = 0) and never takes part in normalization.

Eq. 1 (Boltzmann-rational choice)::

    P(c | r, C) = exp(beta * values[r, c]) / sum_{c' in C} exp(beta * values[r, c'])

beta = +inf is the constraint interpretation (mass spread equally over the argmax set),
beta = 0 is uniformly random, beta = -inf is anti-rational (the argmin set).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

TIE_TOLERANCE = 1e-9
"""Relative tolerance deciding ties in the beta = +/-inf limit.

The tie rule, at each option's own scale: in the beta = +inf limit a reachable option c is tied
with the row's best value ``top`` when ``top - values[c] <= TIE_TOLERANCE * max(|top|,
|values[c]|)`` (at -inf the same with the row's least value). Whether c is tied depends on c and
the best value only, so no other option changes it, and for two options it is the pairwise rule
of :func:`rrc.selection.kernels.counts.comparison_counts`. Identical trajectories reached
through different floating-point paths (summed in another order, say) must count as one best
answer, or a hard constraint would wrongly rule out rewards.

Outside the tie band (``top - values[c]`` above the tolerance) the limit equals the limit of
large finite beta: option c gets probability 0 at +inf and ``exp(-beta (top - values[c]))``
relative to the best at finite beta. Inside the band the limit treats c as tied with the best,
which a finite beta does not do once ``beta (top - values[c])`` is large: for ``[1, 1 + 1e-10]``
beta = +inf gives [0.5, 0.5] by this rule and beta = 1e13 gives [0, 1]."""

_BETA_SEARCH_LIMIT = 1e12
"""Largest |beta| * (max - min) tried by ``beta_from_epsilon`` before answering +/-inf: beyond it
the Boltzmann distribution equals its limit to double precision."""


_BLOCK_ELEMENTS = 2**16
"""Elements of ``values`` processed at once: rows are handled in blocks small enough for the
CPU cache, so the several passes of the kernel do not each stream the whole matrix from memory
and no matrix-sized temporaries are allocated."""


def _as_values(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    if values.ndim < 1 or values.shape[-1] == 0:
        raise ValueError(
            f"values: got shape {values.shape}; allowed: a non-empty last (choice) axis"
        )
    return values


def _as_beta(beta: float | np.ndarray, batch_shape: tuple[int, ...]) -> np.ndarray:
    beta = np.asarray(beta, dtype=float)
    if np.isnan(beta).any():
        raise ValueError("beta: got nan; allowed: a number in [-inf, +inf]")
    try:
        shape = np.broadcast_shapes(beta.shape, batch_shape)
    except ValueError:
        raise ValueError(
            f"beta of shape {beta.shape} does not broadcast with the batch shape {batch_shape} "
            "of values (values.shape[:-1])"
        ) from None
    return np.broadcast_to(beta, shape)


def _check_block(values: np.ndarray) -> bool:
    """Validate a block of rows; True when every choice is reachable (all values finite)."""
    if np.isfinite(values).all():
        return True
    if np.isnan(values).any() or (values == np.inf).any():
        raise ValueError("values: got nan or +inf; allowed: finite or -inf (unreachable choice)")
    if not (values > -np.inf).any(axis=-1).all():
        raise ValueError("every row of values needs at least one reachable (> -inf) choice")
    return False


def _limit_log_probabilities(values: np.ndarray, sign: float) -> np.ndarray:
    """Log-probabilities of the beta = sign * inf limit: uniform over the argmax (argmin) set.

    Ties by the rule of :data:`TIE_TOLERANCE`: ``best - v <= TIE_TOLERANCE * max(|best|, |v|)``
    (oriented by ``sign``), written as ``(best - tolerance) - v <= 0`` like
    :func:`rrc.selection.kernels.counts.comparison_counts`, so the two agree to the last bit.
    """
    tied = _limit_tied(values, sign)
    count = tied.sum(axis=-1, keepdims=True)
    return np.where(tied, -np.log(count), -np.inf)


def _limit_tied(values: np.ndarray, sign: float) -> np.ndarray:
    """The argmax (argmin) set of the beta = sign * inf limit, ``tied[row, choice]``: the
    choices :func:`_limit_log_probabilities` gives a positive probability."""
    reachable = values > -np.inf
    if reachable.all():
        oriented, magnitude = (values if sign > 0 else -values), np.abs(values)
    else:
        oriented = np.where(reachable, sign * values, -np.inf)
        magnitude = np.where(reachable, np.abs(values), 0.0)
    best = oriented.max(axis=-1, keepdims=True)
    scale = np.maximum(np.abs(best), magnitude)
    return (best - TIE_TOLERANCE * scale) - oriented <= 0


def _shift_reference(values: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """The row's max where beta >= 0 and min where beta < 0 (over reachable choices)."""
    if (beta >= 0).all():
        return values.max(axis=-1, keepdims=True)
    low = np.where(values > -np.inf, values, np.inf).min(axis=-1, keepdims=True)
    if (beta < 0).all():
        return low
    return np.where(beta >= 0, values.max(axis=-1, keepdims=True), low)


def _finite_log_probabilities(
    values: np.ndarray, beta: np.ndarray, all_reachable: bool, out: np.ndarray
) -> None:
    """Eq. 1 for finite beta, written into ``out``; ``values`` (rows, choice), ``beta`` (rows,).

    Values are shifted by the row's max (beta >= 0) or min (beta < 0) before scaling, so every
    exponent is <= 0, the best choice's exponent is 0 and the normalizer lies in [1, |C|]: no
    overflow and no nan for any finite beta.
    """
    beta = beta[:, None]
    reference = _shift_reference(values, beta)
    if all_reachable:
        np.subtract(values, reference, out=out)
        out *= beta
    else:
        reachable = values > -np.inf
        shifted = np.where(reachable, values - reference, 0.0)
        out[...] = np.where(reachable, beta * shifted, -np.inf)
    out -= np.log(np.exp(out).sum(axis=-1, keepdims=True))


def _rational_log_probabilities(values: np.ndarray, beta: np.ndarray, out: np.ndarray) -> bool:
    """The common case, every beta finite and > 0, in the fewest passes; False if not taken.

    Here an unreachable choice needs no mask (``beta * (-inf - max) = -inf``), and the row max
    alone validates the block: nan and +inf propagate into it, and a max of -inf means a row
    without reachable choices.
    """
    if not ((beta > 0) & (beta < np.inf)).all():
        return False
    _rational_rows(values, beta[:, None], out)
    return True


def _rational_rows(values: np.ndarray, beta, out: np.ndarray) -> None:
    """:func:`_rational_log_probabilities` once taken: ``beta`` a finite positive number or a
    column ``(rows, 1)`` of them (the same products either way)."""
    top = values.max(axis=-1, keepdims=True)
    if not np.isfinite(top).all():
        _check_block(values)
    np.subtract(values, top, out=out)
    out *= beta
    out -= np.log(np.exp(out).sum(axis=-1, keepdims=True))


def _block_log_probabilities(values: np.ndarray, beta: np.ndarray, out: np.ndarray) -> None:
    if _rational_log_probabilities(values, beta, out):
        return
    all_reachable = _check_block(values)
    infinite = np.isinf(beta)
    if not infinite.any():
        _finite_log_probabilities(values, beta, all_reachable, out)
        return
    for sign in (1.0, -1.0):  # one limit on every row: no copies of the rows
        if (beta == sign * np.inf).all():
            out[...] = _limit_log_probabilities(values, sign)
            return
    finite = ~infinite
    if finite.any():
        finite_out = np.empty((int(finite.sum()), values.shape[-1]))
        _finite_log_probabilities(values[finite], beta[finite], all_reachable, finite_out)
        out[finite] = finite_out
    for sign in (1.0, -1.0):
        rows = beta == sign * np.inf
        if rows.any():
            out[rows] = _limit_log_probabilities(values[rows], sign)


def log_choice_probabilities(values: np.ndarray, beta: float | np.ndarray) -> np.ndarray:
    """Log of Eq. 1, ``log P(c | r, C)``, batched over every leading axis.

    Parameters
    ----------
    values : array, shape (..., choice)
        Expected return of each choice's grounding (see the module docstring); ``-inf`` marks an
        unreachable choice. Each row needs at least one reachable choice.
    beta : float or array
        Rationality coefficient, broadcastable with ``values.shape[:-1]`` (one beta per reward,
        or a grid of betas on a leading axis the caller adds, e.g. ``values[None]`` with
        ``beta[:, None]``). ``+inf`` / ``-inf`` give the constraint limits.

    Returns
    -------
    log_probabilities : array, shape broadcast(beta.shape, values.shape[:-1]) + (choice,)
        ``log P(c | r, C)``; each row's probabilities sum to one. Finite for every reachable
        choice whenever ``|beta| * (max - min)`` stays below about 1e300; in the +/-inf limit,
        ``-log k`` on the k tied best (worst) choices (ties within ``TIE_TOLERANCE``) and
        ``-inf`` elsewhere. Never nan.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import log_choice_probabilities
    >>> values = np.array([[1.0, 0.0, 0.0], [2.0, 2.0, 0.0]])    # values[reward, choice]
    >>> np.exp(log_choice_probabilities(values, 0.0)).round(3).tolist()    # beta = 0: uniform
    [[0.333, 0.333, 0.333], [0.333, 0.333, 0.333]]
    >>> np.exp(log_choice_probabilities(values, np.inf)).round(6).tolist()  # the best, ties shared
    [[1.0, 0.0, 0.0], [0.5, 0.5, 0.0]]
    >>> bool(np.isfinite(log_choice_probabilities(values * 1e6, 1e4)[:, :2]).all())
    True
    """
    values = _as_values(values)
    n_choices = values.shape[-1]
    block = max(1, _BLOCK_ELEMENTS // n_choices)
    if np.ndim(beta) == 0 and (0 < float(beta) < np.inf or np.isinf(beta)):
        # the common cases, one finite positive beta or one limit: no beta array
        beta = float(beta)
        rows = values.reshape(-1, n_choices)
        out = np.empty(rows.shape)
        for start in range(0, rows.shape[0], block):
            stop = start + block
            if np.isinf(beta):
                _check_block(rows[start:stop])
                out[start:stop] = _limit_log_probabilities(rows[start:stop], np.sign(beta))
            else:
                _rational_rows(rows[start:stop], beta, out[start:stop])
        return out.reshape(values.shape)
    beta = _as_beta(beta, values.shape[:-1])
    rows = np.broadcast_to(values, beta.shape + (n_choices,)).reshape(-1, n_choices)
    betas = beta.reshape(-1)
    out = np.empty(rows.shape)
    for start in range(0, rows.shape[0], block):
        stop = start + block
        _block_log_probabilities(rows[start:stop], betas[start:stop], out[start:stop])
    return out.reshape(beta.shape + (n_choices,))


def best_choices(values: np.ndarray) -> np.ndarray:
    """The choices of positive probability in the beta = +inf limit, ``best[..., choice]``
    (the argmax set, ties within :data:`TIE_TOLERANCE`): exactly
    ``log_choice_probabilities(values, np.inf) > -np.inf``, without the logarithms.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc.choice import best_choices
    >>> best_choices(np.array([[1.0, 0.0, 1.0], [2.0, -np.inf, 3.0]])).tolist()
    [[True, False, True], [False, False, True]]
    """
    values = _as_values(values)
    n_choices = values.shape[-1]
    rows = values.reshape(-1, n_choices)
    out = np.empty(rows.shape, dtype=bool)
    block = max(1, _BLOCK_ELEMENTS // n_choices)
    for start in range(0, rows.shape[0], block):
        stop = start + block
        _check_block(rows[start:stop])
        out[start:stop] = _limit_tied(rows[start:stop], 1.0)
    return out.reshape(values.shape)


def choice_probabilities(values: np.ndarray, beta: float | np.ndarray) -> np.ndarray:
    """Eq. 1, ``P(c | r, C)``; shapes as in :func:`log_choice_probabilities`.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import choice_probabilities
    >>> choice_probabilities(np.array([0.0, np.log(3.0)]), 1.0).round(6).tolist()
    [0.25, 0.75]
    """
    return np.exp(log_choice_probabilities(values, beta))


def expected_value(values: np.ndarray, beta: float | np.ndarray) -> np.ndarray:
    """Expected value of the chosen option, ``E_beta[v] = sum_c P_beta(c) values[..., c]``.

    Parameters
    ----------
    values : array, shape (..., choice)
    beta : float or array, broadcastable with ``values.shape[:-1]``

    Returns
    -------
    array, shape broadcast(beta.shape, values.shape[:-1])
        Non-decreasing in beta (strictly increasing unless all reachable values are equal).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import expected_value
    >>> bool(np.isclose(expected_value(np.array([0.0, np.log(3.0)]), 1.0), 0.75 * np.log(3.0)))
    True
    """
    probabilities = choice_probabilities(values, beta)
    values = np.broadcast_to(np.asarray(values, dtype=float), probabilities.shape)
    # Unreachable choices (-inf) have probability zero and must add 0, not 0 * -inf = nan.
    safe_values = np.where(probabilities > 0, values, 0.0)
    return (probabilities * safe_values).sum(axis=-1)


def boltzmann_entropy(values: np.ndarray, beta: float | np.ndarray) -> np.ndarray:
    """Shannon entropy (nats) of Eq. 1, ``H = -sum_c P(c) log P(c)``, with ``0 log 0 = 0``.

    Returns an array of shape broadcast(beta.shape, values.shape[:-1]); ``log |C|`` at beta = 0,
    ``log k`` in the +/-inf limit with k tied choices.

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import boltzmann_entropy
    >>> bool(np.isclose(boltzmann_entropy(np.array([1.0, 2.0, 3.0]), 0.0), np.log(3)))
    True
    >>> float(boltzmann_entropy(np.array([1.0, 2.0, 3.0]), np.inf)) == 0.0    # one answer
    True
    """
    log_probabilities = log_choice_probabilities(values, beta)
    probabilities = np.exp(log_probabilities)
    safe_logs = np.where(probabilities > 0, log_probabilities, 0.0)
    return -(probabilities * safe_logs).sum(axis=-1)


def _as_choice_values(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or values.size == 0 or not np.isfinite(values).all():
        raise ValueError(
            f"values: got shape {values.shape} (or a value not finite); allowed: a non-empty "
            "1-D array of finite returns, one per choice"
        )
    return values


def epsilon_from_beta(values: np.ndarray, beta: float | np.ndarray) -> np.ndarray | float:
    """Satisficing error of a Boltzmann chooser (Appendix A): ``eps = max v - E_beta[v]``.

    Parameters
    ----------
    values : array, shape (choice,)
        Finite returns of the choice set.
    beta : float or array of any shape

    Returns
    -------
    float or array of beta's shape
        In ``[0, max - min]``; 0 at beta = +inf, ``max - mean`` at beta = 0, ``max - min`` at
        beta = -inf. Non-increasing in beta. Computed as ``E_beta[max v - v]``, a sum of
        non-negative terms, so it keeps its relative precision when ``|values|`` is large
        against ``max - min``; :func:`beta_from_epsilon` inverts it (see there for the
        round trip's tolerance).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import epsilon_from_beta
    >>> values = np.array([0.0, 1.0, 5.0])
    >>> round(float(epsilon_from_beta(values, 0.0)), 6)   # beta = 0: max - mean
    3.0
    >>> float(epsilon_from_beta(values, np.inf))       # perfectly rational: no error
    0.0
    """
    values = _as_choice_values(values)
    # E[max - v] on the shifted values, not max - E[v]: the difference of two nearly equal
    # numbers loses every digit when |values| is large against max - min (or beta is large).
    gaps = values.max() - values
    epsilon = choice_probabilities(values, beta) @ gaps
    epsilon = np.clip(epsilon, 0.0, gaps.max())
    return float(epsilon) if np.ndim(epsilon) == 0 else epsilon


def _solve_beta(values: np.ndarray, epsilon: float) -> float:
    low, high = values.min(), values.max()
    span = high - low
    if span == 0:
        # Every distribution has expected value max: eps = 0 is the only satisfiable threshold
        # and the maximum-entropy answer is uniform, i.e. beta = 0.
        if epsilon != 0:
            raise ValueError(
                f"epsilon: got {epsilon}; allowed: 0, as all values are equal (max - min = 0)"
            )
        return 0.0
    if not 0 <= epsilon <= span:
        raise ValueError(
            f"epsilon: got {epsilon}; allowed: a number in [0, max - min] = [0, {span}]"
        )
    if epsilon == 0:
        return np.inf
    if epsilon == span:
        return -np.inf
    # Solve on values scaled to [0, 1], so the root has a scale-free bracket. On the rational
    # side the shortfall sum_c P(c) (1 - u_c) is matched to eps / span, on the anti-rational
    # side the surplus sum_c P(c) u_c to (span - eps) / span: each is computed without
    # cancellation, so eps within a few ulps of 0 or of span still gives a finite beta.
    unit_values = (values - low) / span
    shortfall = _satisficing_gap(unit_values, 1.0 - unit_values, epsilon / span)
    if shortfall(0.0) > 0:
        return _root_from_zero(shortfall, direction=1.0) / span
    surplus = _satisficing_gap(unit_values, unit_values, (span - epsilon) / span)
    if surplus(0.0) > 0:
        return _root_from_zero(surplus, direction=-1.0) / span
    # Neither side is short of its target at beta = 0: eps is max - mean up to rounding.
    return 0.0


def _satisficing_gap(
    unit_values: np.ndarray, weights: np.ndarray, target: float
) -> Callable[[float], float]:
    """``beta -> sum_c P_beta(c) weights[c] - target``, decreasing in |beta| on its side."""

    def gap(unit_beta: float) -> float:
        return float(choice_probabilities(unit_values, unit_beta) @ weights) - target

    return gap


def _root_from_zero(gap: Callable[[float], float], direction: float) -> float:
    """Root of ``gap`` (positive at 0) on the side ``direction``; the bracket doubles outward."""
    inner, outer = 0.0, direction
    while gap(outer) > 0:
        if abs(outer) > _BETA_SEARCH_LIMIT:
            return direction * np.inf
        inner, outer = outer, 2.0 * outer
    low, high = sorted((inner, outer))
    from scipy.optimize import brentq  # here: `import rrc` does not load scipy's solvers

    return brentq(gap, low, high, xtol=1e-14, rtol=1e-14, maxiter=500)


def beta_from_epsilon(values: np.ndarray, epsilon: float | np.ndarray) -> np.ndarray | float:
    """Rationality of a satisficing chooser (Appendix A, Theorem A.1 and Corollary A.1).

    Solves the satisficing constraint (8), ``E_beta[v] = max v - eps``, for beta with a
    bracketing root finder (Brent's method; the bracket grows geometrically from 0 in the
    direction of the root). The Boltzmann distribution with this beta is the maximum-entropy
    distribution meeting the constraint.

    Parameters
    ----------
    values : array, shape (choice,)
        Finite returns of the choice set.
    epsilon : float or array
        Satisficing error, in ``[0, eps_max]`` with ``eps_max = max - min`` (the paper prints
        ``min - max``, a sign typo).

    Returns
    -------
    float or array of epsilon's shape
        beta, decreasing in eps: ``+inf`` at eps = 0, 0 at eps = ``max - mean``, ``-inf`` at
        eps = ``max - min``. An eps so close to a limit that no finite beta with
        ``|beta| (max - min) <= 1e12`` reaches it also gives ``+/-inf``. When all values are
        equal, eps must be 0 and the answer is beta = 0 (every beta gives the uniform
        distribution, which is the maximum-entropy one).

    Raises
    ------
    ValueError
        If eps lies outside ``[0, max - min]``.

    Notes
    -----
    Round trip with :func:`epsilon_from_beta` (tested for ``|values|`` up to 1e8 and spans
    from 1e-3 to 1e3): ``b' = beta_from_epsilon(v, epsilon_from_beta(v, b))`` reproduces the
    epsilon to ``1e-12 (max - min)`` for every b, including +/-inf, and equals b to
    ``1e-6 (1 + |b| (max - min)) / (max - min)`` where ``|b| (max - min) <= 20`` (beyond, eps
    is so close to 0 or to ``max - min`` that many betas give the same eps in double precision).

    Examples
    --------
    >>> import numpy as np
    >>> from rrc import beta_from_epsilon, epsilon_from_beta
    >>> values = np.array([0.0, 1.0, 5.0])
    >>> abs(float(beta_from_epsilon(values, 3.0))) < 1e-6   # eps = max - mean: beta = 0
    True
    >>> round(float(beta_from_epsilon(values, epsilon_from_beta(values, 0.7))), 9)   # round trip
    0.7
    """
    values = _as_choice_values(values)
    epsilon = np.asarray(epsilon, dtype=float)
    if np.isnan(epsilon).any():
        raise ValueError("epsilon: got nan; allowed: a number in [0, max - min]")
    betas = np.array([_solve_beta(values, float(eps)) for eps in epsilon.ravel()])
    return float(betas[0]) if epsilon.ndim == 0 else betas.reshape(epsilon.shape)
