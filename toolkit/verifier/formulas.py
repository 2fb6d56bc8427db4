"""The formulas the trusted base checks, written once here in exact rational arithmetic.

Standard library only; every input and output is a :class:`fractions.Fraction` (or a list of
them). Each formula is tied to the sympy proof it comes from by ``tests/test_verifier_core.py``,
which evaluates both at random exact rationals:

- :func:`lyapunov_matrix` ``P_i`` (proofs: lyapunov-matrix),
- :func:`q_prime` the symmetric part of ``Q'_i(d)`` (proofs: damping-error-system,
  damping-condition),
- :func:`quadratic_extremum` and :func:`power_range` the closed-form range of ``P_ei``
  (proofs: exact-bound),
- :func:`reference_powers` ``P`` and ``Q`` of every node at the reference state, enclosed,
- :func:`lyapunov_value` ``V_i(t0)`` and :func:`transient_bounds` (proofs: integration-bound).

Units: pu of the system base, rad, s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction

from toolkit.verifier.exact import cos_sin, sqrt_up

__all__ = [
    "lyapunov_matrix",
    "q_prime",
    "inverse_2x2",
    "quadratic_extremum",
    "power_range",
    "node_rotations",
    "pair_rotation",
    "reference_powers",
    "lyapunov_value",
    "transient_bounds",
    "generalised_min_eigenvalue",
    "paper_rate",
]

Matrix = list[list[Fraction]]


def lyapunov_matrix(k1: Fraction, k2: Fraction, M: Fraction, D: Fraction) -> Matrix:
    """``P_i = [[D + k2 + (M/D) k1, M], [M, M^2/D]]`` (proof of Theorem 1, eqn 15)."""
    return [[D + k2 + M / D * k1, M], [M, M * M / D]]


def q_prime(k1: Fraction, k2: Fraction, d: Fraction, M: Fraction, D: Fraction) -> Matrix:
    """Symmetric part of ``Q'_i`` (eqn 29 as corrected): ``[[k1, d/2], [d/2, (k2 + d) M/D]]``."""
    return [[k1, d / 2], [d / 2, (k2 + d) * (M / D)]]


def inverse_2x2(P: Sequence[Sequence[Fraction]]) -> Matrix:
    """The inverse of a nonsingular 2 x 2 rational matrix."""
    det = P[0][0] * P[1][1] - P[0][1] * P[1][0]
    return [[P[1][1] / det, -P[0][1] / det], [-P[1][0] / det, P[0][0] / det]]


def quadratic_extremum(a: Fraction, b: Fraction, lo: Fraction, hi: Fraction,
                       maximise: bool) -> Fraction:
    """Extremum of ``a e^2 + b e`` over ``e`` in ``[lo, hi]`` (end points and the vertex)."""
    candidates = [lo, hi]
    if a != 0:
        vertex = -b / (2 * a)
        if lo < vertex < hi:
            candidates.append(vertex)
    values = [a * e * e + b * e for e in candidates]
    return max(values) if maximise else min(values)


def power_range(G: Sequence[Sequence[Fraction]], B: Sequence[Sequence[Fraction]],
                E_min: Sequence[Fraction], E_max: Sequence[Fraction],
                i: int) -> tuple[Fraction, Fraction]:
    """Outward-rounded ``(P_min_lower, P_max_upper)`` of ``P_ei`` over all angles and the box.

    ``P_ei = G_ii E_i^2 + E_i sum_j E_j |Y_ij| cos(delta_ij - phi_ij)``: the sum ranges within
    ``[-S, S]``, ``S = sum_{j != i} E_jmax |Y_ij|``, with ``|Y_ij|`` rounded up; then the extrema
    of ``G_ii e^2 +- S e`` over ``e`` in ``[E_imin, E_imax]``.
    """
    s_up = sum((E_max[j] * sqrt_up(G[i][j] ** 2 + B[i][j] ** 2)
                for j in range(len(G)) if j != i), Fraction(0))
    lower = quadratic_extremum(G[i][i], -s_up, E_min[i], E_max[i], maximise=False)
    upper = quadratic_extremum(G[i][i], s_up, E_min[i], E_max[i], maximise=True)
    return lower, upper


def node_rotations(delta: Sequence[Fraction]) -> list[tuple[Fraction, Fraction, Fraction]]:
    """``(cos, sin, error)`` of every reference angle (rad), rational (:func:`cos_sin`)."""
    return [cos_sin(d) for d in delta]


def pair_rotation(rot: Sequence[tuple[Fraction, Fraction, Fraction]], i: int,
                  j: int) -> tuple[Fraction, Fraction, Fraction]:
    """``(c, s, e)`` enclosing ``cos(delta_i - delta_j)`` and ``sin(delta_i - delta_j)``.

    From the nodes' enclosures by the angle-difference formulas; with ``|c_k - cos| <= e_k``
    (likewise sin) and ``|cos|, |sin| <= 1`` the products are off by at most
    ``2 (e_i + e_j) + 2 e_i e_j``.
    """
    ci, si, ei = rot[i]
    cj, sj, ej = rot[j]
    error = 2 * (ei + ej) + 2 * ei * ej
    return ci * cj + si * sj, si * cj - ci * sj, error


def reference_powers(G: Sequence[Sequence[Fraction]], B: Sequence[Sequence[Fraction]],
                     E: Sequence[Fraction], delta: Sequence[Fraction]
                     ) -> tuple[list[Fraction], list[Fraction], list[Fraction]]:
    """``P`` and ``Q`` of every node at the state ``(E, delta)``, with an error bound.

    ``P_i = G_ii E_i^2 + sum_{j != i} E_i E_j (G_ij cos delta_ij + B_ij sin delta_ij)``,
    ``Q_i = -B_ii E_i^2 + sum_{j != i} E_i E_j (G_ij sin delta_ij - B_ij cos delta_ij)``, with the
    rational cosines of :func:`pair_rotation`; ``|P_i - P_i(true)|`` and ``|Q_i - Q_i(true)|`` are
    at most ``r_i = sum_j |E_i E_j| (|G_ij| + |B_ij|) e_ij``.

    Returns
    -------
    (P, Q, r)
        Lists of exact rationals (pu).
    """
    n = len(E)
    rot = node_rotations(delta)
    P, Q, R = [], [], []
    for i in range(n):
        p = G[i][i] * E[i] * E[i]
        q = -B[i][i] * E[i] * E[i]
        r = Fraction(0)
        for j in range(n):
            if j == i or (G[i][j] == 0 and B[i][j] == 0):
                continue
            c, s, e = pair_rotation(rot, i, j)
            ee = E[i] * E[j]
            p += ee * (G[i][j] * c + B[i][j] * s)
            q += ee * (G[i][j] * s - B[i][j] * c)
            r += abs(ee) * (abs(G[i][j]) + abs(B[i][j])) * e
        P.append(p)
        Q.append(q)
        R.append(r)
    return P, Q, R


def lyapunov_value(P: Sequence[Sequence[Fraction]], x1: Fraction, x2: Fraction,
                   C_hat: Fraction, C: Fraction, dP_hat: Fraction, dP_m: Fraction,
                   dP_error: Fraction) -> Fraction:
    """An upper bound of ``V_i = x^T P x / 2 + (C_hat - C)^2 / 2 + (dP_hat - dP_m)^2 / 2``.

    ``dP_m`` is known within ``dP_error`` (the reference power's enclosure), so the last term
    is bounded by ``(|dP_hat - dP_m| + dP_error)^2 / 2``; with ``dP_error = 0`` it is ``V_i``.
    """
    x = (x1, x2)
    quad = sum(x[r] * P[r][c] * x[c] for r in range(2) for c in range(2))
    return quad / 2 + (C_hat - C) ** 2 / 2 + (abs(dP_hat - dP_m) + dP_error) ** 2 / 2


def transient_bounds(P: Sequence[Sequence[Fraction]], k1: Fraction, k2: Fraction,
                     V_bound: Fraction, C_max: Fraction, dP_m_abs: Fraction
                     ) -> tuple[Fraction, Fraction, Fraction]:
    """``(x1_max, x2_max, pm_deviation_max)`` from ``V_i(t) <= V_bound`` (``P`` positive definite).

    ``x^T P x <= 2 V_b`` gives ``|x1| <= sqrt(2 V_b (P^-1)_11)``, ``|x2| <= sqrt(2 V_b (P^-1)_22)``
    and, with ``|psi| <= sqrt(2 V_b)`` (Cauchy-Schwarz on ``(x, psi)``),
    ``|k1 x1 + k2 x2 + psi| <= sqrt(2 V_b (k^T P^-1 k + 1))``; the demand
    ``P_m - P_m^d = k1 x1 + k2 x2 + C_hat g + dP_hat`` adds at most ``C_max + |dP_m|``.
    Square roots are rounded up.
    """
    Pinv = inverse_2x2(P)
    k = (k1, k2)
    kPk = sum(k[r] * Pinv[r][c] * k[c] for r in range(2) for c in range(2))
    x1_max = sqrt_up(2 * V_bound * Pinv[0][0])
    x2_max = sqrt_up(2 * V_bound * Pinv[1][1])
    demand = sqrt_up(2 * V_bound * (kPk + 1)) + C_max + dP_m_abs
    return x1_max, x2_max, demand


def generalised_min_eigenvalue(Q: Sequence[Sequence[Fraction]],
                               P: Sequence[Sequence[Fraction]]) -> float:
    """Smallest ``mu`` with ``det(Q - mu P) = 0`` (2 x 2 symmetric, ``P`` positive definite).

    Floating point (a consistency check of a recorded rate, never a decision): the quadratic
    ``det(P) mu^2 - q mu + det(Q) = 0`` with ``q = Q11 P22 + Q22 P11 - 2 Q12 P12``.
    """
    det_p = P[0][0] * P[1][1] - P[0][1] ** 2
    det_q = Q[0][0] * Q[1][1] - Q[0][1] ** 2
    q = Q[0][0] * P[1][1] + Q[1][1] * P[0][0] - 2 * Q[0][1] * P[0][1]
    disc = float(q * q - 4 * det_p * det_q)
    root = math.sqrt(max(disc, 0.0))
    qf = float(q)
    if qf > 0:
        return 2 * float(det_q) / (qf + root)
    return (qf - root) / (2 * float(det_p))


def paper_rate(k1: Fraction, k2: Fraction, M: Fraction, D: Fraction,
               P: Sequence[Sequence[Fraction]]) -> float:
    """The paper's ``lambda_1 = lambda_min(Q) / lambda_max(P)`` (eqn 20, ``d = 0``), 1/s, float."""
    q_min = min(float(k1), float(k2 * M / D))
    mean = float(P[0][0] + P[1][1]) / 2
    half = math.sqrt((float(P[0][0] - P[1][1]) / 2) ** 2 + float(P[0][1]) ** 2)
    return q_min / (mean + half)
