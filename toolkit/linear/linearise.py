"""Exact linearisation of the closed-loop model (the one casadi definition) at an equilibrium.

The Jacobians of the ODE, the algebraic equations and the outputs with respect to the states,
the algebraic variables and the inputs are taken symbolically by casadi from the model that the
simulation integrates (:func:`toolkit.model.closed_loop.build_model`) and evaluated at the
equilibrium. A model with algebraic network equations ``0 = g(x, z, u)`` (two-axis) is reduced to
state-space form exactly: ``A = f_x - f_z g_z^{-1} g_x`` (and likewise B, C, D).

Inputs, per dynamic machine: the mechanical power set-point ``Pm_ref_<bus>`` (the controller's
P_m^d, pu) and a disturbance ``P_dist_<bus>`` (pu), an electrical power drawn at the machine
(it enters the swing equation as ``-P_dist / M``). Outputs: ``delta_<bus>`` (rad), ``omega_<bus>``
(rad/s) and ``Pe_<bus>`` (pu).

The controls compared:

- ``none``: constant mechanical power;
- ``linear``: the linear part of the paper's control, ``k1 x1 + k2 x2`` with the ``dP_hat``
  integrator (``d(dP_hat)/dt = s``), the robust term left out (C_hat frozen at 0);
- ``adaptive``: the paper's smoothed control with C_hat frozen at a value and g linearised at a
  stated smoothing level ``eta = epsilon e^(-beta (t - t_reset))``: ``g'(0) = 1 / eta``, so the
  robust term acts as a linear feedback ``(C_hat / eta) s``. The gain grows without bound as the
  layer closes (``eta -> 0``), where g tends to sign(s) and no linearisation exists: the modes then
  describe the control only while the layer is still ``eta`` wide. C_hat is frozen because its law
  ``dC_hat/dt = |s|`` is not differentiable at the equilibrium ``s = 0``;
- ``stabiliser``: a conventional speed-feedback stabiliser ``P_m = P_m^d - K omega`` as a baseline.

Mechanical power limits are off: at the equilibrium they are inactive, and their kinks have no
derivative.

Large systems. Above :data:`LARGE_N` dynamic machines the classical model is not differentiated
through casadi (its N^2 scalar network graph costs 1.3 s at N = 100 and grows as about N^1.6) but
written analytically, A from :func:`toolkit.linear.structured.structured_state_matrix` (equal to
the casadi Jacobian to 1e-12 relative, a test checks it at N = 10 and 20) and B, C, D from the
swing equation (``P_dist`` and ``Pm_ref`` enter each speed equation as -1/M and 1/M, the outputs
are the angles, the speeds and ``Pe = K delta`` with K the synchronising-power matrix, D = 0).
:meth:`LinearModel.modes` then returns the :data:`LARGE_COUNT` least damped electromechanical
modes (:func:`toolkit.modal.sparse.least_damped_modes`, every eigenvalue by dense QR and the
eigenvectors of only those modes by structured inverse iteration; about 6 s at N = 1000 against
the dense all-mode analysis' O((2N)^3) with eigenvectors) instead of every mode. The two-axis model
and every system up to :data:`LARGE_N` machines keep the casadi linearisation and the all-mode
analysis; ``method="casadi"`` or ``"structured"`` forces one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import control as ct
import numpy as np

from toolkit.errors import InputError
from toolkit.linear.controls import CONTROLS
from toolkit.linear.structured import StructuredStateMatrix, structured_state_matrix
from toolkit.modal.modes import ModalAnalysis, modal_analysis
from toolkit.model.closed_loop import closed_loop
from toolkit.network.operating_point import OperatingPoint

MODEL_CONTROL = {"none": "none", "linear": "adaptive", "adaptive": "adaptive",
                 "stabiliser": "stabiliser"}
#: largest |dx/dt| accepted at the point of linearisation (it must be an equilibrium)
EQUILIBRIUM_TOL = 1e-7
#: above this many dynamic machines the classical model is linearised analytically and only the
#: least damped modes are computed (module docstring): at N = 100 the casadi path takes 1.3 s
#: and the all-mode analysis 0.03 s, so nothing is lost below; above, the casadi path grows as
#: about N^1.6 and a list of every one of the 2N modes stops being readable
LARGE_N = 100
#: how many least damped electromechanical modes :meth:`LinearModel.modes` returns above LARGE_N
LARGE_COUNT = 20
#: the linearisation methods: ``auto`` picks ``structured`` for the classical model above LARGE_N
METHODS = ("auto", "casadi", "structured")


@dataclass(frozen=True)
class LinearModel:
    """A linearised closed loop.

    Attributes
    ----------
    system : control.StateSpace
        ``dx/dt = A x + B u``, ``y = C x + D u`` with named states, inputs and outputs (SI units
        of the signals: rad, rad/s, pu, s).
    state_machine : tuple of int or None
        Bus of the machine each state belongs to.
    control, model : str
        Which control and machine model.
    eta : float or None
        Smoothing level (rad) at which g was linearised (adaptive only).
    c_hat : numpy.ndarray or None
        The frozen C_hat values (pu), adaptive only.
    residual : float
        max |dx/dt| at the point of linearisation (an equilibrium: ~0).
    structured : StructuredStateMatrix or None
        The analytic state matrix when the structured method built the model (large N,
        classical), else None.
    """

    system: ct.StateSpace
    state_machine: tuple[int | None, ...]
    control: str
    model: str
    eta: float | None
    c_hat: np.ndarray | None
    residual: float
    structured: StructuredStateMatrix | None = None

    @property
    def A(self) -> np.ndarray:
        """State matrix, 1/s."""
        return np.asarray(self.system.A)

    @property
    def large(self) -> bool:
        """Whether :meth:`modes` reports only the least damped modes (the structured method)."""
        return self.structured is not None

    def modes(self, count: int | None = None) -> ModalAnalysis:
        """Eigenvalues, damping and participation factors of A.

        Every mode (dense eigen-analysis) when the model was linearised through casadi (up to
        :data:`LARGE_N` machines, or the two-axis model). For the structured (large) model the
        ``count`` (default :data:`LARGE_COUNT`) least damped electromechanical modes, ascending
        frequency, each with its residual checked, and ``eigenvalues`` holding every eigenvalue of
        A; fewer modes when fewer exist (e.g. a control that overdamps the swings). ``count`` is
        ignored on the all-mode path.
        """
        if self.structured is None:
            return modal_analysis(self.A, self.system.state_labels, self.state_machine)
        from toolkit.modal.sparse import least_damped_modes

        result = least_damped_modes(self.structured, count=LARGE_COUNT if count is None else count,
                                    require_count=False)
        return result.analysis()


def _structured_linearise(op: OperatingPoint, control: str, c_hat: float | np.ndarray | None,
                          eta: float | None, parameters: dict) -> LinearModel:
    """The classical model's linearisation written analytically (module docstring)."""
    from toolkit.model.parameters import controller_values

    structured = structured_state_matrix(op, control, c_hat=c_hat, eta=eta, **parameters)
    case = op.case
    dyn = case.dynamic
    n = structured.n_machines
    M = case.M[dyn]
    A = structured.dense()
    B = np.zeros((structured.n_states, 2 * n))
    speed = np.arange(n) + structured.row * n
    B[speed, np.arange(n)] = 1.0 / M  # Pm_ref
    B[speed, n + np.arange(n)] = -1.0 / M  # P_dist
    C = np.zeros((3 * n, structured.n_states))
    C[np.arange(n), np.arange(n) + structured.column * n] = 1.0  # delta
    C[n + np.arange(n), speed] = 1.0  # omega
    C[2 * n:, structured.column * n + np.arange(n)] = -structured.coupling * M[:, None]  # Pe = K
    D = np.zeros((3 * n, 2 * n))
    buses = [str(b) for b, d in zip(case.buses, dyn, strict=True) if d]
    level = chat_value = None
    if control == "adaptive":
        values = controller_values(n, **parameters)
        chat_value = np.broadcast_to(np.asarray(values["c_max"] if c_hat is None else c_hat,
                                                dtype=float), (n,)).copy()
        level = float(np.max(values["epsilon"])) if eta is None else float(eta)
    system = ct.ss(A, B, C, D, states=list(structured.state_names),
                   inputs=[f"Pm_ref_{b}" for b in buses] + [f"P_dist_{b}" for b in buses],
                   outputs=([f"delta_{b}" for b in buses] + [f"omega_{b}" for b in buses]
                            + [f"Pe_{b}" for b in buses]),
                   name=f"{case.name}_classical_{control}")
    return LinearModel(
        system=system, state_machine=structured.state_machine, control=control,
        model="classical", eta=level, c_hat=chat_value, residual=structured.residual,
        structured=structured,
    )


def _bus_of(name: str) -> int | None:
    tail = name.rsplit("_", 1)[-1]
    return int(tail) if tail.isdigit() else None


def linearise(
    op: OperatingPoint,
    control: str = "none",
    model: str = "classical",
    c_hat: float | np.ndarray | None = None,
    eta: float | None = None,
    method: str = "auto",
    **parameters: float | np.ndarray,
) -> LinearModel:
    """Linearise the closed loop of an operating point (intact network) exactly.

    Parameters
    ----------
    op : OperatingPoint
        The operating point (an equilibrium of every control: x1 = x2 = 0).
    control : str
        ``none``, ``linear``, ``adaptive`` or ``stabiliser``.
    model : str
        ``classical`` or ``two-axis``.
    c_hat : float or array, optional
        Frozen C_hat (pu) for ``adaptive``; the controller's ``c_max`` by default.
    eta : float, optional
        Smoothing level (rad) for ``adaptive``; the controller's ``epsilon`` by default.
    method : str
        ``auto`` (``structured`` for the classical model above :data:`LARGE_N` dynamic machines,
        else ``casadi``), ``casadi`` or ``structured`` (classical model only).
    **parameters
        Controller parameters (k1, k2, epsilon, beta, c_max, k_stab, ...).
    """
    if control not in CONTROLS:
        raise InputError(f"unknown control {control!r} (known: {', '.join(CONTROLS)})")
    if method not in METHODS:
        raise InputError(f"unknown linearisation method {method!r} (known: {', '.join(METHODS)})")
    if method == "structured" and model != "classical":
        raise InputError(f"the structured linearisation is of the classical model, not {model}")
    if method == "structured" or (method == "auto" and model == "classical"
                                  and int(op.case.dynamic.sum()) > LARGE_N):
        return _structured_linearise(op, control, c_hat, eta, parameters)
    loop = closed_loop(op, model=model, control=MODEL_CONTROL[control], limits=False,
                       **parameters)
    sym = loop.model
    x0, z0 = loop.x0.copy(), loop.z0.copy()
    p = loop.parameters(None, t_reset=0.0)
    t_value = 0.0
    frozen = np.zeros(sym.x.numel(), dtype=bool)
    chat_value = level = None
    if MODEL_CONTROL[control] == "adaptive":
        chat_slice = sym.x_blocks["c_hat"]
        frozen[chat_slice] = True
        n = chat_slice.stop - chat_slice.start
        if control == "linear":
            chat_value = np.zeros(n)
        else:
            chat_value = np.broadcast_to(
                np.asarray(loop.controller["c_max"] if c_hat is None else c_hat, dtype=float),
                (n,)).copy()
            if not (np.all(np.isfinite(chat_value)) and np.all(chat_value >= 0)):
                raise InputError(f"the frozen adaptive gain C_hat must be a finite number >= 0 pu "
                                 f"(got {c_hat})")
            epsilon = loop.controller["epsilon"]
            level = float(np.max(epsilon)) if eta is None else float(eta)
            if not (math.isfinite(level) and level > 0):
                raise InputError(f"the smoothing level eta must be a finite number > 0 rad "
                                 f"(got {level})")
            # set the smoothing layer to eta at t = t_reset: epsilon := eta
            p = loop.set(p, "epsilon", level)
        x0[chat_slice] = chat_value
    if "p_dist" not in sym.p_blocks:
        raise InputError("the model has no disturbance input")
    inputs = [sym.p_blocks["pm_d"], sym.p_blocks["p_dist"]]
    input_index = np.concatenate([np.arange(s.start, s.stop) for s in inputs])
    dyn = [str(b) for b in sym.dynamic_buses]
    input_names = [f"Pm_ref_{b}" for b in dyn] + [f"P_dist_{b}" for b in dyn]
    outputs = ca.vertcat(
        ca.vertcat(*(sym.outputs["delta"][k] for k, b in enumerate(sym.buses)
                     if b in sym.dynamic_buses)),
        ca.vertcat(*(sym.outputs["omega"][k] for k, b in enumerate(sym.buses)
                     if b in sym.dynamic_buses)),
        sym.outputs["Pe"],
    )
    output_names = ([f"delta_{b}" for b in dyn] + [f"omega_{b}" for b in dyn]
                    + [f"Pe_{b}" for b in dyn])
    jac = ca.Function(
        "jacobians", [sym.t, sym.x, sym.z, sym.p],
        [sym.ode, ca.jacobian(sym.ode, sym.x), ca.jacobian(sym.ode, sym.z),
         ca.jacobian(sym.ode, sym.p), ca.jacobian(sym.alg, sym.x), ca.jacobian(sym.alg, sym.z),
         ca.jacobian(sym.alg, sym.p), ca.jacobian(outputs, sym.x), ca.jacobian(outputs, sym.z),
         ca.jacobian(outputs, sym.p)],
    )
    values = [np.array(v) for v in jac(t_value, x0, z0, p)]
    ode, fx, fz, fp, gx, gz, gp, hx, hz, hp = values
    keep = ~frozen
    residual = float(np.max(np.abs(ode.ravel()[keep]))) if keep.any() else 0.0
    if residual > EQUILIBRIUM_TOL:
        raise InputError(
            f"the operating point is not an equilibrium of the {model} model with {control} "
            f"control (max |dx/dt| = {residual:.2e})"
        )
    fu, gu, hu = fp[:, input_index], gp[:, input_index], hp[:, input_index]
    if sym.z.numel():
        # exact elimination of the algebraic variables: z = -g_z^{-1} (g_x x + g_u u)
        solve = np.linalg.solve
        Zx, Zu = -solve(gz, gx), -solve(gz, gu)
        A, B = fx + fz @ Zx, fu + fz @ Zu
        C, D = hx + hz @ Zx, hu + hz @ Zu
    else:
        A, B, C, D = fx, fu, hx, hu
    A, B, C = A[np.ix_(keep, keep)], B[keep], C[:, keep]
    states = [name for name, k in zip(sym.x_names, keep, strict=True) if k]
    system = ct.ss(A, B, C, D, states=states, inputs=input_names, outputs=output_names,
                   name=f"{op.case.name}_{model}_{control}")
    return LinearModel(
        system=system,
        state_machine=tuple(_bus_of(s) for s in states),
        control=control,
        model=model,
        eta=level,
        c_hat=chat_value if control == "adaptive" else None,
        residual=residual,
    )
