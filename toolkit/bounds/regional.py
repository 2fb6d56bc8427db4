"""Regional interconnection bounds by an SDP relaxation, with exact certificates.

For an angle bound ``Theta`` (every pair: ``|delta_ij - delta_ij^r| <= Theta``) and the EMF box,
the bound of ``max P_ei = max x^T Q_i x`` over the quadratic constraints
``x^T A_k x <= c_k`` of :mod:`toolkit.bounds.formulation` is the LMI (the Lagrange dual of the
QCQP, the dual of the Shor relaxation):

.. math::

    \\min_{\\lambda \\ge 0} \\sum_k \\lambda_k c_k \\quad\\text{s.t.}\\quad
    S(\\lambda) = \\sum_k \\lambda_k A_k - Q_i \\succeq 0 .

For every feasible ``x``: ``x^T Q_i x \\le x^T Q_i x + x^T S x = \\sum_k \\lambda_k x^T A_k x
\\le \\sum_k \\lambda_k c_k``, so the multipliers ``lambda`` are the certificate. The same with
``-Q_i`` bounds ``min P_ei`` from below. The regional bound is
``C_region = max(upper(max P_ei) - P_ei^r, P_ei^r - lower(min P_ei))``.

One parametrised cvxpy problem (DPP, ``Q_i`` a :class:`cvxpy.Parameter`) is built per
constraint set and re-solved for every node and side (Clarabel). Every solution is checked
(status, ``lambda >= 0``, ``lambda_min(S)``, duality gap against the primal matrix ``X``) and then
re-verified in exact rational arithmetic: the multipliers are rounded to dyadic rationals, those
of the upper magnitude constraints are raised by ``eta`` (adding ``eta I`` to ``S``), ``S`` is
rebuilt exactly from the float data and shown positive definite by Bareiss elimination, and the
bound ``sum lambda_k c_k`` is computed exactly and rounded up. The certified statement is about
the float data (each float at its exact binary value). A failed verification is reported as an
unverified bound (value ``None``) with the reason.

A lower bound on the supremum comes from a feasible state: the leading eigenvector of ``X``
projected onto the feasible set, refined by a local optimisation (SLSQP), evaluated through the
network equations. The gap between the two measures the relaxation's looseness; the eigenvalue
ratio ``lambda_2 / lambda_1`` of ``X`` is close to 0 when the relaxation is tight (rank one).

Units: powers in pu, angles in rad.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from fractions import Fraction

import cvxpy as cp
import numpy as np
from scipy.optimize import minimize

from toolkit.bounds.exact_arithmetic import (
    DyadicArray,
    dyadic,
    leading_minors,
    round_down,
    round_up,
)
from toolkit.bounds.formulation import QuadraticModel, quadratic_model
from toolkit.bounds.problem import BoundProblem, check_theta

__all__ = [
    "Certificate",
    "SideResult",
    "RegionalResult",
    "RegionalSolver",
    "verify_certificate",
    "regional_bounds",
    "feasible_extremum",
    "naive_side",
]

#: tolerances of the floating-point checks before exact verification (relative to scale)
STATUS_OK = ("optimal",)
RESIDUAL_TOL = 1e-6
GAP_TOL = 1e-6
#: dyadic resolution of the rounded multipliers
BITS = 48
#: padding tried in turn: ``eta = factor * (max(0, -lambda_min(S)) + 1e-10 max(1, max |Q|))``
ETA_FACTORS = (2.0, 100.0, 1e4)


@dataclass(frozen=True)
class Certificate:
    """An exactly verified upper bound ``max x^T Q x <= bound`` over the constraint set.

    Attributes
    ----------
    multipliers : tuple of Fraction
        The dyadic multipliers ``lambda_k >= 0`` (after padding).
    bound : Fraction
        ``sum_k lambda_k c_k`` exactly (pu).
    eta : Fraction
        The padding added to the pad constraints' multipliers.
    minors : int
        Number of leading minors checked positive (the dimension of ``S``).
    """

    multipliers: tuple[Fraction, ...]
    bound: Fraction
    eta: Fraction
    minors: int


def verify_certificate(Q: np.ndarray, A: np.ndarray | DyadicArray, c: np.ndarray,
                       multipliers: Iterable[Fraction | int]) -> tuple[bool, Fraction, str]:
    """Exactly check ``sum_k lambda_k A_k - Q`` positive definite and ``lambda >= 0``.

    All float data are taken at their exact binary values; ``S`` is assembled in integers over
    a common denominator and its leading minors are computed by Bareiss elimination.

    Parameters
    ----------
    Q : numpy.ndarray, shape (N, N)
        The objective form (floats).
    A : numpy.ndarray, shape (m, N, N), or its DyadicArray
        The constraint forms (floats).
    c : numpy.ndarray, shape (m,)
        The right-hand sides (floats).
    multipliers : iterable of Fraction
        Rational multipliers.

    Returns
    -------
    (ok, bound, reason)
        ``ok`` is True when the certificate is valid; ``bound = sum lambda_k c_k`` exactly (pu);
        ``reason`` says what failed ("" when ok).

    Examples
    --------
    >>> Q = np.array([[1.0]]); A = np.array([[[1.0]]]); c = np.array([2.0])
    >>> verify_certificate(Q, A, c, [Fraction(3, 2)])[:2]
    (True, Fraction(3, 1))
    >>> verify_certificate(Q, A, c, [Fraction(1)])[0]  # S = 0 is not positive definite
    False
    """
    lam = [Fraction(v) for v in multipliers]
    A_exact = A if isinstance(A, DyadicArray) else DyadicArray(A)
    m, size = A_exact.shape[0], A_exact.shape[1]
    if len(lam) != m:
        return False, Fraction(0), "wrong number of multipliers"
    denominator = 1
    for v in lam:
        denominator = math.lcm(denominator, v.denominator)
    weights = [int(v * denominator) for v in lam]
    c_exact = DyadicArray(np.asarray(c, dtype=float))
    bound = Fraction(sum(weights[k] * v for (k,), v in c_exact.entries),
                     denominator << c_exact.exponent)
    if any(w < 0 for w in weights):
        return False, bound, "a multiplier is negative"
    Q_exact = DyadicArray(Q)
    exponent = max(A_exact.exponent, Q_exact.exponent)
    # S * denominator * 2^exponent, in integers
    S = [[0] * size for _ in range(size)]
    for (k, r, col), v in A_exact.rescaled(exponent):
        w = weights[k]
        if w:
            S[r][col] += w * v
    for (r, col), v in Q_exact.rescaled(exponent):
        S[r][col] -= denominator * v
    minors = leading_minors(S)
    if len(minors) < size or minors[-1] <= 0:
        return False, bound, f"leading minor {len(minors)} of S is not positive"
    return True, bound, ""


@dataclass(frozen=True)
class SideResult:
    """One side (``max`` or ``min`` of ``P_ei``) of a regional bound.

    Attributes
    ----------
    side : str
        ``"max"``: ``value`` bounds ``max P_ei`` from above; ``"min"``: ``value`` bounds
        ``min P_ei`` from below.
    value : float or None
        The verified bound (pu), rounded outward; None when unverified.
    float_value : float
        The solver's bound (pu), unverified.
    feasible_value : float
        ``P_ei`` at the feasible state found (pu): ``<= max`` resp. ``>= min``.
    E, delta : numpy.ndarray
        That feasible state: EMFs (pu), absolute angles (rad).
    eigenvalue_ratio : float
        ``lambda_2 / lambda_1`` of the relaxation's primal matrix ``X``.
    verified : bool
        Whether the bound was verified in exact arithmetic.
    reason : str
        Why not ("" when verified).
    certificate : Certificate or None
        The exact certificate.
    timings : dict
        Seconds spent in ``solve``, ``verify`` and ``lower``.
    """

    side: str
    value: float | None
    float_value: float
    feasible_value: float
    E: np.ndarray
    delta: np.ndarray
    eigenvalue_ratio: float
    verified: bool
    reason: str
    certificate: Certificate | None
    timings: dict = field(default_factory=dict)


@dataclass(frozen=True)
class RegionalResult:
    """Regional bound of one node.

    Attributes
    ----------
    index, bus : int
        Node index and case bus number.
    theta : float
        The angle bound (rad).
    P_ref : float
        ``P_ei^r`` (pu).
    upper, lower : SideResult
        Bounds on ``max P_ei`` and ``min P_ei``.
    C_region : float or None
        Verified ``sup |P_ei^r - P_ei|`` upper bound on the region (pu), None if unverified.
    C_region_lower : float
        A value of ``|P_ei^r - P_ei|`` attained by a feasible state (pu).
    verified : bool
        Both sides verified.
    reason : str
        Why not ("" when verified).
    """

    index: int
    bus: int
    theta: float
    P_ref: float
    upper: SideResult
    lower: SideResult
    C_region: float | None
    C_region_lower: float
    verified: bool
    reason: str

    @property
    def gap(self) -> float | None:
        """``C_region - C_region_lower`` (pu), None when unverified."""
        return None if self.C_region is None else self.C_region - self.C_region_lower

    @property
    def eigenvalue_ratio(self) -> float:
        """``lambda_2 / lambda_1`` of ``X`` on the side that determines ``C_region``."""
        up = self.upper.float_value - self.P_ref
        down = self.P_ref - self.lower.float_value
        return self.upper.eigenvalue_ratio if up >= down else self.lower.eigenvalue_ratio

    @property
    def maximiser(self) -> tuple[np.ndarray, np.ndarray]:
        """The feasible state attaining ``C_region_lower``: EMFs (pu), angles (rad)."""
        up = self.upper.feasible_value - self.P_ref
        down = self.P_ref - self.lower.feasible_value
        side = self.upper if up >= down else self.lower
        return side.E, side.delta


def _angle_spread_ok(phi: np.ndarray, fixed: np.ndarray, theta: float) -> bool:
    values = np.concatenate([phi[~fixed], np.zeros(1) if fixed.any() else np.zeros(0)])
    return bool(values.max() - values.min() <= theta)


def _project(model: QuadraticModel, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A feasible state near the coordinates ``x`` (clip EMFs, shrink the angle spread)."""
    p = model.problem
    E, delta = model.to_state(x)
    E = np.clip(np.where(E > 0, E, p.E_ref), p.E_min, p.E_max)
    phi = np.angle(np.exp(1j * (delta - p.delta_ref)))
    free = ~p.fixed
    if p.fixed.any():
        centre = 0.0
    else:
        # centre on the circular mean so that wrapping does not split the cluster
        centre = float(np.angle(np.sum(np.exp(1j * phi))))
        phi = np.angle(np.exp(1j * (phi - centre)))
        centre = 0.5 * (phi.max() + phi.min())
    values = phi[free]
    spread = max(values.max(), centre) - min(values.min(), centre) if p.fixed.any() else (
        values.max() - values.min())
    limit = model.theta * (1 - 1e-9)
    if spread > limit:
        phi = centre + (phi - centre) * (limit / spread)
    phi[p.fixed] = 0.0
    return E, p.delta_ref + phi


def feasible_extremum(model: QuadraticModel, i: int, sign: float,
                      starts: Iterable[tuple[np.ndarray, np.ndarray]]) -> tuple[float, np.ndarray,
                                                                                  np.ndarray]:
    """Locally extremise ``sign * P_ei`` over the feasible set from feasible starting states.

    Returns the best feasible value of ``P_ei`` (pu) found and its state (EMFs in pu, absolute
    angles in rad), evaluated through the network equations. Feasibility (EMF box and pairwise
    angle bound) is checked on the returned state, not assumed from the optimiser.
    """
    p = model.problem
    free = np.flatnonzero(~p.fixed)
    var_E = free[p.E_max[free] > p.E_min[free]]
    nf, ne = len(free), len(var_E)
    theta = model.theta * (1 - 1e-9)
    G, B = p.G, p.B

    def unpack(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        delta = p.delta_ref.copy()
        delta[free] += z[:nf]
        E = p.E_ref.copy()
        E[free] = p.E_min[free]
        E[var_E] = z[nf:]
        return E, delta

    def objective(z: np.ndarray) -> tuple[float, np.ndarray]:
        E, delta = unpack(z)
        d = delta[i] - delta
        cs, sn = np.cos(d), np.sin(d)
        gc = G[i] * cs + B[i] * sn
        gs = -G[i] * sn + B[i] * cs
        P = E[i] * np.dot(E, gc)  # includes E_i^2 G_ii
        dP_ddelta = E[i] * E * (-gs)  # d/d delta_j for j != i
        dP_ddelta[i] = E[i] * (np.dot(E, gs) - E[i] * gs[i])
        dP_dE = E[i] * gc
        dP_dE[i] = np.dot(E, gc) + E[i] * G[i, i]
        grad = np.concatenate([dP_ddelta[free], dP_dE[var_E]])
        return -sign * float(P), -sign * grad

    rows = []
    for a in range(nf):
        for b in range(a + 1, nf):
            r = np.zeros(nf + ne)
            r[a], r[b] = 1.0, -1.0
            rows.extend((r, -r))
    bounds = [(-theta, theta) if p.fixed.any() else (-math.pi, math.pi)] * nf
    bounds += [(p.E_min[k], p.E_max[k]) for k in var_E]
    constraints = []
    if rows:
        R = np.array(rows)
        constraints = [{"type": "ineq", "fun": lambda z, R=R: theta - R @ z,
                        "jac": lambda z, R=R: -R}]
    best = (-math.inf, p.E_ref, p.delta_ref)
    for E0, delta0 in starts:
        candidates = [(E0, delta0)]
        z0 = np.concatenate([(delta0 - p.delta_ref)[free], E0[var_E]])
        try:
            res = minimize(objective, z0, jac=True, method="SLSQP", bounds=bounds,
                           constraints=constraints, options={"maxiter": 200, "ftol": 1e-12})
            candidates.append(unpack(res.x))
        except (ValueError, np.linalg.LinAlgError):  # pragma: no cover - optimiser failure
            pass
        for E, delta in candidates:
            E = np.clip(E, p.E_min, p.E_max)
            phi = delta - p.delta_ref
            if not _angle_spread_ok(phi, p.fixed, model.theta):
                continue
            value = sign * float(p.electrical_power(E, delta)[i])
            if value > best[0]:
                best = (value, E, delta)
    return sign * best[0], best[1], best[2]


def _lower(model: QuadraticModel, i: int, sign: float, x_lead: np.ndarray,
           relaxed: float) -> tuple[float, np.ndarray, np.ndarray]:
    """Feasible extremum: the projected leading eigenvector, refined locally unless it already
    matches the relaxation's value (relative 1e-7)."""
    p = model.problem
    E, delta = _project(model, x_lead)
    value = float(p.electrical_power(E, delta)[i])
    if abs(relaxed - value) <= 1e-7 * max(1.0, abs(relaxed)):
        return value, E, delta
    starts = [(E, delta), (p.E_ref.copy(), p.delta_ref.copy())]
    return feasible_extremum(model, i, sign, starts)


class RegionalSolver:
    """The SDP of one constraint set, built once (DPP) and re-solved for each ``Q_i``.

    Parameters
    ----------
    model : QuadraticModel
        The constraint set (network, EMF box, angle bound).

    Examples
    --------
    >>> from toolkit.cases import load_case
    >>> from toolkit.network import operating_point
    >>> from toolkit.bounds.problem import bound_problem
    >>> from toolkit.bounds.formulation import quadratic_model
    >>> p = bound_problem(operating_point(load_case("wscc9")))
    >>> s = RegionalSolver(quadratic_model(p, np.radians(30)))
    >>> r = s.side(0, "max")
    >>> r.verified and r.value >= r.feasible_value
    True
    """

    def __init__(self, model: QuadraticModel) -> None:
        start = time.perf_counter()
        self.model = model
        N, m = model.size, len(model.c)
        self._Q = cp.Parameter((N, N), symmetric=True)
        self._lam = cp.Variable(m, nonneg=True)
        flat = model.A.reshape(m, N * N).T  # (N*N, m)
        S = cp.reshape(flat @ self._lam, (N, N), order="C") - self._Q
        self._psd = (S + S.T) / 2 >> 0
        self._problem = cp.Problem(cp.Minimize(model.c @ self._lam), [self._psd])
        self.A_exact = DyadicArray(model.A)
        self.formulation_time = time.perf_counter() - start

    def solve_float(self, Q: np.ndarray) -> tuple[str, np.ndarray, np.ndarray, float]:
        """Solve for ``Q``: (status, multipliers, primal matrix X, bound)."""
        self._Q.value = _sym(Q)
        self._problem.solve(solver=cp.CLARABEL)
        lam = self._lam.value
        X = self._psd.dual_value
        value = self._problem.value
        return self._problem.status, lam, X, float(value) if value is not None else math.nan

    def side(self, i: int, side: str, lower_bound: bool = True) -> SideResult:
        """Bound ``max P_ei`` (``side="max"``) or ``min P_ei`` (``side="min"``) of node ``i``."""
        model = self.model
        sign = 1.0 if side == "max" else -1.0
        Q = sign * model.power_form(i)
        t0 = time.perf_counter()
        status, lam, X, value = self.solve_float(Q)
        t1 = time.perf_counter()
        reason, smin = _float_checks(model, Q, status, lam, X, value)
        certificate = None
        if not reason:
            certificate, reason = _certify(model, self.A_exact, Q, lam, smin)
        t2 = time.perf_counter()
        if X is not None and np.all(np.isfinite(X)):
            w, V = np.linalg.eigh(_sym(X))
            ratio = float(w[-2] / w[-1]) if len(w) > 1 and w[-1] > 0 else math.nan
            x_lead = V[:, -1] * math.sqrt(max(w[-1], 0.0))
        else:
            ratio, x_lead = math.nan, model.to_coordinates(model.problem.E_ref,
                                                           model.problem.delta_ref)
        if lower_bound:
            feasible, E, delta = _lower(model, i, sign, x_lead, sign * value)
        else:
            feasible, E, delta = math.nan, model.problem.E_ref, model.problem.delta_ref
        t3 = time.perf_counter()
        if certificate is not None:
            bound = round_up(certificate.bound) if sign > 0 else -round_up(certificate.bound)
        else:
            bound = None
        return SideResult(side, bound, sign * value, feasible, E, delta, ratio,
                          certificate is not None, reason, certificate,
                          {"solve": t1 - t0, "verify": t2 - t1, "lower": t3 - t2})

    def node(self, i: int) -> RegionalResult:
        """Both sides of node ``i`` and the regional bound ``C_region``."""
        p = self.model.problem
        P_ref = float(p.P_ref[i])
        up, down = self.side(i, "max"), self.side(i, "min")
        lower = max(up.feasible_value - P_ref, P_ref - down.feasible_value, 0.0)
        if up.verified and down.verified:
            # exact: max(U - P_ref, P_ref - L) with U = bound(+Q), L = -bound(-Q)
            ref = Fraction(P_ref)
            exact = max(up.certificate.bound - ref, ref + down.certificate.bound)
            C, reason = round_up(exact), ""
        else:
            C = None
            reason = "; ".join(f"{s.side} side: {s.reason}" for s in (up, down) if s.reason)
        return RegionalResult(int(i), p.buses[i], self.model.theta, P_ref, up, down, C,
                              round_down(Fraction(lower)) if lower > 0 else 0.0,
                              C is not None, reason)


def _sym(a: np.ndarray) -> np.ndarray:
    return (a + a.T) / 2.0


def _scale(Q: np.ndarray) -> float:
    return max(1.0, float(np.max(np.abs(Q))))


def _float_checks(model: QuadraticModel, Q: np.ndarray, status: str, lam: np.ndarray | None,
                  X: np.ndarray | None, value: float) -> tuple[str, float]:
    """The floating-point checks of a solution: (reason or "", lambda_min(S))."""
    if status not in STATUS_OK:
        return f"solver status {status}", math.nan
    if lam is None or X is None or not math.isfinite(value):
        return "solver returned no solution", math.nan
    scale = _scale(Q) * max(1.0, float(np.max(np.abs(lam))))
    if lam.min() < -RESIDUAL_TOL * scale:
        return f"negative multiplier {lam.min():.3g}", math.nan
    S = np.tensordot(lam, model.A, axes=1) - Q
    smin = float(np.linalg.eigvalsh(_sym(S))[0])
    if smin < -RESIDUAL_TOL * scale:
        return f"lambda_min(S) = {smin:.3g} < 0", smin
    primal = float(np.sum(Q * X))
    dual = float(model.c @ lam)
    if abs(dual - primal) > GAP_TOL * max(1.0, abs(dual)):
        return f"duality gap {dual - primal:.3g}", smin
    return "", smin


def _certify(model: QuadraticModel, A_exact: DyadicArray, Q: np.ndarray,
             lam: np.ndarray, smin: float) -> tuple[Certificate | None, str]:
    """Round, pad and verify the multipliers exactly; returns the certificate or the reason."""
    base = [dyadic(max(float(v), 0.0), BITS) for v in lam]
    reason = ""
    for factor in ETA_FACTORS:
        eta_float = factor * (max(0.0, -smin) + 1e-10 * _scale(Q))
        eta = dyadic(eta_float, BITS) or Fraction(1, 1 << BITS)
        padded = [v + eta if pad else v for v, pad in zip(base, model.pad, strict=True)]
        ok, bound, reason = verify_certificate(Q, A_exact, model.c, padded)
        if ok:
            return Certificate(tuple(padded), bound, eta, Q.shape[0]), ""
    return None, f"exact verification failed ({reason}) for every padding tried"


def naive_side(model: QuadraticModel, i: int, side: str) -> float:
    """The same float bound by a cvxpy problem rebuilt from scratch (benchmark reference, pu)."""
    sign = 1.0 if side == "max" else -1.0
    Q = sign * model.power_form(i)
    m = len(model.c)
    lam = cp.Variable(m, nonneg=True)
    S = sum(lam[k] * model.A[k] for k in range(m)) - Q
    problem = cp.Problem(cp.Minimize(model.c @ lam), [(S + S.T) / 2 >> 0])
    problem.solve(solver=cp.CLARABEL)
    return sign * float(problem.value)


def regional_bounds(problem: BoundProblem, theta_deg: float,
                    progress: Callable[[Iterable[int]], Iterable[int]] | None = None
                    ) -> list[RegionalResult]:
    """Regional bounds of every controlled node for ``|delta_ij - delta_ij^r| <= Theta``.

    Parameters
    ----------
    problem : BoundProblem
        Network, EMF box and reference state.
    theta_deg : float
        ``Theta`` in degrees, ``0 < Theta < 180``.
    progress : callable, optional
        Wraps the iterable of node indices (e.g. ``rich.progress.track``).
    """
    theta = check_theta(theta_deg)
    solver = RegionalSolver(quadratic_model(problem, theta))
    nodes: Iterable[int] = [int(i) for i in problem.controlled]
    if progress is not None:
        nodes = progress(nodes)
    return [solver.node(i) for i in nodes]
