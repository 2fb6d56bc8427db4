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
of ``δ_ij``, with the exact range of the sine over an interval. Floating-point evaluation is
made outward by a relative margin of 1e-9 on every bound (the computations are a few
hundred flops per entry; their rounding is far below that).

Cost: O(N²) per iteration (the pair terms), at most ``iterations`` iterations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.errors import InputError

__all__ = ["FaultOnEnclosure", "fault_on_enclosure", "sine_range"]

#: relative outward margin on every floating-point bound
MARGIN = 1e-9


def sine_range(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The exact range ``[min, max]`` of ``sin`` over each interval ``[lo, hi]`` (elementwise)."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    s_lo, s_hi = np.sin(lo), np.sin(hi)
    low, high = np.minimum(s_lo, s_hi), np.maximum(s_lo, s_hi)
    # a maximum pi/2 + 2 k pi or a minimum -pi/2 + 2 k pi inside the interval
    k_max = np.ceil((lo - np.pi / 2) / (2 * np.pi))
    has_max = np.pi / 2 + 2 * np.pi * k_max <= hi
    k_min = np.ceil((lo + np.pi / 2) / (2 * np.pi))
    has_min = -np.pi / 2 + 2 * np.pi * k_min <= hi
    wide = hi - lo >= 2 * np.pi
    high = np.where(has_max | wide, 1.0, high)
    low = np.where(has_min | wide, -1.0, low)
    return low, high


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

    def sliding_integral(self, inertia: np.ndarray, tau_md: np.ndarray) -> np.ndarray:
        """A bound of ``∫_0^τ |s_i| dt`` with ``s_i = x1_i + (M_i/D_i) x2_i`` (rad s).

        ``|s| <= A t² / (2M) + (M/D) A t / M`` on the box, integrated over [0, τ]:
        ``A τ³ / (6M) + (M/D) A τ² / (2M)``. ``inertia`` is M and ``tau_md`` is M/D of the
        dynamic machines (s).
        """
        tau = self.duration
        per = self.acceleration_power / np.asarray(inertia, dtype=float)
        out = per * tau**3 / 6 + np.asarray(tau_md, dtype=float) * per * tau**2 / 2
        return out * (1 + MARGIN)


def _power_range(G: np.ndarray, B: np.ndarray, E: np.ndarray, center: np.ndarray,
                 half: np.ndarray, fixed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Enclosure of ``P_ei(δ)`` over the box ``|δ - center| <= half`` (all nodes)."""
    n = len(E)
    magnitude = np.hypot(G, B) * np.outer(E, E)
    phase = np.arctan2(G, B)  # G cos x + B sin x = |Y| sin(x + phase)
    mid = center[:, None] - center[None, :] + phase
    width = half[:, None] + half[None, :]
    low, high = sine_range(mid - width, mid + width)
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
