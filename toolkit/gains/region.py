"""Admissible gain regions of Theorem 1 under an unknown damping deviation (eqns 27-29).

Machine ``i`` has inertia ``M`` (pu s^2/rad) and nominal damping ``D`` (pu s/rad); the plant's
damping is ``D + d`` with ``d`` in ``[d_lo, d_hi]`` (pu s/rad). The Lyapunov argument holds for
gains ``(k1, k2)`` (pu/rad, pu s/rad) when

- ``P = [[D + k2 + (M/D) k1, M], [M, M^2/D]]`` is positive definite: ``M k1 + D k2 > 0`` (its
  first minor ``(D^2 + D k2 + M k1)/D`` is then positive too), and
- ``x^T Q'(d) x > 0`` for every ``d`` in the interval, ``Q'(d) = [[k1, d], [0, (k2 + d) M/D]]``:
  exactly ``k1 > 0`` and ``4 M k1 (k2 + d) > D d^2`` at both end points
  (:mod:`toolkit.symbolic.damping`; the margin is concave in ``d``).

Nothing requires the plant damping ``D + d`` to be positive: ``P``, ``s`` and the control use the
nominal ``D > 0`` only, and the condition implies ``k2 + d > 0`` (the closed-loop damping
``k2 + D + d`` exceeds ``D``), so a deviation ``d <= -D`` is admitted like any other.

So the region is ``k1 > 0, k2 > max_{d in {d_lo, d_hi}} (D d^2 / (4 M k1) - d)``. The ``P``
condition is implied: ``k2 > D d^2/(4 M k1) - d`` gives
``M k1 + D k2 > (2 M k1 - D d)^2 / (4 M k1) >= 0``. The paper claims ``k1 > 0, k2 > |d|``
(corrected in docs/proofs.md, damping-condition): for ``d < 0`` its boundary lies below ours for
every ``k1`` (points it admits that are not admissible), for ``d > 0`` ours drops below it where
``k1 > D d / (8 M)`` (admissible points it excludes).

Every function here is vectorised over machines (numpy broadcasting). :func:`region_lmis` states
the same region as LMIs in cvxpy (``Q'_sym(d)`` and ``P`` are affine in the gains).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from toolkit.errors import InputError
from toolkit.gains.constants import DEFAULT_K_MAX
from toolkit.units import damping_coefficient

if TYPE_CHECKING:  # cvxpy and sympy are imported by the functions that use them
    import cvxpy as cp

__all__ = [
    "DEFAULT_K_MAX",
    "GAIN_BOUND_RANGE_PU",
    "MAX_DEVIATION_PU",
    "GainProblem",
    "gain_problem",
    "check_parameters",
    "k2_infimum",
    "admissible",
    "paper_admissible",
    "exact_admissible",
    "lyapunov_matrix",
    "q_prime_sym",
    "region_lmis",
    "region_description",
]

#: largest |d| accepted, pu power per pu speed on each machine's own base (D d^2 / (4 M k1)
#: must stay finite in double precision; real dampings are below 100 pu)
MAX_DEVIATION_PU = 1e6
#: accepted gain bounds k_max, pu on each machine's own base (the decay-rate formulas divide by
#: and square the gains)
GAIN_BOUND_RANGE_PU = (1e-6, 1e6)


@dataclass(frozen=True)
class GainProblem:
    """Per-machine parameter sets of the gain-region problem (arrays, one entry per machine).

    Attributes
    ----------
    bus : numpy.ndarray of int
        Case bus numbers.
    M : numpy.ndarray
        Inertia, pu s^2/rad (system base).
    D : numpy.ndarray
        Nominal damping, pu s/rad (system base), ``> 0``.
    d_lo, d_hi : numpy.ndarray
        Damping deviation interval, pu s/rad (system base), ``d_lo <= d_hi`` (the plant
        damping ``D + d`` may have either sign).
    d_lo_pu, d_hi_pu : float
        The same interval in pu power per pu speed on each machine's own base (as given).
    k1_max, k2_max : numpy.ndarray
        Gain bounds on the system base: pu/rad and pu s/rad.
    k_max_pu : float
        The gain bound as given, pu on each machine's own base.
    """

    bus: np.ndarray
    M: np.ndarray
    D: np.ndarray
    d_lo: np.ndarray
    d_hi: np.ndarray
    d_lo_pu: float
    d_hi_pu: float
    k1_max: np.ndarray
    k2_max: np.ndarray
    k_max_pu: float

    def __len__(self) -> int:
        return len(self.bus)


def check_parameters(M: ArrayLike, D: ArrayLike, d_lo: ArrayLike, d_hi: ArrayLike,
                     bus: ArrayLike | None = None) -> None:
    """Raise :class:`InputError` for non-physical parameters (one sentence each).

    ``M > 0``, ``D > 0`` (the nominal damping the controller uses) and ``d_lo <= d_hi``, all in
    consistent units. The plant damping ``D + d`` is not required to be positive: the theorem
    does not need it (proofs: damping-condition).
    """
    M, D, d_lo, d_hi = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, dtype=float))
                                             for a in (M, D, d_lo, d_hi)))
    names = np.asarray(bus) if bus is not None else np.arange(M.size)
    names = np.broadcast_to(names, M.shape)
    if not all(np.all(np.isfinite(a)) for a in (M, D, d_lo, d_hi)):
        raise InputError("M, D and the damping interval must be finite numbers.")
    if np.any(d_lo > d_hi):
        raise InputError(f"the damping interval is inverted: d_lo = {d_lo.flat[0]:g} > "
                         f"d_hi = {d_hi.flat[0]:g}.")
    for k in np.ndindex(M.shape):
        if not M[k] > 0:
            raise InputError(f"the machine at bus {names[k]} needs M > 0 (got {M[k]:g}).")
        if not D[k] > 0:
            raise InputError(f"the controller needs D > 0 but the machine at bus {names[k]} has "
                             f"D = {D[k]:g}; give the case a damping (Case.with_damping).")


def gain_problem(case, d_range_pu: tuple[float, float],  # noqa: ANN001 - Case
                 k_max_pu: float = DEFAULT_K_MAX) -> GainProblem:
    """The gain-region problem of every machine with a controller (infinite buses skipped).

    Parameters
    ----------
    case : toolkit.cases.Case
        The case (its damping is the nominal ``D``).
    d_range_pu : (float, float)
        ``(d_lo, d_hi)`` in pu power per pu speed on each machine's own base, like
        ``--damping``; converted per machine to ``d = d_pu (S_m / S_b) / omega_s`` (pu s/rad).
    k_max_pu : float
        Bound on ``k1`` and ``k2`` in pu on each machine's own base (per rad, per rad/s).
    """
    lo, hi = (float(v) for v in d_range_pu)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise InputError(f"the damping deviation range must be two finite numbers (got {lo:g}, "
                         f"{hi:g}).")
    if lo > hi:
        raise InputError(f"the damping deviation range is inverted: d_lo = {lo:g} > "
                         f"d_hi = {hi:g}.")
    if max(abs(lo), abs(hi)) > MAX_DEVIATION_PU:
        raise InputError(f"the damping deviation range must lie within +-{MAX_DEVIATION_PU:g} pu "
                         f"(got {lo:g}, {hi:g}): larger values overflow the region's formulas.")
    if not (math.isfinite(k_max_pu) and GAIN_BOUND_RANGE_PU[0] <= k_max_pu
            <= GAIN_BOUND_RANGE_PU[1]):
        raise InputError(f"the gain bound k_max must lie in [{GAIN_BOUND_RANGE_PU[0]:g}, "
                         f"{GAIN_BOUND_RANGE_PU[1]:g}] pu (got {k_max_pu:g}): outside it the "
                         "decay-rate formulas overflow.")
    dynamic = np.flatnonzero(np.asarray(case.dynamic, dtype=bool))
    machines = [case.machines[int(k)] for k in dynamic]
    M = np.asarray(case.M, dtype=float)[dynamic]
    D = np.asarray(case.D, dtype=float)[dynamic]
    scale = np.array([damping_coefficient(1.0, m.mva_base, case.base_mva, case.f_hz)
                      for m in machines])
    rating = np.array([m.mva_base / case.base_mva for m in machines])
    bus = np.array([m.bus for m in machines], dtype=int)
    d_lo, d_hi = lo * scale, hi * scale
    check_parameters(M, D, d_lo, d_hi, bus)
    return GainProblem(bus, M, D, d_lo, d_hi, lo, hi, k_max_pu * rating, k_max_pu * rating,
                       float(k_max_pu))


def k2_infimum(k1: ArrayLike, M: ArrayLike, D: ArrayLike, d_lo: ArrayLike,
               d_hi: ArrayLike) -> np.ndarray:
    """The lower boundary of the region: ``max_d (D d^2 / (4 M k1) - d)`` (pu s/rad), ``k1 > 0``.

    Examples
    --------
    >>> float(k2_infimum(1.0, 1.0, 1.0, -1.0, 1.0))
    1.25
    """
    k1 = np.asarray(k1, dtype=float)
    D, M = np.asarray(D, dtype=float), np.asarray(M, dtype=float)
    with np.errstate(divide="ignore"):
        lo = D * np.square(d_lo) / (4 * M * k1) - d_lo
        hi = D * np.square(d_hi) / (4 * M * k1) - d_hi
    return np.where(k1 > 0, np.maximum(lo, hi), np.inf)


def admissible(k1: ArrayLike, k2: ArrayLike, M: ArrayLike, D: ArrayLike, d_lo: ArrayLike,
               d_hi: ArrayLike) -> np.ndarray:
    """Floating-point membership of the exact region (see :func:`exact_admissible`)."""
    k1, k2 = np.asarray(k1, dtype=float), np.asarray(k2, dtype=float)
    ok = k1 > 0
    for d in (d_lo, d_hi):
        ok = ok & (4 * M * k1 * (k2 + d) - D * np.square(d) > 0)
    return ok & (M * k1 + D * k2 > 0)


def paper_admissible(k1: ArrayLike, k2: ArrayLike, d_lo: ArrayLike,
                     d_hi: ArrayLike) -> np.ndarray:
    """The paper's claimed region: ``k1 > 0`` and ``k2 > max |d|`` over the interval."""
    bound = np.maximum(np.abs(d_lo), np.abs(d_hi))
    return (np.asarray(k1) > 0) & (np.asarray(k2) > bound)


def exact_admissible(k1: Fraction | float, k2: Fraction | float, M: float, D: float,
                     d_lo: float, d_hi: float) -> bool:
    """Exact membership (rational arithmetic; floats taken at their exact binary value).

    ``P`` positive definite (``M k1 + D k2 > 0``) and the condition of
    :func:`toolkit.symbolic.damping.damping_condition_interval` at both end points.
    """
    from toolkit.symbolic.damping import damping_condition_interval

    k1, k2, M, D = Fraction(k1), Fraction(k2), Fraction(M), Fraction(D)
    d_lo, d_hi = Fraction(d_lo), Fraction(d_hi)
    return bool(M * k1 + D * k2 > 0
                and damping_condition_interval(k1, k2, d_lo, d_hi, M, D))


def lyapunov_matrix(k1, k2, M, D):  # noqa: ANN001, ANN201 - numbers or cvxpy expressions
    """``P`` of eqn 15 as nested lists (entries numbers or affine cvxpy expressions)."""
    return [[D + k2 + (M / D) * k1, M], [M, M * M / D]]


def q_prime_sym(k1, k2, d, M, D):  # noqa: ANN001, ANN201 - numbers or cvxpy expressions
    """Symmetric part of ``Q'(d)`` (eqn 29): ``[[k1, d/2], [d/2, (k2 + d) M / D]]``."""
    return [[k1, d / 2], [d / 2, (k2 + d) * (M / D)]]


def region_lmis(k1: cp.Expression, k2: cp.Expression, M: float, D: float, d_lo: float,
                d_hi: float, margin: float = 0.0, alpha: cp.Expression | float = 0.0
                ) -> list[cp.Constraint]:
    """The region (or, with ``alpha``, the decay-rate condition) as LMIs in cvxpy.

    ``Q'_sym(d) - (alpha/2) P >= margin I`` at ``d_lo`` and ``d_hi`` and ``P >= margin I``; with
    ``margin > 0`` the strict inequalities of the region are enforced with that margin.
    """
    import cvxpy as cp

    P = cp.bmat(lyapunov_matrix(k1, k2, M, D))
    cons = [P - margin * np.eye(2) >> 0]
    for d in (d_lo, d_hi):
        Q = cp.bmat(q_prime_sym(k1, k2, d, M, D))
        cons.append(Q - (alpha / 2) * P - margin * np.eye(2) >> 0)
    return cons


def region_description(problem: GainProblem, k: int) -> dict:
    """The region of machine ``k`` as data: ``k2 > c_d / k1 - d`` for each end point ``d``.

    Returns a JSON-ready dict with the boundary coefficients ``c_d = D d^2 / (4 M)`` (units of
    ``k1 k2``: pu^2 s/rad^2) and offsets ``-d`` (pu s/rad), the paper's claimed bound and a
    readable text.
    """
    M, D = float(problem.M[k]), float(problem.D[k])
    ends = []
    for d in (float(problem.d_lo[k]), float(problem.d_hi[k])):
        ends.append({"d": d, "coefficient": D * d * d / (4 * M), "offset": -d})
    text = "k1 > 0 and k2 > max(" + ", ".join(
        f"{e['coefficient']:.4g}/k1 {'+' if e['offset'] >= 0 else '-'} {abs(e['offset']):.4g}"
        for e in ends) + ")"
    paper = max(abs(problem.d_lo[k]), abs(problem.d_hi[k]))
    return {"text": text, "k1_min": 0.0, "boundary": ends,
            "paper": {"text": f"k1 > 0 and k2 > {paper:.4g}", "k2_min": float(paper)}}
