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

With limits on, ``P_m`` is clipped to ``[pm_min, pm_max_ratio P_m0]``. With limits and
``anti_windup`` on, the adaptation integrates conditionally: with ``u`` the demanded power (the
unsaturated law above), both adaptive laws are multiplied by the weight ``w = 0`` while the demand
is saturated and adapting would deepen the saturation, ``(u >= pm_max_ratio P_m0 and s > 0) or
(u <= pm_min and s < 0)`` (``C_hat g(s)`` has the sign of ``s`` and grows with ``C_hat``, and
``dP_hat`` grows when ``s > 0``), and ``w = 1`` otherwise (the paper's laws). It is on by
default, with the limits (the paper's loop is ``anti_windup=False``: the laws integrate while
saturated); the theorem covers neither the limits nor the rule (proof obligations
``saturation-*``). Without limits it has no effect.
Every expression is elementwise: machine i's power reads only machine i's angle, speed and
adaptive states (a test checks the Jacobian's sparsity).

:class:`Controller` is the controller as a block of the closed loop
(:mod:`toolkit.model.blocks`): its adaptive states, its parameters (the declarations of
:mod:`toolkit.model.parameters` where they exist), the equations above with the metrics
(:data:`~toolkit.model.closed_loop.QUADRATURES`) and the initialisation from the equilibrium.

Examples
--------
>>> [var.name for var in Controller("adaptive").states(None)]
['c_hat', 'dp_hat']
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields

import casadi as ca
import numpy as np

from toolkit.errors import InputError
from toolkit.model.blocks import Block, Equilibrium, Init, Layout, Var
from toolkit.model.parameters import PARAMETERS_BY_NAME, PLANT_PARAMETERS
from toolkit.network.operating_point import OperatingPoint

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
    anti_windup: ca.SX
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


def demanded_power(
    kind: str,
    delta: ca.SX,
    omega: ca.SX,
    c_hat: ca.SX | None,
    dp_hat: ca.SX | None,
    t: ca.SX,
    par: ControlSymbols,
) -> ca.SX:
    """The demanded mechanical power ``u`` before the limits (pu): the control law itself.

    ``P_m^d`` for ``none``, ``P_m^d - K omega`` for ``stabiliser``, and
    ``P_m^d + k1 x1 + k2 x2 + min(c, C_max) g(s) + dP_hat`` for the paper's controllers.
    """
    check_control(kind)
    if kind == "none":
        return par.pm_d
    if kind == "stabiliser":
        return par.pm_d - par.k_stab * omega
    x1 = par.delta_d - delta
    x2 = -omega
    s = sliding_variable(delta, omega, par)
    g = switching_function(kind, s, t, par)
    gain = ca.fmin(c_hat, par.c_max)  # the projection of eqn 13 (C_hat is nondecreasing)
    return par.pm_d + par.k1 * x1 + par.k2 * x2 + gain * g + dp_hat


def demand_excess(raw: ca.SX, par: ControlSymbols) -> ca.SX:
    """How far the demand ``raw`` lies beyond the limits, squared, summed over machines (pu^2):
    ``max(u - pm_max_ratio P_m0, 0)^2 + max(pm_min - u, 0)^2`` (0 inside the limits, whether or
    not they are on: with the limits on it is what they clip)."""
    upper = par.pm_max_ratio * par.pm0
    return ca.sum1(ca.fmax(raw - upper, 0) ** 2 + ca.fmax(par.pm_min - raw, 0) ** 2)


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
        Time derivatives of c and dP_hat, pu/s (empty for ``none``): ``w |s|`` and ``w s`` with
        the adaptation weight of :func:`adaptation_weight` (1 unless limits and anti-windup are
        on and the demand is saturated in the direction adaptation would deepen).
    """
    check_control(kind)
    raw = demanded_power(kind, delta, omega, c_hat, dp_hat, t, par)
    if kind == "none":
        return raw, ca.SX(0, 1), ca.SX(0, 1)
    if kind == "stabiliser":
        clipped = ca.fmin(ca.fmax(raw, par.pm_min), par.pm_max_ratio * par.pm0)
        return par.limits * clipped + (1 - par.limits) * raw, ca.SX(0, 1), ca.SX(0, 1)
    s = sliding_variable(delta, omega, par)
    upper = par.pm_max_ratio * par.pm0
    clipped = ca.fmin(ca.fmax(raw, par.pm_min), upper)
    pm = par.limits * clipped + (1 - par.limits) * raw
    w = adaptation_weight(raw, s, upper, par)
    return pm, w * ca.fabs(s), w * s


def adaptation_weight(raw: ca.SX, s: ca.SX, upper: ca.SX, par: ControlSymbols) -> ca.SX:
    """The conditional-integration weight ``w`` in {0, 1} of the adaptive laws (elementwise).

    ``w = 0`` where limits and anti-windup are both on and the demand ``raw`` is saturated in
    the direction adapting would deepen: ``raw >= upper`` with ``s > 0`` (``C_hat g(s)`` and
    ``dP_hat`` would grow) or ``raw <= pm_min`` with ``s < 0``; ``w = 1`` elsewhere. With either
    switch off, ``w`` is exactly 1.
    """
    deepening = ca.logic_or(ca.logic_and(raw >= upper, s > 0),
                            ca.logic_and(raw <= par.pm_min, s < 0))
    return 1 - par.limits * par.anti_windup * deepening


_PLANT = {p.name: p for p in PLANT_PARAMETERS}


@dataclass(frozen=True)
class ControllerEquations:
    """What :meth:`Controller.equations` returns.

    Attributes
    ----------
    pm : casadi.SX
        Mechanical powers of the dynamic machines, pu.
    ode : list of casadi.SX
        Time derivatives of the controller's states (``dc/dt``, ``d dP_hat/dt``; empty without).
    s : casadi.SX
        The sliding variable, rad.
    quad : casadi.SX
        Integrands of the metrics: ``sum_i x1_i^2`` (rad^2), ``sum_i |P_mi - P_mi0|`` (pu),
        ``sum_i (P_mi - P_mi0)^2`` (pu^2) and the demand's squared excess beyond the limits
        (:func:`demand_excess`, pu^2).
    """

    pm: ca.SX
    ode: list[ca.SX]
    s: ca.SX
    quad: ca.SX


class Controller(Block):
    """One of the :data:`CONTROLS` as a block, with the P_m limits and the metrics.

    Parameters
    ----------
    kind : str
        ``none``, ``primitive``, ``adaptive`` or ``stabiliser``.
    """

    def __init__(self, kind: str) -> None:
        self.name = check_control(kind)

    @property
    def adaptive(self) -> bool:
        """Whether the controller has the adaptive states ``c_hat`` and ``dp_hat``."""
        return self.name in ("primitive", "adaptive")

    def states(self, layout: Layout) -> tuple[Var, ...]:
        if not self.adaptive:
            return ()
        return (Var("c_hat", "pu", "Adaptive gain integral c (the gain applied is "
                    "min(c, C_max))."),
                Var("dp_hat", "pu", "Mismatch estimate dP_hat."))

    def parameters(self, layout: Layout) -> tuple[Var, ...]:
        declared = {**_PLANT, **PARAMETERS_BY_NAME}
        return (
            *(Var.of(declared[name]) for name in ("tau", "delta_d", "pm_d")),
            Var("pm0", "pu", "Pre-fault mechanical power P_m0 (reference of the upper limit and "
                "of the effort metric)."),
            *(Var.of(declared[name]) for name in ("k1", "k2", "epsilon", "beta", "c_max",
                                                    "pm_min", "pm_max_ratio")),
            Var("limits", "1", "1 with the mechanical power limits on, else 0."),
            Var("anti_windup", "1", "1 with conditional integration of the adaptive laws while "
                "the demand is saturated (acts only with the limits on), else 0."),
            Var("k_stab", "pu s/rad", "Speed-feedback gain of the stabiliser on the system base "
                "(from the declared k_stab)."),
            Var("t_reset", "s", "Reset time of the smoothing layer (the fault clearing).", "one"),
        )

    def equations(
        self, v: Mapping[str, ca.SX], t: ca.SX, delta: ca.SX, omega: ca.SX
    ) -> ControllerEquations:
        """The controller's equations from its symbols, time (s) and the rotor's states."""
        par = ControlSymbols(**{f.name: v[f.name] for f in fields(ControlSymbols)})
        pm, dc_hat, s = mechanical_power(self.name, delta, omega, v.get("c_hat"),
                                         v.get("dp_hat"), t, par)
        ode = [dc_hat, s] if self.adaptive else []
        if not self.adaptive:
            s = (par.delta_d - delta) - par.tau * omega
        x1 = par.delta_d - delta
        raw = demanded_power(self.name, delta, omega, v.get("c_hat"), v.get("dp_hat"), t, par)
        quad = ca.vertcat(ca.sum1(x1**2), ca.sum1(ca.fabs(pm - par.pm0)),
                          ca.sum1((pm - par.pm0)**2), demand_excess(raw, par))
        return ControllerEquations(pm, ode, s, quad)

    def initialise(
        self,
        op: OperatingPoint,
        eq: Equilibrium,
        values: Mapping[str, np.ndarray],
        limits: bool,
        delta_d: np.ndarray | None = None,
        pm_d: np.ndarray | None = None,
        tau: np.ndarray | None = None,
        anti_windup: bool = True,
    ) -> Init:
        """The controller's values at the equilibrium.

        Parameters
        ----------
        op : OperatingPoint
            The operating point.
        eq : Equilibrium
            The machine model's equilibrium (angles, rad; P_m0, pu).
        values : mapping of str to numpy.ndarray
            :func:`~toolkit.model.parameters.controller_values`.
        limits : bool
            Mechanical power limits on.
        delta_d, pm_d, tau : numpy.ndarray, optional
            Desired angles (rad; delta0 by default), powers (pu; P_m0) and M/D (s; the case's).
        anti_windup : bool
            Conditional integration of the adaptive laws while saturated (module docstring; on
            by default, acting only with ``limits``).

        Raises
        ------
        InputError
            When a controller needs M/D and a machine has D = 0.
        """
        case = op.case
        dyn = case.dynamic
        if tau is None:
            if self.name in ("none", "stabiliser"):
                with np.errstate(divide="ignore", invalid="ignore"):
                    tau = np.where(case.D[dyn] > 0, case.M[dyn] / np.where(case.D[dyn] > 0,
                                                                            case.D[dyn], 1), 0.0)
            else:
                tau = case.M_over_D()[dyn]
        p: dict[str, np.ndarray | float] = {"tau": np.asarray(tau, dtype=float)}
        p["delta_d"] = eq.delta0 if delta_d is None else np.asarray(delta_d, dtype=float)
        p["pm_d"] = eq.pm0 if pm_d is None else np.asarray(pm_d, dtype=float)
        p["pm0"] = eq.pm0
        for name in ("k1", "k2", "epsilon", "beta", "c_max", "pm_min", "pm_max_ratio"):
            p[name] = values[name]
        p["limits"] = 1.0 if limits else 0.0
        p["anti_windup"] = 1.0 if anti_windup else 0.0
        scale = np.array([m.mva_base / case.base_mva for m in case.machines])[dyn]
        p["k_stab"] = values["k_stab"] * scale / (2 * np.pi * case.f_hz)
        x = {"c_hat": values["c_hat0"], "dp_hat": values["dp_hat0"]} if self.adaptive else {}
        return Init(x=x, p=p)
