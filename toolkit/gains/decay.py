"""Certified V_1 dissipation rates: the largest ``alpha`` with ``dV/dt <= -alpha V_1``.

What is certified is a dissipation rate of ``V_1`` (the angle and speed part of ``V``) in the
derivative of the whole ``V = V_1 + V_2``, over the region of gains and damping; it is *not* an
exponential decay rate of the closed loop: ``V_2`` (the adaptive parameter errors) decays at no
certified rate, and the linearised loop can have modes slower than ``alpha / 2``
(docs/certificates.md). The function names (``decay_rate``, ``optimal_decay``, ...) are kept
for their callers.

With ``V_1 = 1/2 x^T P x`` and ``dV/dt <= -x^T Q'(d) x`` (eqn 29), the rate ``alpha`` is
certified when ``Q'_sym(d) - (alpha/2) P`` is positive semidefinite for every ``d`` in
``[d_lo, d_hi]``; that matrix is affine in ``d``, so the two end points suffice (a convex
combination of PSD matrices is PSD). For given gains the best ``alpha`` is twice the smallest
generalised eigenvalue of the pencil ``(Q'_sym(d), P)`` minimised over the end points: for 2x2
matrices the root of ``det(Q - mu P) = 0``,

.. math::

    \\mu_{\\min} = \\frac{q - \\sqrt{q^2 - 4 \\det P \\det Q}}{2 \\det P}, \\quad
    q = Q_{11} P_{22} + Q_{22} P_{11} - 2 Q_{12} P_{12}

(evaluated as ``2 det Q / (q + sqrt(...))`` when ``q > 0``, without cancellation). The rate is a
quasi-concave function of the gains (its superlevel sets are LMI-feasible sets), maximised here
over the box ``0 < k1 <= k1_max``, ``|k2| <= k2_max`` by a vectorised grid search with zooming
(:func:`optimal_decay`) and, as a cross-check, by bisection on ``alpha`` with an LMI
feasibility problem in cvxpy (:func:`optimal_decay_sdp`).

The rate is bounded by the structure of ``P``, not by the gains: ``alpha < 2 D / M`` always
(take ``x = (1, 0)``: ``2 Q'_11 / P_11 = 2 k1 / (D + k2 + M k1 / D) < 2 D / M`` since
``D + k2 > 0`` in the region).

The paper's rate (eqn 20) is ``lambda_1 = lambda_min(Q) / lambda_max(P)``; with the corrected
chain (docs/proofs.md, decay-rate) the certified rate is at least ``2 lambda_min / lambda_max``,
and the generalised eigenvalue is larger still.

Units: gains in pu/rad and pu s/rad, rates in 1/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from numpy.typing import ArrayLike

from toolkit.bounds.exact_arithmetic import dyadic, dyadic_down, is_positive_definite
from toolkit.gains.region import exact_admissible, lyapunov_matrix, q_prime_sym, region_lmis

__all__ = [
    "generalised_min_eigenvalue",
    "decay_rate",
    "paper_rate",
    "OptimalDecay",
    "optimal_decay",
    "optimal_decay_sdp",
    "decay_rate_sdp",
    "certify_decay",
]


def generalised_min_eigenvalue(Q: tuple, P: tuple) -> np.ndarray:
    """Smallest ``mu`` with ``det(Q - mu P) = 0`` for symmetric 2x2 ``Q`` and ``P > 0``.

    ``Q`` and ``P`` are given as ``(a11, a12, a22)`` triples of arrays (broadcast).
    """
    q11, q12, q22 = (np.asarray(v, dtype=float) for v in Q)
    p11, p12, p22 = (np.asarray(v, dtype=float) for v in P)
    det_p = p11 * p22 - p12 * p12
    det_q = q11 * q22 - q12 * q12
    q = q11 * p22 + q22 * p11 - 2 * q12 * p12
    root = np.sqrt(np.maximum(q * q - 4 * det_p * det_q, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        stable = np.where(q > 0, 2 * det_q / (q + root), (q - root) / (2 * det_p))
    return stable


def _pq(k1, k2, d, M, D):  # noqa: ANN001, ANN202
    P = (D + k2 + (M / D) * k1, M + 0 * k1, M * M / D + 0 * k1)
    Q = (k1, d / 2 + 0 * k1, (k2 + d) * (M / D))
    return Q, P


def decay_rate(k1: ArrayLike, k2: ArrayLike, M: ArrayLike, D: ArrayLike, d_lo: ArrayLike,
               d_hi: ArrayLike) -> np.ndarray:
    """Certified V_1 dissipation rate ``alpha`` (1/s) at given gains; ``<= 0`` (or nan) outside.

    ``dV/dt <= -alpha V_1`` (plus the smoothing term) for every ``d`` in ``[d_lo, d_hi]``; not an
    exponential decay rate of the state (``V_2`` is not dissipated).

    ``alpha = 2 min_{d in {d_lo, d_hi}} mu_min(Q'_sym(d), P)``; ``P`` must be positive definite
    (outside the region the value is set to ``-inf``).

    Examples
    --------
    >>> round(float(decay_rate(1.0, 1.0, 1.0, 1.0, 0.0, 0.0)), 6)
    0.585786
    """
    k1, k2 = np.asarray(k1, dtype=float), np.asarray(k2, dtype=float)
    M, D = np.asarray(M, dtype=float), np.asarray(D, dtype=float)
    out = None
    for d in (d_lo, d_hi):
        Q, P = _pq(k1, k2, np.asarray(d, dtype=float), M, D)
        mu = generalised_min_eigenvalue(Q, P)
        out = mu if out is None else np.minimum(out, mu)
    p_ok = (M * k1 + D * k2 > 0) & (k1 > 0)
    return np.where(p_ok, 2 * out, -np.inf)


def paper_rate(k1: ArrayLike, k2: ArrayLike, M: ArrayLike, D: ArrayLike, d_lo: ArrayLike,
               d_hi: ArrayLike) -> np.ndarray:
    """The paper's ``lambda_1 = lambda_min(Q'_sym) / lambda_max(P)`` (1/s), worst end point.

    With ``d = 0`` this is eqn 20's ``lambda_min(Q) / lambda_max(P)``.
    """
    k1, k2 = np.asarray(k1, dtype=float), np.asarray(k2, dtype=float)
    M, D = np.asarray(M, dtype=float), np.asarray(D, dtype=float)

    def eig(a11, a12, a22, sign):  # noqa: ANN001, ANN202
        mean, half = (a11 + a22) / 2, np.sqrt(((a11 - a22) / 2) ** 2 + a12 * a12)
        return mean + sign * half

    out = None
    for d in (d_lo, d_hi):
        Q, P = _pq(k1, k2, np.asarray(d, dtype=float), M, D)
        lam = eig(*Q, -1) / eig(*P, 1)
        out = lam if out is None else np.minimum(out, lam)
    return out


@dataclass(frozen=True)
class OptimalDecay:
    """Gains maximising the certified V_1 dissipation rate of every machine (arrays).

    Attributes
    ----------
    alpha : numpy.ndarray
        The best V_1 dissipation rate found (1/s).
    k1, k2 : numpy.ndarray
        The gains achieving it (pu/rad, pu s/rad).
    """

    alpha: np.ndarray
    k1: np.ndarray
    k2: np.ndarray


def optimal_decay(M: ArrayLike, D: ArrayLike, d_lo: ArrayLike, d_hi: ArrayLike,
                  k1_max: ArrayLike, k2_max: ArrayLike, grid: int = 21,
                  rounds: int = 12) -> OptimalDecay:
    """Maximise :func:`decay_rate` over ``0 < k1 <= k1_max``, ``|k2| <= k2_max`` (vectorised).

    A ``grid x grid`` search over the box for all machines at once, then ``rounds`` times on a
    box of two cells around the best point (clipped to the admissible box). The rate is
    quasi-concave in the gains, so the search converges to the maximum; the SDP bisection
    :func:`optimal_decay_sdp` is the independent check.
    """
    M, D, d_lo, d_hi, k1_max, k2_max = np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(a, dtype=float)) for a in (M, D, d_lo, d_hi, k1_max, k2_max)))
    n = M.shape[0]
    lo1, hi1 = np.zeros(n), k1_max.copy()
    lo2, hi2 = -k2_max.copy(), k2_max.copy()
    t = np.linspace(0.0, 1.0, grid)
    best_a = np.full(n, -np.inf)
    best_1, best_2 = k1_max.copy(), k2_max.copy()
    cols = (slice(None), None, None)
    for _ in range(rounds + 1):
        g1 = lo1[:, None] + (hi1 - lo1)[:, None] * t[None, :]
        g1 = np.where(g1 > 0, g1, (hi1 - lo1)[:, None] * 1e-6 + lo1[:, None])
        g1[:, -1] = hi1  # the end points exactly (the box bound is often the optimum)
        g2 = lo2[:, None] + (hi2 - lo2)[:, None] * t[None, :]
        g2[:, 0], g2[:, -1] = lo2, hi2
        K1, K2 = g1[:, :, None], g2[:, None, :]
        a = decay_rate(K1, K2, M[cols], D[cols], d_lo[cols], d_hi[cols])
        flat = a.reshape(n, -1)
        arg = np.argmax(flat, axis=1)
        value = flat[np.arange(n), arg]
        i1, i2 = np.unravel_index(arg, (grid, grid))
        k1 = g1[np.arange(n), i1]
        k2 = g2[np.arange(n), i2]
        better = value > best_a
        best_a = np.where(better, value, best_a)
        best_1 = np.where(better, k1, best_1)
        best_2 = np.where(better, k2, best_2)
        step1, step2 = 2 * (hi1 - lo1) / (grid - 1), 2 * (hi2 - lo2) / (grid - 1)
        lo1, hi1 = np.maximum(best_1 - step1, 0.0), np.minimum(best_1 + step1, k1_max)
        lo2, hi2 = np.maximum(best_2 - step2, -k2_max), np.minimum(best_2 + step2, k2_max)
    return OptimalDecay(best_a, best_1, best_2)


def decay_rate_sdp(k1: float, k2: float, M: float, D: float, d_lo: float, d_hi: float,
                   tol: float = 1e-9) -> float:
    """The V_1 dissipation rate at fixed gains by bisection on LMI feasibility.

    The cross-check of the closed form :func:`decay_rate`.
    """
    lo, hi = 0.0, 2 * D / M
    for _ in range(80):
        if hi - lo <= tol * max(1.0, hi):
            break
        mid = (lo + hi) / 2
        ok = True
        for d in (d_lo, d_hi):
            Q = np.array(q_prime_sym(k1, k2, d, M, D), dtype=float)
            P = np.array(lyapunov_matrix(k1, k2, M, D), dtype=float)
            if np.linalg.eigvalsh(Q - mid / 2 * P)[0] < 0:
                ok = False
        lo, hi = (mid, hi) if ok else (lo, mid)
    return lo


def optimal_decay_sdp(M: float, D: float, d_lo: float, d_hi: float, k1_max: float,
                      k2_max: float, tol: float = 1e-6) -> tuple[float, float, float]:
    """Maximum V_1 dissipation rate over the gain box by bisection on ``alpha`` (LMI, cvxpy).

    For fixed ``alpha`` the set of gains with ``Q'_sym(d) - (alpha/2) P >= 0`` at both end
    points is an LMI (affine in ``(k1, k2)``), so the quasi-concave maximisation is a sequence
    of convex feasibility problems (one parametrised cvxpy problem, ``alpha`` a Parameter).

    Returns
    -------
    (alpha, k1, k2)
        Rate (1/s, within ``tol`` relative of the maximum) and feasible gains for it.
    """
    import cvxpy as cp

    k1, k2 = cp.Variable(), cp.Variable()
    alpha = cp.Parameter(nonneg=True)
    cons = region_lmis(k1, k2, M, D, d_lo, d_hi, alpha=alpha)
    cons += [k1 >= 0, k1 <= k1_max, k2 >= -k2_max, k2 <= k2_max]
    problem = cp.Problem(cp.Minimize(0), cons)
    lo, hi = 0.0, 2 * D / M
    gains = (math.nan, math.nan)
    while hi - lo > tol * hi:
        alpha.value = (lo + hi) / 2
        problem.solve(solver=cp.CLARABEL)
        if problem.status in ("optimal", "optimal_inaccurate"):
            lo, gains = alpha.value, (float(k1.value), float(k2.value))
        else:
            hi = alpha.value
    return lo, gains[0], gains[1]


def certify_decay(alpha: float, k1: float, k2: float, M: float, D: float, d_lo: float,
                  d_hi: float, slack: float = 1e-9) -> tuple[bool, Fraction, Fraction, Fraction]:
    """Exact certificate of a V_1 dissipation rate: rational gains and rate just below ``alpha``.

    The gains are rounded to dyadic rationals, the rate to a dyadic rational below
    ``alpha (1 - slack)``, and ``Q'_sym(d) - (alpha/2) P`` is checked positive definite at both
    end points (and the gains admissible) in exact arithmetic, with ``M``, ``D``, ``d`` taken at
    their exact float values.

    Returns
    -------
    (ok, alpha_q, k1_q, k2_q)
        Whether the certificate holds and the rational rate (1/s) and gains.
    """
    k1q, k2q = dyadic(k1, 52), dyadic(k2, 52)
    aq = dyadic_down(alpha * (1 - slack), 52)
    if not aq > 0:
        return False, aq, k1q, k2q
    Mq, Dq = Fraction(M), Fraction(D)
    P = lyapunov_matrix(k1q, k2q, Mq, Dq)
    ok = exact_admissible(k1q, k2q, M, D, d_lo, d_hi) and is_positive_definite(P)
    for d in (Fraction(d_lo), Fraction(d_hi)):
        if not ok:
            break
        Q = q_prime_sym(k1q, k2q, d, Mq, Dq)
        ok = is_positive_definite([[Q[r][c] - aq / 2 * P[r][c] for c in range(2)]
                                   for r in range(2)])
    return bool(ok), aq, k1q, k2q
