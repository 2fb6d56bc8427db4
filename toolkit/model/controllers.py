"""The paper's local controllers as casadi expressions, elementwise over machines.

Per machine i, with the error states ``x1 = delta_d - delta`` (rad) and ``x2 = -omega`` (rad/s)
and ``s = x1 + tau x2`` (rad, ``tau = M_i/D_i`` in s):

``P_m = P_m^d + k1 x1 + k2 x2 + C_hat g(s) + dP_hat``

with the adaptive laws ``dC_hat/dt = |s|`` while ``C_hat < C_max`` and 0 once it reaches it (the
projection of eqn 13, whose printed form lost the dot and the absolute value), and
``d(dP_hat)/dt = s`` (eqn 14, whose printed form lost the dot). Because ``C_hat`` only grows, the
projection is exactly ``C_hat = min(c, C_max)`` with ``dc/dt = |s|``, ``c(t0) = C_hat(t0) <
C_max``: the state is ``c`` (named ``c_hat``) and the gain applied is ``min(c, C_max)``. This form
has no switching in the right-hand side, so sensitivities with respect to ``C_max`` are exact. The
function g is

- ``primitive``: ``sign(s)`` (eqn 8);
- ``adaptive``: ``s / (|s| + epsilon exp(-beta (t - t_reset)))`` (eqn 23 with the positive sign
  the proof needs; the printed leading minus would make dV/dt positive), ``t_reset`` being the time
  the fault clears;
- ``none``: no control, ``P_m = P_m^d`` and no adaptive states;
- ``stabiliser``: a conventional speed-feedback stabiliser as a baseline, ``P_m = P_m^d - K omega``
  (``K`` in pu s/rad on the system base, from ``k_stab`` in pu power per pu speed on the machine
  base: a governor with droop 1/k_stab), no adaptive states.

With limits on, ``P_m`` is clipped to ``[pm_min, pm_max_ratio P_m0]``. Every expression is
elementwise: machine i's power reads only machine i's angle, speed and adaptive states (a test
checks the Jacobian's sparsity).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from toolkit.errors import InputError

CONTROLS = ("none", "primitive", "adaptive", "stabiliser")
"""The controller kinds."""


@dataclass(frozen=True)
class ControlSymbols:
    """The per-machine controller parameters as casadi column vectors (one entry per machine)."""

    tau: ca.SX
    delta_d: ca.SX
    pm_d: ca.SX
    pm0: ca.SX
    k1: ca.SX
    k2: ca.SX
    epsilon: ca.SX
    beta: ca.SX
    c_max: ca.SX
    pm_min: ca.SX
    pm_max_ratio: ca.SX
    limits: ca.SX
    k_stab: ca.SX
    t_reset: ca.SX


def check_control(kind: str) -> str:
    """Return ``kind`` if it is a known controller, else raise :class:`InputError`."""
    if kind not in CONTROLS:
        raise InputError(f"unknown control {kind!r} (known: {', '.join(CONTROLS)})")
    return kind


def sliding_variable(delta: ca.SX, omega: ca.SX, par: ControlSymbols) -> ca.SX:
    """``s = x1 + (M/D) x2 = (delta_d - delta) - tau omega``, rad."""
    return (par.delta_d - delta) - par.tau * omega


def switching_function(kind: str, s: ca.SX, t: ca.SX, par: ControlSymbols) -> ca.SX:
    """The function g of the controller (dimensionless, in [-1, 1])."""
    if kind == "primitive":
        return ca.sign(s)
    if kind == "adaptive":
        return s / (ca.fabs(s) + par.epsilon * ca.exp(-par.beta * (t - par.t_reset)))
    raise InputError(f"control {kind!r} has no switching function")


def mechanical_power(
    kind: str,
    delta: ca.SX,
    omega: ca.SX,
    c_hat: ca.SX | None,
    dp_hat: ca.SX | None,
    t: ca.SX,
    par: ControlSymbols,
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Mechanical powers and the adaptive laws.

    Parameters
    ----------
    kind : str
        ``none``, ``primitive``, ``adaptive`` or ``stabiliser``.
    delta, omega : casadi.SX
        Rotor angles (rad, synchronous frame) and speed deviations (rad/s), one per machine.
    c_hat, dp_hat : casadi.SX or None
        Adaptive gain integral c (the gain applied is ``min(c, C_max)``) and mismatch estimate
        dP_hat (pu), None for ``none``.
    t : casadi.SX
        Time, s.
    par : ControlSymbols
        The parameters.

    Returns
    -------
    pm : casadi.SX
        Mechanical powers after the limits, pu.
    dc_hat, ddp_hat : casadi.SX
        Time derivatives of c and dP_hat, pu/s (empty for ``none``).
    """
    check_control(kind)
    if kind == "none":
        return par.pm_d, ca.SX(0, 1), ca.SX(0, 1)
    if kind == "stabiliser":
        raw = par.pm_d - par.k_stab * omega
        clipped = ca.fmin(ca.fmax(raw, par.pm_min), par.pm_max_ratio * par.pm0)
        return par.limits * clipped + (1 - par.limits) * raw, ca.SX(0, 1), ca.SX(0, 1)
    x1 = par.delta_d - delta
    x2 = -omega
    s = sliding_variable(delta, omega, par)
    g = switching_function(kind, s, t, par)
    gain = ca.fmin(c_hat, par.c_max)  # the projection of eqn 13 (C_hat is nondecreasing)
    raw = par.pm_d + par.k1 * x1 + par.k2 * x2 + gain * g + dp_hat
    upper = par.pm_max_ratio * par.pm0
    clipped = ca.fmin(ca.fmax(raw, par.pm_min), upper)
    pm = par.limits * clipped + (1 - par.limits) * raw
    return pm, ca.fabs(s), s
