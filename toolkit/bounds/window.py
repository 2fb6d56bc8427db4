"""Regional bounds that scale: the window bound, refined until it meets a feasible state.

For the region ``|delta_jk - delta_jk^r| <= Theta`` (every pair) every term of ``P_ei`` depends on
its own node's angle and EMF only once the window holding all angle deviations is fixed, so the
regional supremum of ``P_ei`` is a one-dimensional problem in the window's position ``t``
(:mod:`toolkit.verifier.window` states and proves it). This module solves it in floating point:
for a partition of ``[-Theta, 0]`` it bounds ``P_ei`` on each interval (vectorised over the
machine's terms and the intervals), builds a feasible state at the best interval (the window,
every angle at its term's extremum, every EMF at its end), and bisects the intervals whose bound
is not within the tolerance of the feasible value, until the gap closes. The final partition is
then verified exactly by the trusted base (:func:`toolkit.verifier.window.window_bounds`), whose
rational bound is the one reported; the feasible state gives the lower bound and the gap.

Unlike the SDP relaxation (:mod:`toolkit.bounds.regional`), the window bound is exact in the
limit for any EMF band, and it costs O(K N) per machine (K intervals, typically 4 to 64) instead
of an SDP of size 2N: O(K N^2) for all machines.

Units: pu, rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from toolkit.bounds.problem import BoundProblem, check_theta
from toolkit.network.electrical_power import electrical_power_of

__all__ = ["WindowResult", "window_bound", "window_bounds", "WINDOW_TOL"]

#: relative tolerance of the gap between the bound and the feasible value (of max(1, |P|))
WINDOW_TOL = 1e-7
#: most bisection rounds
MAX_ROUNDS = 40
#: the breakpoints are dyadic rationals on this grid (2^-BITS rad)
BITS = 48


@dataclass(frozen=True)
class WindowResult:
    """The window bounds of one machine.

    Attributes
    ----------
    index, bus : int
        Node index and bus.
    breakpoints : tuple of Fraction
        The interior points of the verified partition of ``[-Theta, 0]`` (rad).
    interval_upper, interval_lower : tuple of Fraction
        The verified bounds of ``P_ei`` on each interval (pu).
    upper, lower : Fraction or None
        Verified ``max P_ei <= upper`` and ``min P_ei >= lower`` (pu); None if not verified.
    upper_state, lower_state : (ndarray, ndarray)
        Feasible states (EMFs pu, absolute angles rad) reaching ``upper_value``, ``lower_value``.
    upper_value, lower_value : float
        ``P_ei`` at those states (pu).
    intervals : int
        Number of intervals of the partition.
    reason : str
        Why the bound could not be verified ("" when it was).
    """

    index: int
    bus: int
    breakpoints: tuple[Fraction, ...]
    interval_upper: tuple[Fraction, ...]
    interval_lower: tuple[Fraction, ...]
    upper: Fraction | None
    lower: Fraction | None
    upper_state: tuple[np.ndarray, np.ndarray]
    lower_state: tuple[np.ndarray, np.ndarray]
    upper_value: float
    lower_value: float
    intervals: int
    reason: str


def _coefficients(problem: BoundProblem, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(a, b, j)``: ``P_ei`` terms ``E_i E_j (a cos psi + b sin psi)`` for the coupled nodes."""
    G, B = problem.Y.real[i], problem.Y.imag[i]
    j = np.flatnonzero((np.arange(problem.n) != i) & ((G != 0) | (B != 0)))
    d = problem.delta_ref[i] - problem.delta_ref[j]
    c, s = np.cos(d), np.sin(d)
    return G[j] * c + B[j] * s, B[j] * c - G[j] * s, j


def _interval_bounds(a: np.ndarray, b: np.ndarray, e_lo: np.ndarray, e_hi: np.ndarray,
                     g_ii: float, E_i: tuple[float, float], points: np.ndarray,
                     theta: float) -> tuple[np.ndarray, np.ndarray]:
    """Float bounds of max and min ``P_ei`` on each interval of the partition ``points``."""
    lo_psi, hi_psi = -points[1:] - theta, -points[:-1]
    cl, sl, ch, sh = np.cos(lo_psi), np.sin(lo_psi), np.cos(hi_psi), np.sin(hi_psi)
    A, Bc = a[:, None], b[:, None]
    h_l, h_h = A * cl + Bc * sl, A * ch + Bc * sh
    g_l, g_h = Bc * cl - A * sl, Bc * ch - A * sh
    R = np.hypot(a, b)[:, None]
    h_max = np.where((g_l > 0) & (g_h < 0), R, np.maximum(h_l, h_h))
    h_min = np.where((g_l < 0) & (g_h > 0), -R, np.minimum(h_l, h_h))
    s_up = np.sum(np.where(h_max >= 0, e_hi[:, None], e_lo[:, None]) * h_max, axis=0)
    s_low = np.sum(np.where(h_min <= 0, e_hi[:, None], e_lo[:, None]) * h_min, axis=0)
    return _quadratic(g_ii, s_up, *E_i, True), _quadratic(g_ii, s_low, *E_i, False)


def _quadratic(a: float, b: np.ndarray, lo: float, hi: float, maximise: bool) -> np.ndarray:
    """Extremum of ``a e^2 + b e`` over ``[lo, hi]``, vectorised over ``b``."""
    values = [a * lo * lo + b * lo, a * hi * hi + b * hi]
    if a != 0:
        v = np.clip(-b / (2 * a), lo, hi)
        values.append(a * v * v + b * v)
    stack = np.vstack(values)
    return stack.max(axis=0) if maximise else stack.min(axis=0)


def _feasible(problem: BoundProblem, i: int, a: np.ndarray, b: np.ndarray, j: np.ndarray,
              t: float, theta: float, maximise: bool) -> tuple[np.ndarray, np.ndarray, float]:
    """A state in the region near the extremum for the window at ``t``, and its ``P_ei``."""
    phase = np.arctan2(b, a)  # h = R cos(psi - phase)
    target = phase if maximise else phase + math.pi
    lo, hi = -t - theta, -t
    # the point of [lo, hi] closest (on the circle) to the target
    centre = (lo + hi) / 2
    offset = (target - centre + math.pi) % (2 * math.pi) - math.pi
    psi = np.clip(centre + offset, lo, hi)
    h = a * np.cos(psi) + b * np.sin(psi)
    E = problem.E_ref.copy()
    want_high = (h >= 0) if maximise else (h <= 0)
    E[j] = np.where(want_high, problem.E_max[j], problem.E_min[j])
    d = np.zeros(problem.n)
    d[j] = -psi  # d_i = 0, d_j = d_i - psi_j
    fixed = np.flatnonzero(problem.fixed)
    if fixed.size:  # the gauge: a fixed node's deviation is 0
        d = d - d[fixed[0]]
        d[fixed] = 0.0
    s = float(np.sum(np.where(want_high, problem.E_max[j], problem.E_min[j]) * h))
    g = float(problem.Y.real[i, i])
    candidates = [problem.E_min[i], problem.E_max[i]]
    if g != 0 and problem.E_min[i] < -s / (2 * g) < problem.E_max[i]:
        candidates.append(-s / (2 * g))
    values = [g * e * e + s * e for e in candidates]
    E[i] = candidates[int(np.argmax(values) if maximise else np.argmin(values))]
    delta = problem.delta_ref + d
    return E, delta, electrical_power_of(i, problem.Y.real[i], problem.Y.imag[i], E, delta)


def _dyadic(value: float) -> Fraction:
    return Fraction(round(Fraction(value) * (1 << BITS)), 1 << BITS)


def _exact_data(problem: BoundProblem):  # noqa: ANN202 - toolkit.verifier.window.WindowData
    from toolkit.verifier.window import window_data

    exact = lambda a: [Fraction(float(v)) for v in a]  # noqa: E731
    return window_data([exact(row) for row in problem.Y.real],
                       [exact(row) for row in problem.Y.imag], exact(problem.delta_ref),
                       exact(problem.E_min), exact(problem.E_max))


def _refine(problem: BoundProblem, i: int, a: np.ndarray, b: np.ndarray, j: np.ndarray,
            lo: float, hi: float, theta: float, maximise: bool, start: tuple
            ) -> tuple[np.ndarray, np.ndarray, float]:
    """Improve a feasible state by a bounded 1-D search of the window position in [lo, hi]."""
    from scipy.optimize import minimize_scalar

    sign = -1.0 if maximise else 1.0
    result = minimize_scalar(
        lambda t: sign * _feasible(problem, i, a, b, j, float(t), theta, maximise)[2],
        bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
    candidate = _feasible(problem, i, a, b, j, float(result.x), theta, maximise)
    better = candidate[2] > start[2] if maximise else candidate[2] < start[2]
    return candidate if better else start


def window_bound(problem: BoundProblem, i: int, theta_deg: float,
                 exact=None) -> WindowResult:  # noqa: ANN001 - WindowData
    """The verified window bounds of node ``i`` for ``|delta_jk - delta_jk^r| <= theta_deg``.

    Parameters
    ----------
    problem : BoundProblem
        Network, EMF box and reference state (floats).
    i : int
        A controlled node.
    theta_deg : float
        Theta in degrees, ``0 < Theta < 180``.
    exact : toolkit.verifier.window.WindowData, optional
        The network's exact data for the trusted base's check
        (:func:`toolkit.verifier.window.window_data`); the floats' exact values when omitted.
    """
    from toolkit.verifier.window import window_bounds as verified_bounds

    theta = check_theta(theta_deg)  # rad
    a, b, j = _coefficients(problem, i)
    e_lo, e_hi = problem.E_min[j], problem.E_max[j]
    g_ii = float(problem.Y.real[i, i])
    E_i = (float(problem.E_min[i]), float(problem.E_max[i]))
    # intervals shorter than pi - Theta (the trusted base's condition), with a margin
    longest = 0.9 * (math.pi - theta)
    count = max(2, math.ceil(theta / longest))
    points = np.linspace(-theta * (1 + 1e-12), 0.0, count + 1)
    best_up = best_low = None
    for _ in range(MAX_ROUNDS):
        ub, lb = _interval_bounds(a, b, e_lo, e_hi, g_ii, E_i, points, theta)
        mids = (points[:-1] + points[1:]) / 2
        k_up, k_low = int(np.argmax(ub)), int(np.argmin(lb))
        up = _feasible(problem, i, a, b, j, float(mids[k_up]), theta, True)
        low = _feasible(problem, i, a, b, j, float(mids[k_low]), theta, False)
        if best_up is None or up[2] > best_up[2]:
            best_up = up
        if best_low is None or low[2] < best_low[2]:
            best_low = low
        scale = max(1.0, abs(best_up[2]), abs(best_low[2]))
        open_up = ub > best_up[2] + WINDOW_TOL * scale
        open_low = lb < best_low[2] - WINDOW_TOL * scale
        split = open_up | open_low
        if not split.any():
            break
        new = mids[split]
        points = np.sort(np.concatenate([points, new]))
    # polish the feasible states inside the intervals where the bounds are attained
    ub, lb = _interval_bounds(a, b, e_lo, e_hi, g_ii, E_i, points, theta)
    k_up, k_low = int(np.argmax(ub)), int(np.argmin(lb))
    best_up = _refine(problem, i, a, b, j, float(points[k_up]), float(points[k_up + 1]),
                      theta, True, best_up)
    best_low = _refine(problem, i, a, b, j, float(points[k_low]), float(points[k_low + 1]),
                       theta, False, best_low)
    data = exact if exact is not None else _exact_data(problem)
    interior = sorted({_dyadic(float(p)) for p in points[1:-1]})
    ok, uppers, lowers, reason = verified_bounds(data, i, Fraction(repr(float(theta_deg))),
                                                 interior)
    return WindowResult(
        index=i, bus=int(problem.buses[i]), breakpoints=tuple(interior),
        interval_upper=tuple(uppers), interval_lower=tuple(lowers),
        upper=max(uppers) if ok else None, lower=min(lowers) if ok else None,
        upper_state=(best_up[0], best_up[1]), lower_state=(best_low[0], best_low[1]),
        upper_value=best_up[2], lower_value=best_low[2], intervals=len(interior) + 1,
        reason=reason,
    )


def window_bounds(problem: BoundProblem, theta_deg: float,
                  exact=None) -> list[WindowResult]:  # noqa: ANN001 - WindowData
    """:func:`window_bound` of every controlled node (case order); O(K N^2) in all."""
    check_theta(theta_deg)
    data = exact if exact is not None else _exact_data(problem)
    return [window_bound(problem, int(i), theta_deg, data)
            for i in np.flatnonzero(~problem.fixed)]
