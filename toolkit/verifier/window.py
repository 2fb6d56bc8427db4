"""The window bound: the regional supremum of ``|P_ei^r - P_ei|`` by a 1-D partition (trusted base).

Standard library only.

**The statement.** The region ``|delta_jk - delta_jk^r| <= Theta`` for *every* pair says that the
deviations ``d_k = delta_k - delta_k^r`` (0 for a fixed node) all lie in one window of width
Theta. Write the window as ``[d_i + t, d_i + t + Theta]`` with ``t`` in ``[-Theta, 0]`` (node
``i`` is in it). Every term of

``P_ei = G_ii E_i^2 + sum_{j != i} E_i E_j h_j(psi_j)``, ``h_j = a_ij cos psi + b_ij sin psi``,
``psi_j = d_i - d_j``, ``a_ij = G_ij cos delta_ij^r + B_ij sin delta_ij^r``,
``b_ij = B_ij cos delta_ij^r - G_ij sin delta_ij^r``

depends on its own ``(E_j, psi_j)``, and for a fixed window ``psi_j`` ranges over
``[-t - Theta, -t]`` independently of the others. Hence, exactly,

``sup P_ei = max_t max_{E_i} (G_ii E_i^2 + E_i sum_j max_{E_j, psi_j} E_j h_j(psi_j))``

(with several fixed nodes their ``psi`` are tied together and this is an upper bound). On an
interval ``[t_a, t_b]`` of a partition of ``[-Theta, 0]`` each ``psi_j`` lies in
``[-t_b - Theta, -t_a]``, of width below pi (checked), where ``h = R cos(psi - psi*)`` has an
interior maximum only if its derivative ``b cos - a sin`` is positive at the left end and
negative at the right end (else the maximum is at an end; ``R = sqrt(a^2 + b^2)``). Then
``E_j h_j`` is largest at ``E_jmax`` or ``E_jmin`` by the sign of ``h``'s bound, and the
quadratic in ``E_i`` is maximised exactly. The bound is the largest interval bound; the minimum
likewise. As the partition is refined the bound tends to the supremum.

**The arithmetic.** Exact integers with every rounding counted, outward:

- data ``G, B`` rounded to the 2^-96 grid (error 1 unit; which nodes are coupled is decided on
  the exact values, so a coupling that rounds to 0 still enters with its error bound), EMFs
  to it upward or downward as the bound needs; cosines and sines from
  :func:`toolkit.verifier.exact.cos_sin` on the 2^-64 grid (error 2 units); Theta enclosed
  with pi;
- ``cos delta_ij^r`` as ``c_i c_j + s_i s_j`` (2^-128 grid): each product is off by at most
  ``2 |C_i| + 2 W`` units (``W = 2^64``; ``|c_j - cos| <= 2/W``, ``|cos| <= 1``), so the sum by
  ``2 (|C_i| + |S_i|) + 4 W <= 2 (sqrt(2) W + 4) + 4 W < 8 W + 16`` (``|C| + |S| <= sqrt(2) W +
  4``), likewise the sine;
- ``a, b`` (2^-224 grid): error at most ``(|G| + |B|) e_rot + 2 (2 W^2 + e_rot)`` units;
- ``h`` and its derivative at an end (2^-288 grid): error at most
  ``2 (|a| + |b|) + e_ab (2 W + 8)`` units; ``R`` rounded up plus ``2 e_ab``;
- the sum over ``j`` is exact; the quadratic in ``E_i`` is evaluated in exact rationals.

Cost: O(K N) integer operations on integers of about 400 bits per machine (K intervals, N nodes);
O(N^2) roundings for the coefficients of all machines.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

from toolkit.verifier.exact import PI_HIGH, PI_LOW, TRIG_BITS, cos_sin
from toolkit.verifier.formulas import quadratic_extremum

__all__ = ["WindowData", "window_data", "window_bounds"]

DATA_BITS = 96
W = 1 << TRIG_BITS
#: error of a rotation c_i c_j + s_i s_j, units of 2^-(2 TRIG_BITS)
E_ROT = 8 * W + 16
SCALE_AB = DATA_BITS + 2 * TRIG_BITS  # a, b on the 2^-224 grid
SCALE_H = SCALE_AB + TRIG_BITS  # h on the 2^-288 grid
SCALE_S = SCALE_H + DATA_BITS  # E_j h on the 2^-384 grid


def _round(value: Fraction, bits: int) -> int:
    """Nearest integer to ``value 2^bits``."""
    return round(value * (1 << bits)) if not isinstance(value, int) else value << bits


def _floor(value: Fraction, bits: int) -> int:
    return math.floor(value * (1 << bits))


def _ceil(value: Fraction, bits: int) -> int:
    return math.ceil(value * (1 << bits))


@dataclass(frozen=True)
class WindowData:
    """A network's data on the integer grids of this module, shared by all its machines."""

    G: list[list[int]]
    B: list[list[int]]
    coupled: list[list[int]]
    rotations: list[tuple[int, int]]
    E_lo_down: list[int]
    E_hi_up: list[int]
    G_exact: list[Fraction]
    E_min: list[Fraction]
    E_max: list[Fraction]


def window_data(G: Sequence[Sequence[Fraction]], B: Sequence[Sequence[Fraction]],
                delta_ref: Sequence[Fraction], E_min: Sequence[Fraction],
                E_max: Sequence[Fraction]) -> WindowData:
    """Round a network's data onto the grids (O(N^2) roundings)."""
    n = len(G)
    rotations = []
    for d in delta_ref:
        c, s, _ = cos_sin(d)
        rotations.append((int(c * W), int(s * W)))
    return WindowData(
        G=[[_round(G[i][j], DATA_BITS) for j in range(n)] for i in range(n)],
        B=[[_round(B[i][j], DATA_BITS) for j in range(n)] for i in range(n)],
        # decided on the exact values: a coupling that rounds to 0 on the grid is still a term
        # (its a, b are 0 and its error bound covers it)
        coupled=[[j for j in range(n) if j != i and (G[i][j] != 0 or B[i][j] != 0)]
                 for i in range(n)],
        rotations=rotations,
        E_lo_down=[_floor(e, DATA_BITS) for e in E_min],
        E_hi_up=[_ceil(e, DATA_BITS) for e in E_max],
        G_exact=[G[i][i] for i in range(n)],
        E_min=list(E_min), E_max=list(E_max),
    )


def _terms(data: WindowData, i: int) -> list[tuple[int, int, int, int, int, int]]:
    """``(a, b, e_ab, R_up, E_lo_down, E_hi_up)`` of every node coupled to ``i`` (integers)."""
    Ci, Si = data.rotations[i]
    out = []
    for j in data.coupled[i]:
        g, b_ = data.G[i][j], data.B[i][j]
        Cj, Sj = data.rotations[j]
        cos_ij = Ci * Cj + Si * Sj  # cos(delta_i^r - delta_j^r), 2^-128 grid
        sin_ij = Si * Cj - Ci * Sj
        a = g * cos_ij + b_ * sin_ij
        b = b_ * cos_ij - g * sin_ij
        e_ab = (abs(g) + abs(b_)) * E_ROT + 2 * (2 * W * W + E_ROT)
        R = math.isqrt(a * a + b * b) + 1 + 2 * e_ab
        out.append((a, b, e_ab, R, data.E_lo_down[j], data.E_hi_up[j]))
    return out


#: the interval bounds are rounded outward to this grid (2^-RESULT_BITS pu)
RESULT_BITS = 64


def window_bounds(data: WindowData, i: int, theta_deg: Fraction,
                  breakpoints: Sequence[Fraction]
                  ) -> tuple[bool, list[Fraction], list[Fraction], str]:
    """Rigorous bounds of ``P_ei`` on every interval: ``(ok, uppers, lowers, reason)``.

    ``uppers[k]`` bounds ``P_ei`` from above and ``lowers[k]`` from below over the states whose
    window position lies in interval ``k`` (pu, rounded outward to the 2^-64 grid), so
    ``max P_ei <= max(uppers)`` and ``min P_ei >= min(lowers)``.

    Parameters
    ----------
    data : WindowData
        The network on the grids (:func:`window_data`).
    i : int
        The machine's node.
    theta_deg : Fraction
        Theta in degrees, ``0 < Theta < 180``.
    breakpoints : sequence of Fraction
        The interior points ``t_1 < ... < t_{K-1}`` of the partition of ``[-Theta, 0]`` (rad);
        the ends are ``-Theta`` (enclosed: ``-Theta_hi``) and 0. Each interval must be shorter
        than ``pi - Theta``.
    """
    if not 0 < theta_deg < 180:
        return False, [], [], "Theta must be in (0, 180) degrees"
    theta_hi = theta_deg * PI_HIGH / 180
    points = [-theta_hi, *breakpoints, Fraction(0)]
    pairs = list(zip(points, points[1:], strict=False))
    if any(b <= a for a, b in pairs):
        return False, [], [], "the partition is not increasing within (-Theta, 0)"
    if any(theta_hi + (b - a) >= PI_LOW for a, b in pairs):
        return False, [], [], "an interval is not shorter than pi - Theta"
    terms = _terms(data, i)
    trig: dict[Fraction, tuple[int, int]] = {}
    for p in points:  # psi ends: -t_b - Theta_hi and -t_a
        for value in (-p - theta_hi, -p):
            if value not in trig:
                c, s, _ = cos_sin(value)
                trig[value] = (int(c * W), int(s * W))
    uppers: list[Fraction] = []
    lowers: list[Fraction] = []
    g_ii, e_lo, e_hi = data.G_exact[i], data.E_min[i], data.E_max[i]
    for t_a, t_b in pairs:
        Cl, Sl = trig[-t_b - theta_hi]
        Ch, Sh = trig[-t_a]
        trig_err = 2 * W + 8
        s_up = s_low = 0
        for a, b, e_ab, R, E_lo, E_hi in terms:
            err = 2 * (abs(a) + abs(b)) + e_ab * trig_err
            h_l, h_h = a * Cl + b * Sl, a * Ch + b * Sh
            g_l, g_h = b * Cl - a * Sl, b * Ch - a * Sh
            R_h = R * W  # on the h grid
            if g_l + err <= 0 or g_h - err >= 0:
                h_max = max(h_l, h_h) + err
            else:
                h_max = R_h
            if g_l - err >= 0 or g_h + err <= 0:
                h_min = min(h_l, h_h) - err
            else:
                h_min = -R_h
            s_up += (E_hi if h_max >= 0 else E_lo) * h_max
            s_low += (E_hi if h_min <= 0 else E_lo) * h_min
        u = quadratic_extremum(g_ii, Fraction(s_up, 1 << SCALE_S), e_lo, e_hi, maximise=True)
        v = quadratic_extremum(g_ii, Fraction(s_low, 1 << SCALE_S), e_lo, e_hi,
                               maximise=False)
        uppers.append(Fraction(_ceil(u, RESULT_BITS), 1 << RESULT_BITS))
        lowers.append(Fraction(_floor(v, RESULT_BITS), 1 << RESULT_BITS))
    return True, uppers, lowers, ""
