"""The classical transient energy function (TEF) baseline: the closest unstable equilibrium point.

This is the field's standard *uncertified* estimate of the post-fault stability region of the
uncontrolled classical multimachine model, kept here as the baseline the certified clearing times
are compared with. The model, on the system base (pu), with ``delta`` in rad, ``omega`` in rad/s
and t in s::

    delta_i' = omega_i,   M_i omega_i' = Pm_i - Pe_i(delta) - D_i omega_i,
    Pe_i = E_i^2 G_ii + sum_{j != i} E_i E_j (G_ij cos delta_ij + B_ij sin delta_ij).

Frame. Without a fixed machine (infinite bus) the angles are taken in the centre-of-inertia
(COI) frame, ``theta_i = delta_i - delta_coi`` with ``delta_coi = sum M_i delta_i / M_T``, and the
equilibrium equations are ``f_i = Pm_i - Pe_i - (M_i / M_T) P_coi = 0``, ``P_coi = sum (Pm - Pe)``
(with transfer conductances ``P_coi`` is not zero at the equilibrium). With fixed machines the
angles are absolute (the fixed machines keep their angle) and ``f_i = Pm_i - Pe_i`` for the
dynamic machines.

Energy (Athay, Podmore and Virmani 1979; Pai, *Energy function analysis for power system
stability*, 1989), relative to the post-fault stable equilibrium ``theta^s``::

    W = 1/2 sum_i M_i (omega_i - omega_coi)^2                      (kinetic; omega_coi = 0 if fixed)
        - sum_i (Pm_i - E_i^2 G_ii) (theta_i - theta_i^s)
        - sum_{i<j} [ C_ij (cos theta_ij - cos theta_ij^s) - I_ij ],
    C_ij = E_i E_j B_ij,  D_ij = E_i E_j G_ij,
    I_ij = D_ij (theta_i + theta_j - theta_i^s - theta_j^s) / (theta_ij - theta_ij^s)
                (sin theta_ij - sin theta_ij^s),

where ``I_ij`` (its limit ``D_ij (...) cos theta_ij^s`` when ``theta_ij = theta_ij^s``) is the
conductance integral along the straight path from ``theta^s`` ("linear-path approximation").
With transfer conductances (``G_ij != 0``) the conductance work is path dependent, W is *not* a
Lyapunov function and the critical energy below is the field's standard approximation, not a
proof of anything. Even for a lossless network W is conserved without damping but decreases
along trajectories with damping only when the damping ratios ``D_i / M_i`` are equal (the COI
kinetic energy exchanges work with the damping of the COI motion otherwise).

Closest UEP. The post-fault stable equilibrium (SEP) is found by Newton's method from the given
starting angles; type-1 unstable equilibria (UEPs) by Newton from the guesses "machine k at
``pi - theta_k^s``, the others at ``theta_k^s``" for every dynamic machine k and the same with k
and its most strongly coupled dynamic neighbour together. The type is the number of eigenvalues
with positive real part of the linearised COI-frame angle dynamics ``M^-1 df/ddelta`` (on the
angle differences, the common-shift mode removed). An equilibrium is a class modulo 2 pi of the
angles relative to a reference (the machine of largest inertia; absolute angles with fixed
machines) and W is not 2 pi periodic: each UEP is represented by the point whose reference-relative
angles are within pi of the SEP's. The critical energy is the least ``W(u, 0)`` over the distinct
type-1 UEPs with ``W > 0``. The SEP must have every eigenvalue of that linearisation in the open
left half-plane. Damping enters neither W nor the types.

Limits. With losses the COI-frame SEP is not a rest point of the absolute-angle model (``P_coi
!= 0`` drives the COI speed); the COI frame discards that motion, as is standard. In a heavily
loaded lossy network many single-machine guesses lead to no equilibrium: advancing one machine
changes the losses, hence ``P_coi``, by far more than the large machines can absorb in the COI
equations, and the search then finds few UEPs (it is not exhaustive).

Complexity, for n machines: the UEP search is at most 2n Newton solves (and eigenvalue
computations) of O(n^3) time each; one energy evaluation and one :meth:`EnergyBaseline.
energy_upper_bound` are O(n^2) time and memory (vectorised numpy, no loop over pairs).

Examples
--------
A machine (M = 0.1 pu s^2/rad) on an infinite bus through a lossless reactance, Pmax = 1 pu:

>>> import numpy as np
>>> B = np.array([[-1.0, 1.0], [1.0, -1.0]])
>>> base = closest_uep_baseline([0.1, np.inf], [0.0, 0.0], [1.0, 1.0], [0.5, -0.5],
...                             (np.zeros((2, 2)), B), [0.4, 0.0], (1, 2),
...                             fixed=[False, True])
>>> base.sep.round(6), base.uep.round(6), round(base.critical_energy, 6), base.advanced
(array([0.523599]), array([2.617994]), 0.684853, (1,))
>>> bool(base.energy_upper_bound([0.5], [0.6], [0.1]) >= base.energy([0.6], [0.1]))
True
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike

from toolkit.errors import InputError
from toolkit.network.electrical_power import electrical_power, power_angle_jacobian

if TYPE_CHECKING:
    from toolkit.network.data import ReducedNetwork
    from toolkit.network.operating_point import OperatingPoint

__all__ = ["EnergyBaseline", "closest_uep_baseline", "energy_baseline_of", "sin_range"]

#: float rounding margin of :meth:`EnergyBaseline.energy_upper_bound`: relative to the sum of the
#: absolute values of the terms, plus absolute
_REL_MARGIN = 1e-9
_ABS_MARGIN = 1e-12
#: two equilibria are the same when their angle differences agree modulo 2 pi to this, rad
_SAME_POINT = 1e-6
_MAX_NEWTON = 60


def sin_range(lo: ArrayLike, hi: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """The range ``[min sin x, max sin x]`` over the intervals ``lo <= x <= hi`` (elementwise).

    Exact in exact arithmetic: the extremes are at the end points unless a maximum ``pi/2 + 2 k
    pi`` (resp. a minimum ``-pi/2 + 2 k pi``) lies in the interval, where the range reaches 1
    (resp. -1). A critical point within ``1e-12 max(1, |x|)`` of the interval counts as inside,
    so that float rounding can only widen the range.

    Parameters
    ----------
    lo, hi : array_like
        Interval end points, rad (``lo <= hi``).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Lower and upper ends of the range of sin.

    Examples
    --------
    >>> lo, hi = sin_range([0.0, 1.0, -4.0], [0.5, 2.0, 4.0])
    >>> lo.round(6), hi.round(6)
    (array([ 0.      ,  0.841471, -1.      ]), array([0.479426, 1.      , 1.      ]))
    """
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    s_lo, s_hi = np.sin(lo), np.sin(hi)
    low, high = np.minimum(s_lo, s_hi), np.maximum(s_lo, s_hi)
    slack = 1e-12 * np.maximum(1.0, np.maximum(np.abs(lo), np.abs(hi)))
    a, b = lo - slack, hi + slack
    two_pi = 2.0 * np.pi
    has_max = np.pi / 2 + two_pi * np.ceil((a - np.pi / 2) / two_pi) <= b
    has_min = -np.pi / 2 + two_pi * np.ceil((a + np.pi / 2) / two_pi) <= b
    whole = hi - lo >= two_pi
    return (np.where(has_min | whole, -1.0, low), np.where(has_max | whole, 1.0, high))


def _sinc(x: np.ndarray) -> np.ndarray:
    """sin(x) / x (1 at 0)."""
    return np.sinc(x / np.pi)


def _dsinc(x: np.ndarray) -> np.ndarray:
    """d/dx (sin(x) / x), with its Taylor series near 0."""
    small = np.abs(x) < 1e-2
    safe = np.where(small, 1.0, x)
    x2 = x * x
    series = x * (-1.0 / 3 + x2 * (1.0 / 30 + x2 * (-1.0 / 840 + x2 / 45360)))
    return np.where(small, series, (np.cos(safe) - _sinc(safe)) / safe)


def _phi(ts: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``phi(b) = (sin(ts + b) - sin ts) / b = int_0^1 cos(ts + t b) dt`` and ``phi'(b)``.

    ``phi = cos(ts + b/2) sinc(b/2)``: no division, smooth at ``b = 0``.
    """
    half = 0.5 * b
    c, s = np.cos(ts + half), np.sin(ts + half)
    sc = _sinc(half)
    return c * sc, 0.5 * (c * _dsinc(half) - s * sc)


def _times(c: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The interval ``c [lo, hi]`` for real ``c``."""
    p, q = c * lo, c * hi
    return np.minimum(p, q), np.maximum(p, q)


def _product(alo: np.ndarray, ahi: np.ndarray, blo: np.ndarray,
             bhi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The interval product ``[alo, ahi] [blo, bhi]``."""
    p = np.stack([alo * blo, alo * bhi, ahi * blo, ahi * bhi])
    return p.min(axis=0), p.max(axis=0)


@dataclass(frozen=True, eq=False)
class _Network:
    """The post-fault classical model in arrays (all n machines; fixed ones keep their angle)."""

    E: np.ndarray
    G: np.ndarray
    B: np.ndarray
    Pm: np.ndarray
    P: np.ndarray  # Pm_i - E_i^2 G_ii, pu
    C: np.ndarray  # E_i E_j B_ij, zero diagonal, pu
    Dc: np.ndarray  # E_i E_j G_ij, zero diagonal, pu
    M: np.ndarray  # dynamic machines, pu s^2/rad
    dyn: np.ndarray  # positions of the dynamic machines
    angle: np.ndarray  # all machines: the fixed machines' angles (dynamic entries unused), rad
    coi: bool  # no fixed machine: COI frame
    ref: int  # COI frame: the dynamic machine whose angle is the reference of the unknowns
    scale: float  # power scale of the equations, pu

    @property
    def m(self) -> np.ndarray:
        """Inertia fractions ``M_i / M_T`` of the dynamic machines."""
        return self.M / self.M.sum()

    @property
    def free(self) -> np.ndarray:
        """Positions among the dynamic machines of the Newton unknowns."""
        nd = self.dyn.size
        return np.delete(np.arange(nd), self.ref) if self.coi else np.arange(nd)

    def full(self, delta: np.ndarray) -> np.ndarray:
        """Every machine's angle from the dynamic machines' ones, rad."""
        out = self.angle.copy()
        out[self.dyn] = delta
        return out

    def frame(self, delta: np.ndarray) -> np.ndarray:
        """Angles of the dynamic machines in the energy's frame (COI or absolute), rad."""
        return delta - self.m @ delta if self.coi else np.asarray(delta, dtype=float)

    def angles_of(self, y: np.ndarray) -> np.ndarray:
        """Dynamic machines' angles from the Newton unknowns (reference at 0 in the COI frame)."""
        delta = np.zeros(self.dyn.size)
        delta[self.free] = y
        return delta

    def unknowns_of(self, delta: np.ndarray) -> np.ndarray:
        """The Newton unknowns of the dynamic machines' angles."""
        return (delta - delta[self.ref])[self.free] if self.coi else delta.copy()

    def mismatch(self, delta: np.ndarray) -> np.ndarray:
        """``f`` of the dynamic machines (module docstring), pu."""
        f = self.Pm[self.dyn] - electrical_power(self.G, self.B, self.E, self.full(delta))[self.dyn]
        return f - self.m * f.sum() if self.coi else f

    def jacobian(self, delta: np.ndarray) -> np.ndarray:
        """``df_i / d delta_j`` over the dynamic machines, pu/rad."""
        K = power_angle_jacobian(self.G, self.B, self.E, self.full(delta))[np.ix_(self.dyn,
                                                                                  self.dyn)]
        return -(K - np.outer(self.m, K.sum(axis=0))) if self.coi else -K

    def stiffness(self, delta: np.ndarray) -> np.ndarray:
        """The linearised angle dynamics on the angle differences (shift mode removed), 1/s^2."""
        A = self.jacobian(delta) / self.M[:, None]
        if not self.coi:
            return A
        free = self.free
        return A[np.ix_(free, free)] - A[self.ref, free][None, :]

    def unstable_count(self, delta: np.ndarray) -> tuple[int, bool]:
        """Eigenvalues with a positive real part, and whether none has a near-zero real part."""
        A = self.stiffness(delta)
        if A.size == 0:
            return 0, True
        lam = np.linalg.eigvals(A)
        tol = 1e-9 * max(1.0, float(np.abs(lam).max()))
        return int(np.count_nonzero(lam.real > tol)), bool(np.all(np.abs(lam.real) > tol))

    def solve(self, y: np.ndarray) -> np.ndarray | None:
        """Newton's method with backtracking on the unknowns; None when it does not converge.

        Steps are at most 1 rad long; converged when every mismatch is below ``1e-12`` times
        the power scale, after which one more step polishes the solution (``1e-9`` times it is
        accepted when rounding stops the descent).
        """
        free = self.free
        tol = 1e-12 * self.scale

        def residual(y: np.ndarray) -> np.ndarray:
            return self.mismatch(self.angles_of(y))[free]

        f = residual(y)
        for _ in range(_MAX_NEWTON):
            if not np.all(np.isfinite(f)):
                return None
            converged = np.abs(f).max() <= tol
            J = self.jacobian(self.angles_of(y))[np.ix_(free, free)]
            try:
                step = np.linalg.solve(J, -f)
            except np.linalg.LinAlgError:
                return y if converged else None
            if not np.all(np.isfinite(step)):
                return y if converged else None
            longest = np.abs(step).max()
            if longest > 1.0:
                step = step / longest
            norm, t = np.linalg.norm(f), 1.0
            if converged:
                y_new = y + step
                return y_new if np.linalg.norm(residual(y_new)) < norm else y
            for _ in range(30):
                y_new = y + t * step
                f_new = residual(y_new)
                if np.linalg.norm(f_new) < norm:
                    break
                t *= 0.5
            else:  # no descent: rounding level, or a local minimum of |f| that is no root
                return y if np.abs(f).max() <= 1e3 * tol else None
            y, f = y_new, f_new
        return y if np.abs(f).max() <= 1e3 * tol else None

    def potential(self, theta: np.ndarray, theta_s: np.ndarray,
                  with_scale: bool = False) -> tuple[float, float]:
        """Potential energy W(theta, 0) and the sum of its terms' absolute values, pu rad.

        The sum is computed only ``with_scale`` (0 otherwise).

        ``theta`` and ``theta_s``: every machine's angle in the energy's frame, rad. The cosines
        and sines of the n^2 angle differences come from products of phasors (no n^2 trigonometric
        calls); ``phi = (sin theta_ij - sin theta_ij^s) / b_ij`` from its Taylor series where
        ``|b_ij| < 1e-3`` (error below ``b^4 / 120``).
        """
        d = theta - theta_s
        z, zs = np.exp(1j * theta), np.exp(1j * theta_s)
        pair, pair_s = np.outer(z, z.conj()), np.outer(zs, zs.conj())
        cos_t, sin_t, cos_s, sin_s = pair.real, pair.imag, pair_s.real, pair_s.imag
        b = d[:, None] - d[None, :]
        small = np.abs(b) < 1e-3
        series = cos_s - b * (sin_s / 2 + b * (cos_s / 6 - b * sin_s / 24))
        phi = np.where(small, series, (sin_t - sin_s) / np.where(small, 1.0, b))
        lin = -self.P[self.dyn] * d[self.dyn]
        cos_part = self.C * (cos_t - cos_s)
        cond = self.Dc * (d[:, None] + d[None, :]) * phi
        value = lin.sum() + 0.5 * (cond - cos_part).sum()
        if not with_scale:
            return float(value), 0.0
        scale = (np.abs(lin).sum()
                 + 0.5 * (np.abs(self.C) * (np.abs(cos_t) + np.abs(cos_s)) + np.abs(cond)).sum())
        return float(value), float(scale)


@dataclass(frozen=True)
class EnergyBaseline:
    """The closest-UEP transient energy baseline of one post-fault network.

    Angles of the dynamic machines in the energy's frame: the COI frame (``sum M_i theta_i = 0``)
    when no machine is fixed, absolute (the frame of the fixed machines' angles) otherwise.

    Attributes
    ----------
    buses : tuple of int
        Buses of the dynamic machines, in the order of every array.
    sep : numpy.ndarray
        Post-fault stable equilibrium angles, rad.
    uep : numpy.ndarray
        The closest type-1 unstable equilibrium found, rad.
    critical_energy : float
        ``W(uep, 0)``, pu rad (energy on the system base: pu power times rad).
    advanced : tuple of int
        Buses of the machines (dynamic or fixed) on the advanced side of the UEP, the mode of
        disturbance: those above the largest gap of the sorted ``uep - sep`` (fixed machines at
        0).
    candidates : int
        Distinct type-1 UEPs found (modulo 2 pi).
    """

    buses: tuple[int, ...]
    sep: np.ndarray
    uep: np.ndarray
    critical_energy: float
    advanced: tuple[int, ...]
    candidates: int
    _network: _Network = field(repr=False, compare=False)

    def _theta_full(self, theta: np.ndarray) -> np.ndarray:
        net = self._network
        return theta if net.coi else net.full(theta)

    def _vector(self, value: ArrayLike, name: str) -> np.ndarray:
        nd = len(self.buses)
        try:
            out = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as error:
            raise InputError(f"{name} must be numbers") from error
        if out.shape not in ((), (nd,)):
            raise InputError(f"{name} must be a number or {nd} numbers, one per dynamic machine "
                             f"(got shape {out.shape})")
        out = np.broadcast_to(out, (nd,)).astype(float)
        if not np.all(np.isfinite(out)):
            raise InputError(f"{name} must be finite")
        return out

    def energy(self, delta: ArrayLike, omega: ArrayLike) -> float:
        """The transient energy W at angles ``delta`` (rad) and speeds ``omega`` (rad/s), pu rad.

        Parameters
        ----------
        delta : array_like
            Angles of the dynamic machines, rad, absolute (the frame of the starting angles; the
            COI is removed here when no machine is fixed).
        omega : array_like
            Speed deviations of the dynamic machines, rad/s.

        Returns
        -------
        float
            W (module docstring), O(n^2).
        """
        net = self._network
        delta = self._vector(delta, "delta")
        omega = self._vector(omega, "omega")
        if net.coi:
            omega = omega - net.m @ omega
        kinetic = 0.5 * float(net.M @ (omega * omega))
        theta = self._theta_full(net.frame(delta))
        return kinetic + net.potential(theta, self._theta_full(self.sep))[0]

    def energy_upper_bound(self, delta_lo: ArrayLike, delta_hi: ArrayLike, omega_abs: ArrayLike,
                           frame: Literal["absolute", "coi"] = "absolute") -> float:
        """An upper bound of W over a box of angles and speeds, pu rad.

        The box is ``delta_lo <= delta <= delta_hi`` (rad), ``|omega_i| <= omega_abs_i``
        (rad/s). What is bounded, and why the bound holds in exact arithmetic:

        - kinetic: ``1/2 sum M_i (omega_i - omega_coi)^2 = 1/2 sum M_i omega_i^2 - 1/2 M_T
          omega_coi^2 <= 1/2 sum M_i omega_abs_i^2`` (no COI term with fixed machines: equality);
        - potential: the formula W(theta, 0) of the module docstring is a smooth function
          ``V(delta)`` of the box's angles (through the linear map to the COI frame), so by the
          mean value theorem on the segment from the box centre ``c``, ``V(delta) <= V(c) +
          sum_k sup_box |dV/d delta_k| h_k`` with ``h`` the half-widths. The gradient is
          differentiated analytically, conductance term included: ``dV/dtheta_i = -(Pm_i -
          E_i^2 G_ii) + sum_j [C_ij sin theta_ij + D_ij (phi_ij + a_ij phi_ij')]``, ``a_ij =
          theta_i + theta_j - theta_i^s - theta_j^s``, ``b_ij = theta_ij - theta_ij^s``,
          ``phi_ij(b) = int_0^1 cos(theta_ij^s + t b) dt``, and in the COI frame ``dV/d delta_k =
          dV/dtheta_k - (M_k / M_T) sum_i dV/dtheta_i``. Each factor is enclosed over the box:
          ``theta_ij`` and ``b_ij`` exactly (the COI cancels in differences), ``a_ij`` exactly
          (centre plus the sum of its coefficients' magnitudes times ``h``), ``sin theta_ij``
          exactly by :func:`sin_range`, ``phi`` and ``phi'`` by their values at the centre plus
          their Lipschitz constants (``|phi'| <= 1/2``, ``|phi''| <= 1/3``, integrals of ``t`` and
          ``t^2`` times a sine or cosine) times the radius of ``b``; products and sums by interval
          arithmetic, ``sum_i dV/dtheta_i`` also by the identity ``-sum_i (Pm_i - E_i^2 G_ii) +
          sum_{i != j} D_ij phi_ij`` (the sine and ``phi'`` terms cancel in pairs).

        The arithmetic is in floats (no directed rounding), so ``1e-9`` times the sum of the
        absolute values of every term, plus ``1e-12``, is added: far above the rounding errors
        (about n machine epsilons of that sum). O(n^2) time and memory.

        Parameters
        ----------
        delta_lo, delta_hi : array_like
            The angle box of the dynamic machines, rad: absolute angles (the frame of
            :meth:`energy`) by default, or COI-frame angles with ``frame="coi"`` (the bound then
            covers the formula on the whole box, off the COI plane too). With fixed machines the
            two frames are the same.
        omega_abs : array_like
            Bounds of the speed deviations' magnitudes, rad/s (one number or one per machine).
        frame : {"absolute", "coi"}
            The frame of the angle box.

        Returns
        -------
        float
            A number not below ``energy(delta, omega)`` anywhere in the box.
        """
        net = self._network
        if frame not in ("absolute", "coi"):
            raise InputError(f"the frame of an angle box is 'absolute' or 'coi' (got {frame!r})")
        lo = self._vector(delta_lo, "delta_lo")
        hi = self._vector(delta_hi, "delta_hi")
        w = self._vector(omega_abs, "omega_abs")
        if np.any(lo > hi):
            raise InputError("the angle box is empty: delta_lo > delta_hi for some machine")
        if np.any(w < 0):
            raise InputError("omega_abs must be non-negative")
        c = 0.5 * (lo + hi)
        h = np.maximum(hi - c, c - lo)
        coi_map = net.coi and frame == "absolute"
        theta_c = net.frame(c) if coi_map else c
        th = self._theta_full(theta_c)
        th_s = self._theta_full(self.sep)
        n = th.size
        hf = np.zeros(n)
        hf[net.dyn] = h
        pe_c, pe_scale = net.potential(th, th_s, with_scale=True)

        d = th - th_s
        Ts = th_s[:, None] - th_s[None, :]
        T = th[:, None] - th[None, :]
        r = hf[:, None] + hf[None, :]  # radius of theta_ij and b_ij
        if coi_map:
            m = net.m
            mh = m * h
            r_a = (np.abs(1 - 2 * m)[:, None] * h[:, None] + np.abs(1 - 2 * m)[None, :] * h[None, :]
                   + 2 * np.maximum(mh.sum() - mh[:, None] - mh[None, :], 0.0))
        else:
            r_a = r
        s_lo, s_hi = sin_range(T - r, T + r)
        a_c = d[:, None] + d[None, :]
        phi, dphi = _phi(Ts, d[:, None] - d[None, :])
        phi_lo, phi_hi = np.maximum(phi - r / 2, -1.0), np.minimum(phi + r / 2, 1.0)
        dphi_lo, dphi_hi = np.maximum(dphi - r / 3, -0.5), np.minimum(dphi + r / 3, 0.5)
        ad_lo, ad_hi = _product(a_c - r_a, a_c + r_a, dphi_lo, dphi_hi)
        cs_lo, cs_hi = _times(net.C, s_lo, s_hi)
        dq_lo, dq_hi = _times(net.Dc, phi_lo + ad_lo, phi_hi + ad_hi)
        dyn = net.dyn
        P = net.P[dyn]
        g_lo = -P + (cs_lo + dq_lo)[dyn].sum(axis=1)
        g_hi = -P + (cs_hi + dq_hi)[dyn].sum(axis=1)
        g_scale = np.abs(P) + (np.abs(net.C) * np.maximum(np.abs(s_lo), np.abs(s_hi))
                               + np.abs(net.Dc) * (np.maximum(np.abs(phi_lo), np.abs(phi_hi))
                                                   + np.maximum(np.abs(ad_lo), np.abs(ad_hi))
                                                   ))[dyn].sum(axis=1)
        if coi_map:
            # dV/d delta_k = g_k - m_k sum_i g_i, with sum_i g_i enclosed two ways: as the sum of
            # the g_i, and by the identity sum_i g_i = -sum P + sum_{i != j} D_ij phi_ij (the
            # sine terms cancel in pairs, and so do the a_ij phi_ij' ones); both hold, so does
            # the intersection
            m = net.m
            f_lo, f_hi = _times(net.Dc, phi_lo, phi_hi)
            sum_lo, sum_hi = -P.sum() + f_lo.sum(), -P.sum() + f_hi.sum()
            lo_k = np.maximum((1 - m) * g_lo - m * (g_hi.sum() - g_hi), g_lo - m * sum_hi)
            hi_k = np.minimum((1 - m) * g_hi - m * (g_lo.sum() - g_lo), g_hi - m * sum_lo)
            g_lo, g_hi = lo_k, hi_k
            g_scale = (1 - m) * g_scale + m * g_scale.sum()
        slope = np.maximum(np.abs(g_lo), np.abs(g_hi))
        rise = float(slope @ h)
        kinetic = 0.5 * float(net.M @ (w * w))
        scale = abs(pe_c) + pe_scale + float(g_scale @ h) + rise + kinetic
        return pe_c + rise + kinetic + _REL_MARGIN * scale + _ABS_MARGIN


def _matrices(post: ReducedNetwork | tuple[ArrayLike, ArrayLike], n: int,
              buses: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    if hasattr(post, "Y"):
        if tuple(post.buses) != buses:
            raise InputError(f"the post-fault network's buses {tuple(post.buses)} are not the "
                             f"machines' buses {buses}")
        G, B = np.asarray(post.G, dtype=float), np.asarray(post.B, dtype=float)
    else:
        try:
            G, B = (np.asarray(x, dtype=float) for x in post)
        except (TypeError, ValueError) as error:
            raise InputError("the post-fault network must be a ReducedNetwork or a pair (G, B) "
                             "of n x n arrays") from error
    if G.shape != (n, n) or B.shape != (n, n):
        raise InputError(f"G and B must be {n} x {n} for {n} machines (got {G.shape} and "
                         f"{B.shape})")
    if not (np.all(np.isfinite(G)) and np.all(np.isfinite(B))):
        raise InputError("G and B must be finite")
    size = max(1.0, float(np.abs(G).max()), float(np.abs(B).max()))
    if np.abs(G - G.T).max() > 1e-10 * size or np.abs(B - B.T).max() > 1e-10 * size:
        raise InputError("the energy function needs a symmetric reduced admittance matrix "
                         "(no phase shifters)")
    return G, B


def _network(M: ArrayLike, D: ArrayLike, E: ArrayLike, Pm: ArrayLike,
             post: ReducedNetwork | tuple[ArrayLike, ArrayLike], delta_start: ArrayLike,
             buses: Sequence[int], fixed: ArrayLike | None) -> tuple[_Network, np.ndarray]:
    buses = tuple(int(b) for b in buses)
    n = len(buses)
    arrays = {}
    for name, value in (("M", M), ("D", D), ("E", E), ("Pm", Pm), ("delta_start", delta_start)):
        arr = np.asarray(value, dtype=float)
        if arr.shape != (n,):
            raise InputError(f"{name} must hold one number per machine ({n}), got shape "
                             f"{arr.shape}")
        arrays[name] = arr
    mask = np.zeros(n, dtype=bool) if fixed is None else np.asarray(fixed, dtype=bool)
    if mask.shape != (n,):
        raise InputError(f"fixed must be one boolean per machine ({n}), got shape {mask.shape}")
    dyn = np.flatnonzero(~mask)
    Mx, Dx, E, Pm, start = (arrays[k] for k in ("M", "D", "E", "Pm", "delta_start"))
    if not (np.all(np.isfinite(E)) and np.all(E > 0)):
        raise InputError("the EMF magnitudes E must be finite and positive")
    if not (np.all(np.isfinite(Pm)) and np.all(np.isfinite(start))):
        raise InputError("Pm and delta_start must be finite")
    if not (np.all(np.isfinite(Mx[dyn])) and np.all(Mx[dyn] > 0)):
        raise InputError("the inertia M of every dynamic machine must be finite and positive")
    if not (np.all(np.isfinite(Dx[dyn])) and np.all(Dx[dyn] >= 0)):
        raise InputError("the damping D of every dynamic machine must be finite and non-negative")
    coi = not mask.any()
    if dyn.size < (2 if coi else 1):
        raise InputError("the energy function needs two dynamic machines, or one and a fixed "
                         "machine")
    G, B = _matrices(post, n, buses)
    EE = np.outer(E, E)
    C, Dc = EE * B, EE * G
    np.fill_diagonal(C, 0.0)
    np.fill_diagonal(Dc, 0.0)
    scale = max(1.0, float(np.max(np.abs(Pm) + np.abs(EE * (G + 1j * B)).sum(axis=1))))
    net = _Network(E=E, G=G, B=B, Pm=Pm, P=Pm - E * E * np.diag(G), C=C, Dc=Dc, M=Mx[dyn],
                   dyn=dyn, angle=np.where(mask, start, 0.0), coi=coi,
                   ref=int(np.argmax(Mx[dyn])) if coi else 0, scale=scale)
    return net, start[dyn]


def _wrap(x: np.ndarray) -> np.ndarray:
    """x modulo 2 pi in [-pi, pi)."""
    return (x + np.pi) % (2 * np.pi) - np.pi


def _guesses(net: _Network, theta_s: np.ndarray, pairs: bool) -> list[np.ndarray]:
    """Starting angles of the UEP search: one machine, or a coupled pair, at ``pi - theta^s``."""
    nd = theta_s.size
    groups: list[tuple[int, ...]] = [(k,) for k in range(nd)]
    if pairs and nd > 1:
        coupling = np.abs(net.C[np.ix_(net.dyn, net.dyn)])
        np.fill_diagonal(coupling, -1.0)
        partner = coupling.argmax(axis=1)
        groups += sorted({tuple(sorted((k, int(partner[k])))) for k in range(nd)})
    out = []
    for group in groups:
        guess = theta_s.copy()
        guess[list(group)] = np.pi - theta_s[list(group)]
        out.append(guess)
    return out


def closest_uep_baseline(M: ArrayLike, D: ArrayLike, E: ArrayLike, Pm: ArrayLike,
                         post: ReducedNetwork | tuple[ArrayLike, ArrayLike],
                         delta_start: ArrayLike, buses: Sequence[int],
                         fixed: ArrayLike | None = None, pairs: bool = True) -> EnergyBaseline:
    """The closest-UEP energy baseline of the classical model on a post-fault network.

    Parameters
    ----------
    M : array_like
        Inertia coefficients ``2 H / omega_s``, pu s^2/rad, one per machine (a fixed machine's,
        e.g. ``inf``, is not used).
    D : array_like
        Damping coefficients, pu s/rad, one per machine. W does not depend on them (the
        classical energy ignores damping); they are checked (finite, non-negative).
    E : array_like
        Constant EMF magnitudes, pu.
    Pm : array_like
        Mechanical powers, pu (system base).
    post : ReducedNetwork or (G, B)
        The post-fault reduced network, or its conductance and susceptance matrices, pu.
    delta_start : array_like
        Angles, rad, from which Newton's method looks for the post-fault stable equilibrium
        (usually the pre-fault equilibrium); the fixed machines keep theirs.
    buses : sequence of int
        Bus of each machine.
    fixed : array_like of bool, optional
        Machines with a fixed angle (infinite buses). Without any, the COI frame is used.
    pairs : bool
        Also start the UEP search from coupled pairs of machines (about twice the work).

    Returns
    -------
    EnergyBaseline

    Raises
    ------
    InputError
        For arrays of the wrong shape or values, when Newton's method does not converge to an
        equilibrium from ``delta_start``, when that equilibrium is not stable, or when no
        type-1 UEP with positive energy is found.
    """
    net, start = _network(M, D, E, Pm, post, delta_start, buses, fixed)
    buses = tuple(int(b) for b in buses)
    y = net.solve(net.unknowns_of(start))
    if y is None:
        raise InputError("Newton's method found no post-fault equilibrium from the starting "
                         "angles: the post-fault network may have none (the power transfer "
                         "exceeds its maximum)")
    sep = net.frame(net.angles_of(y))
    unstable, hyperbolic = net.unstable_count(sep)
    if unstable or not hyperbolic:
        raise InputError(f"the post-fault equilibrium found from the starting angles is not "
                         f"stable ({unstable} eigenvalue(s) of its linearisation with a positive "
                         f"real part{'' if hyperbolic else ', or a zero one'})")
    base = EnergyBaseline(buses=tuple(buses[k] for k in net.dyn), sep=sep, uep=sep,
                          critical_energy=0.0, advanced=(), candidates=0, _network=net)
    theta_full = base._theta_full
    th_s = theta_full(sep)
    y_s = net.unknowns_of(sep)
    found: list[tuple[np.ndarray, float]] = []  # type-1 UEPs: (angles, W)
    seen: list[np.ndarray] = [y_s]  # every equilibrium met, as Newton unknowns
    guesses = _guesses(net, sep, pairs)
    for guess in guesses:
        y = net.solve(net.unknowns_of(guess))
        if y is None:
            continue
        y = y_s + _wrap(y - y_s)  # the representative nearest the SEP
        if any(np.abs(_wrap(y - yk)).max() < _SAME_POINT for yk in seen):
            continue
        seen.append(y)
        theta = net.frame(net.angles_of(y))
        unstable, hyperbolic = net.unstable_count(theta)
        if unstable == 1 and hyperbolic:
            found.append((theta, net.potential(theta_full(theta), th_s)[0]))
    positive = [item for item in found if item[1] > 0]
    if not positive:
        raise InputError(f"no type-1 unstable equilibrium with positive energy was found "
                         f"({len(found)} type-1 found from {len(guesses)} "
                         "starting points): the closest-UEP baseline is not defined here")
    uep, w_u = min(positive, key=lambda item: item[1])
    shift = theta_full(uep) - th_s
    order = np.argsort(shift, kind="stable")
    above = set(order[int(np.argmax(np.diff(shift[order]))) + 1:].tolist())
    advanced = tuple(b for k, b in enumerate(buses) if k in above)
    return EnergyBaseline(buses=base.buses, sep=sep, uep=uep, critical_energy=float(w_u),
                          advanced=advanced, candidates=len(found), _network=net)


def energy_baseline_of(op: OperatingPoint, scenario_name: str,
                       pairs: bool = True) -> EnergyBaseline:
    """The closest-UEP baseline of a case's scenario: its post-fault network, ``Pm = op.Pm0``.

    Newton's method starts from the pre-fault angles ``op.delta0``; M and D are the case's
    (:attr:`toolkit.cases.case.Case.M`, :attr:`~toolkit.cases.case.Case.D`), infinite buses are
    the fixed machines.

    Parameters
    ----------
    op : OperatingPoint
        The operating point of the case.
    scenario_name : str
        The scenario whose post-fault network is used.
    pairs : bool
        Also start the UEP search from coupled pairs of machines.

    Returns
    -------
    EnergyBaseline
    """
    case = op.case
    post = op.reduce(case.scenario(scenario_name).post_fault)
    dynamic = np.asarray(case.dynamic, dtype=bool)
    return closest_uep_baseline(case.M, case.D, op.E, op.Pm0, post, op.delta0, case.buses,
                                fixed=None if dynamic.all() else ~dynamic, pairs=pairs)
