"""An independent implementation of the classical closed loop with scipy's solve_ivp.

Written separately from :mod:`toolkit.model` and :mod:`toolkit.simulation`: it takes only the
reduced networks of the operating point (``op.reduce(state)``) and the case's M and D, and writes
the swing equations and the paper's controllers directly in numpy. The tests compare the casadi
simulation against it; the benchmark times it.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp


def _power(Y: np.ndarray, E: np.ndarray, delta: np.ndarray) -> np.ndarray:
    v = E * np.exp(1j * delta)
    return np.real(v * np.conj(Y @ v))


GAMMA = 1.0 + 1.0 / np.sqrt(2.0)
"""ROS2's gamma (Verwer, Spee, Blom and Hundsdorfer 1999)."""


def _power_jacobian(Y: np.ndarray, E: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """d P_e / d delta (n x n) of ``_power``: P_ei = sum_j E_i E_j (G_ij cos d_ij + B_ij sin
    d_ij), d_ij = delta_i - delta_j."""
    d = delta[:, None] - delta[None, :]
    A = np.outer(E, E) * (Y.real * np.sin(d) - Y.imag * np.cos(d))
    np.fill_diagonal(A, 0.0)
    return A - np.diag(A.sum(axis=1))


def reference_run(
    op,
    scenario,
    t_end: float,
    t_eval: np.ndarray,
    control: str = "none",
    k1: float = 1.0,
    k2: float = 1.0,
    epsilon: float = 0.1,
    beta: float = 0.2,
    c_max: float = 10.0,
    limits: bool = True,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    method: str = "DOP853",
    anti_windup: bool = False,
    step: float | None = None,
    scheme: str = "ros2",
) -> dict[str, np.ndarray]:
    """Simulate the classical model (no infinite bus) through a scenario with solve_ivp.

    ``anti_windup`` (with ``limits``) stops both adaptive laws while the unclipped demand is at or
    beyond a limit and s pushes it further (u >= 1.05 P_m0 with s > 0, u <= 0 with s < 0).
    Its right-hand side switches: give ``step`` (s) to integrate in fixed steps of ``step``
    from each segment's start (the last one shortened) instead of solve_ivp; the samples
    ``t_eval`` must then lie on that grid. ``scheme``: ``ros2``, the two-stage Rosenbrock
    method (W = I - gamma h J with the Jacobian written out below at the step's start, with the
    switches - the anti-windup weight, the projection's ``C_hat < C_max``, the primitive's
    sign(s) - where they are there; each stage's right-hand side evaluating the switches where
    it is), or ``rk4``, classical RK4 (every stage evaluating the switches where it falls).

    Returns the sample times ``t`` (s), ``delta`` (rad, N x n), ``omega`` (rad/s) and ``pm`` (pu).
    """
    case = op.case
    n = len(case.machines)
    M, D = case.M, case.D
    tau = case.M / case.D if control != "none" else np.zeros(n)
    E, d0, pm0 = op.E, op.delta0, op.Pm0
    times = [0.0, *[t for t in scenario.breakpoints if 0 < t < t_end], t_end]
    clears = sorted(e.at for e in scenario.events if type(e).__name__ == "ClearFault")
    upper = 1.05 * pm0

    def layer(t, t_reset):
        return epsilon * np.exp(-beta * (t - t_reset))

    def demand(t, delta, omega, c_hat, dp_hat, t_reset, sign=None):
        x1, x2 = d0 - delta, -omega
        s = x1 + tau * x2
        if control == "primitive":
            g = np.sign(s) if sign is None else sign
        else:
            g = s / (np.abs(s) + layer(t, t_reset))
        return pm0 + k1 * x1 + k2 * x2 + np.minimum(c_hat, c_max) * g + dp_hat

    def pm_of(t, delta, omega, c_hat, dp_hat, t_reset, sign=None):
        if control == "none":
            return pm0.copy()
        pm = demand(t, delta, omega, c_hat, dp_hat, t_reset, sign)
        return np.clip(pm, 0.0, upper) if limits else pm

    def switches(t, y, t_reset):
        """(w, C_hat < C_max, sign(s)) at (t, y): the anti-windup weight, the projection and
        the primitive's sign."""
        delta, omega, c_hat, dp_hat = y[:n], y[n:2 * n], y[2 * n:3 * n], y[3 * n:]
        s = (d0 - delta) - tau * omega
        w = np.ones(n)
        if anti_windup and limits:
            u = demand(t, delta, omega, c_hat, dp_hat, t_reset)
            w = np.where(((u >= upper) & (s > 0)) | ((u <= 0.0) & (s < 0)), 0.0, 1.0)
        return w, c_hat < c_max, np.sign(s)

    y = np.concatenate([d0, np.zeros(n), np.zeros(n), np.zeros(n)])
    out_t, out_y = [], []
    for a, b in zip(times[:-1], times[1:], strict=True):
        Y = op.reduce(scenario.state_at(a)).Y
        t_reset = max((c for c in clears if c <= a), default=0.0)

        def rhs(t, y, held=None, Y=Y, t_reset=t_reset):
            w, below, sign = switches(t, y, t_reset) if held is None else held
            delta, omega, c_hat, dp_hat = y[:n], y[n:2 * n], y[2 * n:3 * n], y[3 * n:]
            pm = pm_of(t, delta, omega, c_hat, dp_hat, t_reset, sign)
            domega = (pm - _power(Y, E, delta) - D * omega) / M
            if control == "none":
                return np.concatenate([omega, domega, np.zeros(2 * n)])
            s = (d0 - delta) - tau * omega
            # the projection of eqn 13 stops C_hat at C_max: the law applies min(C_hat, C_max)
            dc = np.where(below, np.abs(s), 0.0)
            return np.concatenate([omega, domega, w * dc, w * s])

        def jacobian(t, y, held, Y=Y, t_reset=t_reset):
            """d rhs/dy (4n x 4n) and d rhs/dt with the switches at the values ``held`` (their
            derivatives are zero)."""
            w, below, sign = held
            delta, omega, c_hat, dp_hat = y[:n], y[n:2 * n], y[2 * n:3 * n], y[3 * n:]
            J, ft = np.zeros((4 * n, 4 * n)), np.zeros(4 * n)
            J[:n, n:2 * n] = np.eye(n)
            dpm = np.zeros((n, 4))  # d P_m / d (delta, omega, c_hat, dp_hat), per machine
            dpm_t = np.zeros(n)
            if control != "none":
                s = (d0 - delta) - tau * omega
                if control == "primitive":
                    g, slope, g_t = sign, np.zeros(n), np.zeros(n)
                else:
                    eta = layer(t, t_reset)
                    g = s / (np.abs(s) + eta)
                    slope = eta / (np.abs(s) + eta) ** 2  # dg/ds
                    g_t = beta * eta * s / (np.abs(s) + eta) ** 2  # dg/dt
                gain = np.minimum(c_hat, c_max)
                du = np.column_stack([-k1 - gain * slope, -k2 - gain * slope * tau,
                                      np.where(c_hat < c_max, g, 0.0), np.ones(n)])
                du_t = gain * g_t
                if limits:
                    u = demand(t, delta, omega, c_hat, dp_hat, t_reset, sign)
                    inside = ((u > 0.0) & (u < upper))[:, None]
                    du, du_t = du * inside, du_t * inside[:, 0]
                dpm, dpm_t = du, du_t
                ds = np.column_stack([-np.ones(n), -tau])  # d s / d (delta, omega)
                for k, rows in enumerate((slice(2 * n, 3 * n), slice(3 * n, 4 * n))):
                    factor = w * (np.where(below, np.sign(s), 0.0) if k == 0 else 1.0)
                    J[rows, :n] = np.diag(factor * ds[:, 0])
                    J[rows, n:2 * n] = np.diag(factor * ds[:, 1])
            J[n:2 * n, :n] = (np.diag(dpm[:, 0]) - _power_jacobian(Y, E, delta)) / M[:, None]
            J[n:2 * n, n:2 * n] = np.diag((dpm[:, 1] - D) / M)
            J[n:2 * n, 2 * n:3 * n] = np.diag(dpm[:, 2] / M)
            J[n:2 * n, 3 * n:] = np.diag(dpm[:, 3] / M)
            ft[n:2 * n] = dpm_t / M
            return J, ft

        last = b == times[-1]
        keep = t_eval[(t_eval >= a) & ((t_eval <= b) if last else (t_eval < b))]
        if step is None:
            grid = np.union1d(keep, [b])
            sol = solve_ivp(rhs, (a, b), y, method=method, rtol=rtol, atol=atol, t_eval=grid)
            chosen = np.isin(sol.t, keep)
            out_t.append(sol.t[chosen])
            out_y.append(sol.y[:, chosen])
            y = sol.y[:, -1]
        else:
            full = int(round((b - a) / step))
            times_k = [a + k * step for k in range(full + 1)]
            if b - times_k[-1] > 1e-9 * step:
                times_k.append(b)
            states = [y]
            for t0, t1 in zip(times_k[:-1], times_k[1:], strict=True):
                h = t1 - t0
                if scheme == "rk4":
                    f1 = rhs(t0, y)
                    f2 = rhs(t0 + h / 2, y + h / 2 * f1)
                    f3 = rhs(t0 + h / 2, y + h / 2 * f2)
                    f4 = rhs(t0 + h, y + h * f3)
                    y = y + h / 6 * (f1 + 2 * f2 + 2 * f3 + f4)
                else:
                    J, ft = jacobian(t0, y, switches(t0, y, t_reset))
                    W = np.eye(y.size) - GAMMA * h * J
                    q1 = np.linalg.solve(W, rhs(t0, y) + GAMMA * h * ft)
                    q2 = np.linalg.solve(W, rhs(t0 + h, y + h * q1) - 2 * q1 - GAMMA * h * ft)
                    y = y + h / 2 * (3 * q1 + q2)
                states.append(y)
            grid_t = np.array(times_k)
            index = [int(np.argmin(np.abs(grid_t - tk))) for tk in keep]
            assert all(abs(grid_t[i] - tk) < 1e-9 for i, tk in zip(index, keep, strict=True))
            out_t.append(keep)
            out_y.append(np.column_stack([states[i] for i in index]) if index
                         else np.zeros((y.size, 0)))
    t = np.concatenate(out_t)
    Yall = np.concatenate(out_y, axis=1)
    delta, omega = Yall[:n].T, Yall[n:2 * n].T
    c_hat, dp_hat = Yall[2 * n:3 * n].T, Yall[3 * n:].T
    pm = np.array([
        pm_of(tk, delta[k], omega[k], c_hat[k], dp_hat[k],
              max((c for c in clears if c <= tk), default=0.0))
        for k, tk in enumerate(t)
    ])
    return {"t": t, "delta": delta, "omega": omega, "pm": pm}
