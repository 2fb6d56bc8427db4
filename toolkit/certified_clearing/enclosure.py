"""A rigorous enclosure of the fault-on trajectory: a box of angles and speeds, no simulation.

During the fault each dynamic machine obeys ``M_i dω_i/dt = P_mi(t) - P_ei^f(δ) - D_i ω_i``,
``dδ_i/dt = ω_i`` from the pre-fault equilibrium ``(δ^0, 0)``, with ``P_ei^f`` the fault-on
reduced network's electrical power and ``P_mi(t)`` anything in ``[pm_lo_i, pm_hi_i]`` (the
limits of a controller, or ``P_m^d`` itself without control). For a box
``B(a) = {|δ_i - δ_i^0| <= a_i}`` let ``A_i(a) = max(pm_hi_i - min_B P_ei^f,
max_B P_ei^f - pm_lo_i)``. Then:

*If ``A_i(a) τ² / (2 M_i) <= a_i`` for every i, the trajectory stays in ``B(a)`` on [0, τ]*, and
``|ω_i(t)| <= A_i(a) t / M_i``, ``|δ_i(t) - δ_i^0| <= A_i(a) t² / (2 M_i)``. Proof: while in
the box ``|M_i dω_i/dt + D_i ω_i| <= A_i``, so with ``D_i >= 0`` and ``ω_i(0) = 0``,
``|ω_i(t)| <= A_i t / M_i`` and ``|δ_i - δ_i^0| <= A_i t² / (2 M_i)``; at a first exit time
``t* < τ`` this is ``< A_i τ² / (2 M_i) <= a_i``: no exit.

``A`` is monotone in ``a``, so starting from the global ``a^0`` (``A`` over all angles, a
valid box) the iterates ``a^{k+1} = A(a^k) τ² / (2 M)`` decrease and each is valid
(``A(a^{k+1}) <= A(a^k)``). ``min_B``/``max_B P_ei^f`` are enclosed termwise: each pair term
``E_i E_j (G_ij cos δ_ij + B_ij sin δ_ij) = E_i E_j |Y_ij| sin(δ_ij + φ_ij)`` over the interval
of ``δ_ij``, with the exact range of the sine over an interval
(:func:`~toolkit.certified_clearing.energy.sin_range`). Floating-point evaluation is
made outward by a relative margin of 1e-9 on every bound (the computations are a few
hundred flops per entry; their rounding is far below that).

Cost: O(N²) per iteration (the pair terms), at most ``iterations`` iterations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.certified_clearing.energy import sin_range
from toolkit.errors import InputError

__all__ = ["FaultOnEnclosure", "TubeStep", "TubeSystem", "advance", "fault_on_enclosure",
           "largest_certified"]

#: relative outward margin on every floating-point bound
MARGIN = 1e-9


@dataclass(frozen=True)
class FaultOnEnclosure:
    """The box enclosing the fault-on trajectory at every t in [0, duration].

    Attributes
    ----------
    duration : float
        Fault duration τ, s.
    angle : numpy.ndarray
        ``a_i``: ``|δ_i(t) - δ_i^0| <= a_i`` (rad), one per dynamic machine.
    speed : numpy.ndarray
        ``b_i = A_i τ / M_i``: ``|ω_i(t)| <= b_i`` (rad/s).
    acceleration_power : numpy.ndarray
        ``A_i``, the bound of ``|P_mi - P_ei^f|`` on the box (pu).
    iterations : int
        Refinements made.
    """

    duration: float
    angle: np.ndarray
    speed: np.ndarray
    acceleration_power: np.ndarray
    iterations: int


def _power_range(G: np.ndarray, B: np.ndarray, E: np.ndarray, center: np.ndarray,
                 half: np.ndarray, fixed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Enclosure of ``P_ei(δ)`` over the box ``|δ - center| <= half`` (all nodes)."""
    n = len(E)
    magnitude = np.hypot(G, B) * np.outer(E, E)
    phase = np.arctan2(G, B)  # G cos x + B sin x = |Y| sin(x + phase)
    mid = center[:, None] - center[None, :] + phase
    width = half[:, None] + half[None, :]
    low, high = sin_range(mid - width, mid + width)
    off = ~np.eye(n, dtype=bool)
    base = E**2 * np.diag(G)
    p_lo = base + np.sum(np.where(off, magnitude * low, 0.0), axis=1)
    p_hi = base + np.sum(np.where(off, magnitude * high, 0.0), axis=1)
    scale = np.sum(np.where(off, magnitude, 0.0), axis=1) + np.abs(base)
    return p_lo - MARGIN * scale, p_hi + MARGIN * scale


def fault_on_enclosure(G: np.ndarray, B: np.ndarray, E: np.ndarray, M: np.ndarray,
                       delta0: np.ndarray, pm_lo: np.ndarray, pm_hi: np.ndarray,
                       duration: float, dynamic: np.ndarray | None = None,
                       iterations: int = 40) -> FaultOnEnclosure:
    """The enclosure of the fault-on trajectory over ``[0, duration]`` (module docstring).

    Parameters
    ----------
    G, B : numpy.ndarray
        Fault-on reduced network, pu (all nodes, case order).
    E : numpy.ndarray
        EMF magnitudes, pu.
    M : numpy.ndarray
        Inertia constants, pu s²/rad (entries of fixed nodes unused).
    delta0 : numpy.ndarray
        Angles at the fault instant (the pre-fault equilibrium), rad.
    pm_lo, pm_hi : numpy.ndarray
        Range of the mechanical power during the fault, pu.
    duration : float
        Fault duration, s (>= 0).
    dynamic : numpy.ndarray of bool, optional
        Which nodes move (fixed nodes keep their angle); all by default.
    iterations : int
        Largest number of refinements.

    Returns
    -------
    FaultOnEnclosure
        Angle and speed bounds of the dynamic nodes.
    """
    if not (np.isfinite(duration) and duration >= 0):
        raise InputError(f"the fault duration must be a number of seconds >= 0 (got {duration})")
    n = len(E)
    dynamic = np.ones(n, dtype=bool) if dynamic is None else np.asarray(dynamic, dtype=bool)
    if G.shape != (n, n) or B.shape != (n, n) or len(delta0) != n or len(M) != n:
        raise InputError("the network, EMFs, inertias and angles must have one entry per node")
    Md = np.asarray(M, dtype=float)[dynamic]
    pm_lo, pm_hi = np.asarray(pm_lo, dtype=float), np.asarray(pm_hi, dtype=float)
    factor = duration**2 / (2 * Md)
    half = np.full(n, np.inf)
    half[~dynamic] = 0.0
    count = 0
    A = np.zeros(int(dynamic.sum()))
    while count <= iterations:
        count += 1
        bounded = np.where(np.isfinite(half), half, 4 * np.pi)  # 4 pi: every sine range is full
        p_lo, p_hi = _power_range(G, B, E, np.asarray(delta0, dtype=float), bounded, ~dynamic)
        A_new = np.maximum(pm_hi - p_lo[dynamic], p_hi[dynamic] - pm_lo) * (1 + MARGIN)
        A_new = np.maximum(A_new, 0.0)
        new = A_new * factor * (1 + MARGIN)
        current = half[dynamic]
        if np.all(np.isfinite(current)) and np.all(new >= current * (1 - 1e-12)):
            break
        A = A_new if not np.all(np.isfinite(current)) else np.minimum(A, A_new)
        half = half.copy()
        half[dynamic] = np.minimum(current, new) if np.all(np.isfinite(current)) else new
    angle = half[dynamic]
    speed = A * duration / Md * (1 + MARGIN)
    return FaultOnEnclosure(float(duration), angle, speed, A, count)


@dataclass(frozen=True)
class TubeStep:
    """The enclosure at one step end ``t`` of the fault-on tube (dynamic machines).

    Attributes
    ----------
    t : float
        Time since the fault, s.
    delta_lo, delta_hi : numpy.ndarray
        ``δ_i(t)`` in ``[delta_lo_i, delta_hi_i]``, rad.
    omega_lo, omega_hi : numpy.ndarray
        ``ω_i(t)`` in ``[omega_lo_i, omega_hi_i]``, rad/s.
    sliding : numpy.ndarray
        A bound of ``∫_0^t |s_i| dt`` with ``s_i = (δ_i^0 - δ_i) - (M_i/D_i) ω_i``, rad s.
    """

    t: float
    delta_lo: np.ndarray
    delta_hi: np.ndarray
    omega_lo: np.ndarray
    omega_hi: np.ndarray
    sliding: np.ndarray


def _acceleration(G, B, E, M, D, delta_lo, delta_hi, omega_lo, omega_hi, pm_lo, pm_hi,  # noqa: ANN001, ANN202, PLR0913
                  dynamic, fixed_angle):
    """Interval of ``(P_m - P_e^f(δ) - D ω) / M`` over a box (dynamic machines)."""
    n = len(E)
    center, half = fixed_angle.copy(), np.zeros(n)
    center[dynamic] = (delta_lo + delta_hi) / 2
    half[dynamic] = (delta_hi - delta_lo) / 2 * (1 + MARGIN)
    p_lo, p_hi = _power_range(G, B, E, center, half, ~dynamic)
    p_lo, p_hi = p_lo[dynamic], p_hi[dynamic]
    # -D omega over [omega_lo, omega_hi] is [-D omega_hi, -D omega_lo] (D >= 0)
    lo = (pm_lo - p_hi - D * omega_hi) / M
    hi = (pm_hi - p_lo - D * omega_lo) / M
    scale = (np.abs(pm_lo) + np.abs(pm_hi) + np.abs(p_lo) + np.abs(p_hi)) / M
    return lo - MARGIN * scale, hi + MARGIN * scale


@dataclass(frozen=True)
class TubeSystem:
    """What a step of the tube needs: the fault-on network and the machines' ranges.

    ``G``, ``B``, ``E``, ``delta0`` cover every node (case order); ``M``, ``D`` (pu s/rad,
    >= 0), ``pm_lo``, ``pm_hi`` (pu) and ``tau_md`` (M/D, s) the dynamic machines.
    """

    G: np.ndarray
    B: np.ndarray
    E: np.ndarray
    delta0: np.ndarray
    dynamic: np.ndarray
    M: np.ndarray
    D: np.ndarray
    pm_lo: np.ndarray
    pm_hi: np.ndarray
    tau_md: np.ndarray

    def acceleration(self, dl, dh, wl, wh):  # noqa: ANN001, ANN201
        """Interval of ``(P_m - P_e^f(δ) - D ω) / M`` over a box."""
        return _acceleration(self.G, self.B, self.E, self.M, self.D, dl, dh, wl, wh,
                             self.pm_lo, self.pm_hi, self.dynamic, self.delta0)

    def start(self) -> TubeStep:
        """The pre-fault equilibrium at the fault instant."""
        d0 = self.delta0[self.dynamic]
        zero = np.zeros(d0.size)
        return TubeStep(0.0, d0.copy(), d0.copy(), zero, zero.copy(), zero.copy())


def _a_priori(system: TubeSystem, x: TubeStep, h: float):  # noqa: ANN202
    """An a priori box of one step of length ``h`` from ``x``, or None (module docstring of
    :func:`advance`)."""
    acc_lo, acc_hi = system.acceleration(x.delta_lo, x.delta_hi, x.omega_lo, x.omega_hi)
    bwl = x.omega_lo + 1.5 * h * np.minimum(acc_lo, 0) - 1e-12
    bwh = x.omega_hi + 1.5 * h * np.maximum(acc_hi, 0) + 1e-12
    bdl = x.delta_lo + 1.5 * h * np.minimum(bwl, 0) - 1e-12
    bdh = x.delta_hi + 1.5 * h * np.maximum(bwh, 0) + 1e-12
    for _ in range(8):
        a_lo, a_hi = system.acceleration(bdl, bdh, bwl, bwh)
        nwl = x.omega_lo + h * np.minimum(a_lo, 0)
        nwh = x.omega_hi + h * np.maximum(a_hi, 0)
        ndl = x.delta_lo + h * np.minimum(nwl, 0)
        ndh = x.delta_hi + h * np.maximum(nwh, 0)
        if np.all(nwl > bwl) and np.all(nwh < bwh) and np.all(ndl > bdl) and np.all(ndh < bdh):
            return bdl, bdh, bwl, bwh, a_lo, a_hi
        ww, wd = bwh - bwl, bdh - bdl
        bwl, bwh = np.minimum(bwl, nwl) - ww / 2, np.maximum(bwh, nwh) + ww / 2
        bdl, bdh = np.minimum(bdl, ndl) - wd / 2, np.maximum(bdh, ndh) + wd / 2
    return None


def advance(system: TubeSystem, x: TubeStep, h: float) -> TubeStep:
    """The enclosure ``h`` seconds after ``x`` (validated; sub-steps if ``h`` is too long).

    On a step ``[t, t + h]`` from the box ``X``, an *a priori* box ``B`` with
    ``X.ω + [0, h] acc(B) ⊂ B.ω`` and ``X.δ + [0, h] B.ω ⊂ B.δ`` (strict, checked; ``B``
    inflated until it holds, ``h`` halved if it never does) contains the trajectory on the
    whole step: at a first exit time the state would lie in the image, inside ``B``. Then
    ``ω(t + h) ∈ X.ω + h acc(B)`` and ``δ(t + h) ∈ X.δ + h X.ω + h²/2 acc(B)`` (Taylor with the
    integral remainder, whose kernel is nonnegative), ``acc(B)`` enclosing
    ``(P_m - P_e^f(δ) - D ω)/M`` on ``B`` for every ``P_m`` in ``[pm_lo, pm_hi]``; ``∫|s|``
    gains at most ``h max_B |s|``. Cost: O(N²) per inflation.
    """
    remaining, current = float(h), x
    while remaining > 0:
        step = remaining
        for _ in range(40):
            box = _a_priori(system, current, step)
            if box is not None:
                break
            step /= 2
        else:
            raise InputError("the fault-on enclosure could not be validated")
        bdl, bdh, bwl, bwh, a_lo, a_hi = box
        d0 = system.delta0[system.dynamic]
        x1_abs = np.maximum(np.abs(d0 - bdl), np.abs(d0 - bdh))
        w_abs = np.maximum(np.abs(bwl), np.abs(bwh))
        sliding = (current.sliding + step * (x1_abs + system.tau_md * w_abs)) * (1 + MARGIN)
        dl = current.delta_lo + step * current.omega_lo + step * step / 2 * a_lo
        dh = current.delta_hi + step * current.omega_hi + step * step / 2 * a_hi
        wl = current.omega_lo + step * a_lo
        wh = current.omega_hi + step * a_hi
        current = TubeStep(current.t + step, dl - MARGIN * np.abs(dl) - 1e-15,
                           dh + MARGIN * np.abs(dh) + 1e-15, wl - MARGIN * np.abs(wl) - 1e-15,
                           wh + MARGIN * np.abs(wh) + 1e-15, sliding)
        remaining -= step
        if remaining < 1e-15:
            break
    return current


def largest_certified(system: TubeSystem, accept, max_duration: float,  # noqa: ANN001
                      step: float = 1e-3, tol: float = 1e-6) -> tuple[float, TubeStep]:
    """The largest fault duration ``τ <= max_duration`` (to ``tol``) whose enclosure at ``τ``
    ``accept`` takes, every shorter step end accepted too; and the first rejected box.

    Steps of ``step`` to the first rejected step end, then a bisection of that step from the
    last accepted box. Returns ``(0, start)`` when the fault instant itself is rejected.
    """
    current = system.start()
    if not accept(current):
        return 0.0, current
    while current.t < max_duration - 1e-12:
        h = min(step, max_duration - current.t)
        nxt = advance(system, current, h)
        if not accept(nxt):
            lo, hi, rejected = 0.0, h, nxt
            while hi - lo > tol:
                mid = (lo + hi) / 2
                trial = advance(system, current, mid)
                if accept(trial):
                    lo = mid
                else:
                    hi, rejected = mid, trial
            return current.t + lo, rejected
        current = nxt
    return float(max_duration), current
