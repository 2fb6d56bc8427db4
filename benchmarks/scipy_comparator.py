"""The strongest scipy implementation of the classical adaptive closed loop, for the benchmark.

The comparator of the simulation speed goal (issue 11): grac's run against scipy at **equal
accuracy**. Written from the reduced networks of the operating point (``op.reduce(state)``) and
the case's M and D, independently of :mod:`toolkit.model`, and tuned the way a careful scipy user
would tune it:

- a vectorised numpy right-hand side in real arithmetic: the products ``E_i E_j G_ij`` and
  ``E_i E_j B_ij`` of each segment's network are precomputed, so that the electrical power is two
  small matrix-vector products, ``P_e = a (G a - B b) + b (G b + B a)`` with ``a = E cos(delta)``,
  ``b = E sin(delta)``;
- the analytic Jacobian of the whole right-hand side (network, controller with its smoothed g,
  adaptive laws, P_m limits), dense and written into a preallocated array;
- the run cut at the events, one integration per segment with that segment's network;
- per method, the loosest tolerance whose trajectory stays within the accuracy target of a tight
  reference (:func:`loosest_tolerances`), over rtol and the ratio atol/rtol; LSODA both through
  ``solve_ivp`` and through ``odeint`` (the same ODEPACK solver, driven from Fortran instead of
  step by step from Python), DOP853 (explicit, no Jacobian) and Radau.

The model is the one grac simulates with ``control="adaptive"`` and its defaults: classical
machines on the Kron-reduced network (no infinite bus), per machine
``s = (delta_d - delta) - (M/D) omega``, ``g = s / (|s| + epsilon exp(-beta (t - t_reset)))``
(``t_reset`` the clearing time, 0 before it),
``P_m = clip(P_m0 + k1 x1 + k2 x2 + min(c, C_max) g + dP, pm_min, pm_max_ratio P_m0)``,
``dc/dt = |s|``, ``d(dP)/dt = s``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from scipy.integrate import odeint, solve_ivp

TARGET_DEG = 0.01
"""The accuracy target: largest angle error of any machine at any sample, degrees."""

METHODS = ("LSODA", "LSODA-odeint", "DOP853", "Radau")
"""The methods compared: ``solve_ivp``'s LSODA, DOP853 and Radau, and ``odeint`` (LSODA)."""

RTOLS = (1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 1e-9,
         1e-10)
"""Relative tolerances tried, loosest first."""

ATOL_RATIOS = (1.0, 1e-1, 1e-2, 1e-3)
"""atol / rtol tried (the states, rad, rad/s and pu, are of order 0.1 to 10)."""


@dataclass(frozen=True)
class _Segment:
    t0: float
    t1: float
    G: np.ndarray  # E_i E_j G_ij, pu
    B: np.ndarray  # E_i E_j B_ij, pu
    W: np.ndarray  # [[G, -B], [B, G]]: (G a - B b, B a + G b) in one product
    t_reset: float


class AdaptiveLoop:
    """The classical adaptive closed loop of a scenario as numpy functions for scipy.

    Parameters
    ----------
    op : OperatingPoint
        The pre-fault operating point (its reduced networks, E, delta0 and P_m0).
    scenario : Scenario
        The disturbance (events cut the run).
    t_end : float
        End of the run, s.
    k1, k2, epsilon, beta, c_max, pm_min, pm_max_ratio : float
        The controller's parameters (grac's defaults; pu/rad, pu s/rad, rad, 1/s, pu, pu, -).
    """

    def __init__(self, op, scenario, t_end: float, k1: float = 1.0, k2: float = 1.0,
                 epsilon: float = 0.1, beta: float = 0.2, c_max: float = 10.0,
                 pm_min: float = 0.0, pm_max_ratio: float = 1.05) -> None:
        case = op.case
        if len(case.dynamic) != len(case.machines):
            raise ValueError("the comparator has no infinite bus")
        n = len(case.machines)
        self.n = n
        self.M, self.D = np.asarray(case.M, float), np.asarray(case.D, float)
        self.tau = self.M / self.D
        self.E, self.d0, self.pm0 = (np.asarray(v, float) for v in (op.E, op.delta0, op.Pm0))
        self.k1, self.k2, self.epsilon, self.beta = k1, k2, epsilon, beta
        self.c_max, self.pm_min, self.upper = c_max, pm_min, pm_max_ratio * self.pm0
        self.t_end = float(t_end)
        times = [0.0, *sorted(t for t in scenario.breakpoints if 0 < t < t_end), self.t_end]
        clears = sorted(e.at for e in scenario.events if type(e).__name__ == "ClearFault")
        EE = np.outer(self.E, self.E)
        self.segments = []
        for a, b in zip(times[:-1], times[1:], strict=True):
            Y = op.reduce(scenario.state_at(a)).Y
            G, B = EE * Y.real, EE * Y.imag
            self.segments.append(_Segment(a, b, G, B, np.block([[G, -B], [B, G]]),
                                          max((c for c in clears if c <= a), default=0.0)))
        self.y0 = np.concatenate([self.d0, np.zeros(3 * n)])
        self._inv_m = 1.0 / self.M
        self._jac = np.zeros((4 * n, 4 * n))
        self._diag = np.arange(n)
        self._jac[self._diag, n + self._diag] = 1.0  # d(delta)/dt = omega
        self._jac[3 * n + self._diag, self._diag] = -1.0  # d(dP)/dt = s
        self._jac[3 * n + self._diag, n + self._diag] = -self.tau

    # -- the model -------------------------------------------------------------------------

    def rhs(self, t, y, seg):
        """dy/dt of ``y = (delta, omega, c, dP)`` in segment ``seg``."""
        n = self.n
        delta, omega = y[:n], y[n:2 * n]
        x1 = self.d0 - delta
        s = x1 - self.tau * omega
        g = s / (np.abs(s) + self.epsilon * np.exp(-self.beta * (t - seg.t_reset)))
        raw = self.pm0 + self.k1 * x1 - self.k2 * omega + np.minimum(y[2 * n:3 * n],
                                                                     self.c_max) * g + y[3 * n:]
        pm = np.minimum(np.maximum(raw, self.pm_min), self.upper)
        cs, sn = np.cos(delta), np.sin(delta)
        w = seg.W @ np.concatenate([cs, sn])
        pe = cs * w[:n] + sn * w[n:]
        out = np.empty(4 * n)
        out[:n] = omega
        out[n:2 * n] = (pm - pe - self.D * omega) * self._inv_m
        out[2 * n:3 * n] = np.abs(s)
        out[3 * n:] = s
        return out

    def jacobian(self, t, y, seg):
        """The analytic Jacobian of :meth:`rhs` (dense, 4n x 4n; one array, overwritten on the
        next call)."""
        n, i = self.n, self._diag
        delta, omega, c = y[:n], y[n:2 * n], y[2 * n:3 * n]
        x1 = self.d0 - delta
        s = x1 - self.tau * omega
        e = self.epsilon * np.exp(-self.beta * (t - seg.t_reset))
        den = np.abs(s) + e
        g = s / den
        gain = np.minimum(c, self.c_max)
        raw = self.pm0 + self.k1 * x1 - self.k2 * omega + gain * g + y[3 * n:]
        active = (raw > self.pm_min) & (raw < self.upper)
        gain_dg = np.where(active, gain * e / den**2, 0.0)  # C_hat dg/ds where P_m is not held
        # electrical power: dPe_i/d delta_j = E_i E_j (G_ij sin d_ij - B_ij cos d_ij), j != i
        d_ij = delta[:, None] - delta[None, :]
        K = seg.G * np.sin(d_ij) - seg.B * np.cos(d_ij)
        K[i, i] = 0.0
        K[i, i] = -K.sum(axis=1)
        J = self._jac
        inv_m = self._inv_m
        J[n:2 * n, :n] = K * -inv_m[:, None]
        J[n + i, i] += (np.where(active, -self.k1, 0.0) - gain_dg) * inv_m
        J[n + i, n + i] = (np.where(active, -self.k2, 0.0) - gain_dg * self.tau - self.D) * inv_m
        J[n + i, 2 * n + i] = np.where(active & (c < self.c_max), g, 0.0) * inv_m
        J[n + i, 3 * n + i] = np.where(active, inv_m, 0.0)
        sign = np.sign(s)
        J[2 * n + i, i] = -sign
        J[2 * n + i, n + i] = -sign * self.tau
        return J

    # -- runs ------------------------------------------------------------------------------

    def run(self, t_eval: np.ndarray, method: str, rtol: float, atol: float) -> np.ndarray:
        """The angles (rad, len(t_eval) x n) at the sample times, integrated with ``method``.

        Raises
        ------
        RuntimeError
            If scipy reports a failure.
        """
        n = self.n
        y = self.y0.copy()
        out = []
        for k, seg in enumerate(self.segments):
            last = k == len(self.segments) - 1
            keep = t_eval[(t_eval >= seg.t0) & ((t_eval <= seg.t1) if last else (t_eval < seg.t1))]
            if method == "LSODA-odeint":
                grid = np.union1d(keep, [seg.t0, seg.t1])
                ys, info = odeint(self.rhs, y, grid, args=(seg,), Dfun=self.jacobian,
                                  rtol=rtol, atol=atol, tfirst=True, full_output=True,
                                  mxstep=100000)
                if info["message"] != "Integration successful.":
                    raise RuntimeError(f"odeint failed: {info['message']}")
                out.append(ys[np.isin(grid, keep), :n])
                y = ys[-1]
            else:
                options = {} if method == "DOP853" else {"jac": self.jacobian}
                sol = solve_ivp(self.rhs, (seg.t0, seg.t1), y, method=method, rtol=rtol,
                                atol=atol, t_eval=np.union1d(keep, [seg.t1]), args=(seg,),
                                **options)
                if sol.status != 0:
                    raise RuntimeError(f"solve_ivp {method} failed: {sol.message}")
                chosen = np.isin(sol.t, keep)
                out.append(sol.y[:n, chosen].T)
                y = sol.y[:, -1]
        return np.vstack(out)


def error_deg(delta: np.ndarray, reference: np.ndarray) -> float:
    """Largest angle error of any machine at any sample, degrees."""
    return float(np.rad2deg(np.abs(delta - reference).max()))


@dataclass(frozen=True)
class Choice:
    """A method at a tolerance meeting the target."""

    method: str
    rtol: float
    atol: float
    error_deg: float
    seconds: float = float("nan")  # median wall time per run, s (nan until timed)


def loosest_tolerances(loop: AdaptiveLoop, t_eval: np.ndarray, reference: np.ndarray,
                       methods=METHODS, target_deg: float = TARGET_DEG) -> list[Choice]:
    """Per method and atol/rtol ratio of :data:`ATOL_RATIOS`, the loosest rtol of :data:`RTOLS`
    whose run stays within ``target_deg`` of ``reference`` (rad, at ``t_eval``).

    The rtols are tried loosest first and the first that meets the target is kept (the error is
    not monotonic in the tolerance: a looser one can meet it where a tighter one does not).
    Failed runs count as not meeting it.
    """
    chosen = []
    for method in methods:
        for ratio in ATOL_RATIOS:
            for rtol in RTOLS:
                atol = float(f"{rtol * ratio:.3g}")  # 3e-06, not 3.0000000000000004e-06
                try:
                    delta = loop.run(t_eval, method, rtol, atol)
                except RuntimeError:
                    continue
                err = error_deg(delta, reference)
                if err <= target_deg:
                    chosen.append(Choice(method, rtol, atol, err))
                    break
    return chosen


def median_seconds(loop: AdaptiveLoop, t_eval: np.ndarray, choice: Choice,
                   repeats: int = 5) -> float:
    """Median wall time of one run at ``choice``'s tolerances (after one untimed run), s."""
    loop.run(t_eval, choice.method, choice.rtol, choice.atol)
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        loop.run(t_eval, choice.method, choice.rtol, choice.atol)
        samples.append(time.perf_counter() - start)
    return float(np.median(samples))


def fastest_per_method(loop: AdaptiveLoop, t_eval: np.ndarray, candidates: list[Choice],
                       repeats: int = 5) -> list[Choice]:
    """Per method, the fastest of its candidates (each timed once, the winner then over
    ``repeats`` runs), with its median time; fastest method first."""
    best: dict[str, tuple[float, Choice]] = {}
    for choice in candidates:
        start = time.perf_counter()
        loop.run(t_eval, choice.method, choice.rtol, choice.atol)
        seconds = time.perf_counter() - start
        if choice.method not in best or seconds < best[choice.method][0]:
            best[choice.method] = (seconds, choice)
    out = []
    for method, (_, choice) in best.items():
        runs = repeats if method != "DOP853" else max(1, min(repeats, 2))
        out.append(replace(choice, seconds=median_seconds(loop, t_eval, choice, runs)))
    return sorted(out, key=lambda c: c.seconds)
