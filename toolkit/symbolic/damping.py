"""The exact gain condition of Theorem 1 under an unknown damping deviation (eqns 27-29).

With plant damping ``D_i + d_i`` while the control and ``P_i`` use the nominal ``D_i``, the
derivative of the same Lyapunov function is bounded by ``-x^T Q'_i x`` (plus the
``eps``-term of the smoothed control) with

.. math::

    Q'_i = \\begin{bmatrix} k_{1i} & d_i \\\\ 0 & (k_{2i} + d_i) M_i / D_i \\end{bmatrix}.

``x^T Q'_i x > 0`` for all ``x != 0`` exactly when its symmetric part is positive definite:

.. math::

    k_{1i} > 0 \\quad\\text{and}\\quad 4 M_i k_{1i} (k_{2i} + d_i) - D_i d_i^2 > 0

(the second implies ``k_2i + d_i > 0``). The condition is a concave quadratic in ``d_i``, so it
holds for every ``d_i`` in an interval exactly when it holds at both end points. The proof is
``proofs/unknown_damping.py``.

Units: ``k1`` in pu/rad, ``k2``, ``d``, ``D`` in pu s/rad, ``M`` in pu s^2/rad.
"""

from __future__ import annotations

from fractions import Fraction

import sympy as sp

from toolkit.errors import InputError

__all__ = [
    "damping_margin",
    "damping_condition",
    "damping_condition_interval",
    "min_k2",
    "damping_condition_expr",
]

Number = int | float | Fraction


def damping_margin(k1: Number, k2: Number, d: Number, M: Number, D: Number) -> Number:
    """``4 M k1 (k2 + d) - D d^2``: ``4 D`` times the determinant of the symmetric part of
    ``Q'``. Exact for int and Fraction input."""
    return 4 * M * k1 * (k2 + d) - D * d * d


def _check_md(M: Number, D: Number) -> None:
    if not (M > 0 and D > 0):
        raise InputError("M and D must be positive.")


def damping_condition(k1: Number, k2: Number, d: Number, M: Number, D: Number) -> bool:
    """True when ``x^T Q'_i x > 0`` for every ``x != 0`` (exact for int/Fraction input).

    Parameters
    ----------
    k1, k2 : number
        Gains (pu/rad, pu s/rad).
    d : number
        Damping deviation ``d_i`` (pu s/rad): plant damping is ``D + d``.
    M, D : number
        Inertia (pu s^2/rad) and nominal damping (pu s/rad), positive.

    Examples
    --------
    >>> damping_condition(1, 2, 1, 1, 1)
    True
    >>> damping_condition(Fraction(1, 100), 2, 1, 1, 1)  # k1 > 0, k2 > |d| is not enough
    False
    """
    _check_md(M, D)
    return bool(k1 > 0 and k2 + d > 0 and damping_margin(k1, k2, d, M, D) > 0)


def damping_condition_interval(k1: Number, k2: Number, d_lo: Number, d_hi: Number,
                               M: Number, D: Number) -> bool:
    """True when :func:`damping_condition` holds for every ``d`` in ``[d_lo, d_hi]``.

    By concavity of the margin in ``d`` it suffices to check both end points.
    """
    if d_lo > d_hi:
        raise InputError("d_lo must not exceed d_hi.")
    return damping_condition(k1, k2, d_lo, M, D) and damping_condition(k1, k2, d_hi, M, D)


def min_k2(k1: Number, d: Number, M: Number, D: Number) -> Number:
    """Infimum of admissible ``k2`` for given ``k1 > 0`` and ``d``: ``D d^2 / (4 M k1) - d``.

    The condition holds exactly for ``k2`` strictly greater than this value.
    """
    _check_md(M, D)
    if not k1 > 0:
        raise InputError("k1 must be positive.")
    return D * d * d / (4 * M * k1) - d


def damping_condition_expr(k1: sp.Expr, k2: sp.Expr, d: sp.Expr, M: sp.Expr,
                           D: sp.Expr) -> sp.Boolean:
    """The exact condition as a sympy boolean (for building gain regions symbolically)."""
    return sp.And(k1 > 0, k2 + d > 0, 4 * M * k1 * (k2 + d) - D * d**2 > 0)
