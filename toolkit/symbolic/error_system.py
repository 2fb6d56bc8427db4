"""The closed-loop error system of one machine, derived from the swing model and the control.

This is the network-free, per-machine view used by the proofs. The interconnection enters only
through the value ``f`` of :math:`f_i = P_{gi}^r - P_{gi}` (pu), treated as an unknown bounded
input, and the shaping function only through its value ``g`` (dimensionless).

Units: angles in rad, speeds in rad/s, powers in pu, :math:`M_i` in pu s^2/rad, :math:`D_i` in
pu s/rad, :math:`k_{1i}` in pu/rad, :math:`k_{2i}` in pu s/rad, so :math:`M_i/D_i` is in s.

The derivation (:func:`derived_error_rhs`) works in plant coordinates: it writes the swing
equation (3) with the mechanical power (7), then substitutes the error coordinates (5), the
equilibrium relations and the definitions (10). Nothing here copies the printed eqn 9; the
printed form is :func:`printed_error_rhs`, kept separately so that the two can be compared.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import sympy as sp

__all__ = [
    "Symbols",
    "SYM",
    "plant_rhs",
    "control_mechanical_power",
    "derived_error_rhs",
    "printed_error_rhs",
    "matrices",
    "lyapunov_matrix",
    "switching_variable",
    "lambdified_error_rhs",
    "lyapunov_derivative",
    "quadratic_form",
]


@dataclass(frozen=True)
class Symbols:
    """The symbols of one machine (all real; the physical constants positive)."""

    M: sp.Symbol = sp.Symbol("M_i", positive=True)
    D: sp.Symbol = sp.Symbol("D_i", positive=True)
    k1: sp.Symbol = sp.Symbol("k_1i", real=True)
    k2: sp.Symbol = sp.Symbol("k_2i", real=True)
    x1: sp.Symbol = sp.Symbol("x_1i", real=True)
    x2: sp.Symbol = sp.Symbol("x_2i", real=True)
    delta: sp.Symbol = sp.Symbol("delta_i", real=True)
    omega: sp.Symbol = sp.Symbol("omega_i", real=True)
    delta_d: sp.Symbol = sp.Symbol("delta_i^d", real=True)
    Pm: sp.Symbol = sp.Symbol("P_mi", real=True)
    Pm_d: sp.Symbol = sp.Symbol("P_mi^d", real=True)
    Pm_r: sp.Symbol = sp.Symbol("P_mi^r", real=True)
    Pg: sp.Symbol = sp.Symbol("P_gi", real=True)
    Pg_r: sp.Symbol = sp.Symbol("P_gi^r", real=True)
    f: sp.Symbol = sp.Symbol("f_i", real=True)
    g: sp.Symbol = sp.Symbol("g_i", real=True)
    C_hat: sp.Symbol = sp.Symbol("Chat_i", real=True)
    C: sp.Symbol = sp.Symbol("C_i", real=True)
    C_max: sp.Symbol = sp.Symbol("C_imax", real=True)
    dP_hat: sp.Symbol = sp.Symbol("DeltaPhat_mi", real=True)
    dP: sp.Symbol = sp.Symbol("DeltaP_mi", real=True)
    psi: sp.Symbol = sp.Symbol("psi_i", real=True)
    phi: sp.Symbol = sp.Symbol("phi_i", real=True)
    d: sp.Symbol = sp.Symbol("d_i", real=True)
    eta: sp.Symbol = sp.Symbol("eta_i", positive=True)  # eps_i * exp(-beta (t - t0))


#: The shared symbols of one machine.
SYM = Symbols()


def plant_rhs(omega: sp.Expr, Pm: sp.Expr, Pg: sp.Expr, M: sp.Expr, D: sp.Expr) -> sp.Matrix:
    """Right-hand side of the swing model (3): ``(d delta/dt, d omega/dt)``.

    Parameters
    ----------
    omega : expr
        Rotor speed deviation (rad/s).
    Pm, Pg : expr
        Mechanical input and electrical output power (pu).
    M, D : expr
        Inertia (pu s^2/rad) and damping (pu s/rad) of the plant.
    """
    return sp.Matrix([omega, (Pm - Pg - D * omega) / M])


def control_mechanical_power(x1: sp.Expr, x2: sp.Expr, C_hat: sp.Expr, g: sp.Expr,
                             dP_hat: sp.Expr, Pm_d: sp.Expr, k1: sp.Expr,
                             k2: sp.Expr) -> sp.Expr:
    """Mechanical power of the control (7), with per-machine gains (pu).

    ``P_m = P_m^d + k1 x1 + k2 x2 + Chat g + DeltaPhat``; equivalently ``u = P_m^d - P_m``
    is eqn 6.
    """
    return Pm_d + k1 * x1 + k2 * x2 + C_hat * g + dP_hat


def derived_error_rhs(S: Symbols = SYM, damping_deviation: sp.Expr = 0,
                      pm_excess: sp.Expr = 0) -> sp.Matrix:
    """Derive ``dx/dt`` of the error system from (3), (5), (7) and the definitions (10).

    Parameters
    ----------
    S : Symbols
        The symbols.
    damping_deviation : expr
        ``d_i``: the plant's damping is ``D_i + d_i`` while the controller uses ``D_i``
        (eqn 27). Zero for the nominal case.
    pm_excess : expr
        ``Delta_i``: the power applied is the law (7) plus ``Delta_i`` (pu), e.g. the saturation
        excess ``sat(u) - u`` of the P_m limits (:mod:`proofs.saturation`). Zero: the law itself.

    Returns
    -------
    sympy.Matrix
        ``(dx1/dt, dx2/dt)`` in terms of ``x1, x2, f, g, Chat, psi`` and the constants.

    Notes
    -----
    Steps: ``x1 = delta^d - delta``, ``x2 = -omega`` (eqn 5, ``omega^d = 0``), so
    ``dx/dt = (-d delta/dt, -d omega/dt)`` with ``delta^d`` constant. The equilibrium gives
    ``P_m^r = P_g^r`` (``omega^r = 0``). Then ``P_g = P_g^r - f`` (definition of ``f``),
    ``P_m^d = P_m^r - DeltaP`` and ``DeltaPhat = psi + DeltaP`` (eqn 10).
    """
    Dp = S.D + damping_deviation
    omega = -S.x2
    Pm = control_mechanical_power(S.x1, S.x2, S.C_hat, S.g, S.dP_hat, S.Pm_d, S.k1, S.k2) \
        + pm_excess
    rhs = plant_rhs(omega, Pm, S.Pg, S.M, Dp)
    xdot = sp.Matrix([-rhs[0], -rhs[1]])
    subs = {
        S.Pg: S.Pg_r - S.f,
        S.Pm_d: S.Pm_r - S.dP,
        S.dP_hat: S.psi + S.dP,
    }
    xdot = xdot.subs(subs).subs(S.Pm_r, S.Pg_r)  # equilibrium of (3) with omega^r = 0
    return xdot.applyfunc(sp.expand)


def matrices(S: Symbols = SYM) -> tuple[sp.Matrix, sp.Matrix]:
    """``A_i`` and ``B_i`` as printed under eqn 9 (per-machine gains)."""
    A = sp.Matrix([[0, 1], [-S.k1 / S.M, -(S.k2 + S.D) / S.M]])
    B = sp.Matrix([0, 1 / S.M])
    return A, B


def printed_error_rhs(S: Symbols = SYM) -> sp.Matrix:
    """The printed eqn 9: ``A x + B f - B Chat g - B psi``."""
    A, B = matrices(S)
    x = sp.Matrix([S.x1, S.x2])
    return (A * x + B * S.f - B * S.C_hat * S.g - B * S.psi).applyfunc(sp.expand)


def lyapunov_matrix(S: Symbols = SYM) -> sp.Matrix:
    """``P_i`` of the proof of Theorem 1."""
    return sp.Matrix([[S.D + S.k2 + S.M / S.D * S.k1, S.M], [S.M, S.M**2 / S.D]])


def switching_variable(S: Symbols = SYM) -> sp.Expr:
    """``s_i = x_1i + (M_i/D_i) x_2i`` (rad), the argument of ``g_i``."""
    return S.x1 + S.M / S.D * S.x2


def lambdified_error_rhs(S: Symbols = SYM) -> Callable[..., tuple[float, float]]:
    """Numeric version of :func:`derived_error_rhs` (nominal damping).

    Returns
    -------
    callable
        ``fn(x1, x2, f, g, C_hat, psi, k1, k2, M, D) -> (dx1/dt, dx2/dt)``.
    """
    args = [S.x1, S.x2, S.f, S.g, S.C_hat, S.psi, S.k1, S.k2, S.M, S.D]
    fn = sp.lambdify(args, list(derived_error_rhs(S)), modules="math")
    return lambda *a: tuple(float(v) for v in fn(*a))


def lyapunov_derivative(xdot: sp.Matrix, C_hat_dot: sp.Expr, dP_hat_dot: sp.Expr,
                        S: Symbols = SYM) -> sp.Expr:
    """``dV_i/dt`` of eqn 16-17 along ``xdot`` for given adaptation rates.

    ``V_i = x^T P_i x / 2 + phi^2 / 2 + psi^2 / 2`` with ``phi = Chat - C``,
    ``psi = DeltaPhat - DeltaP`` (``C``, ``DeltaP`` constant), so
    ``dV_i/dt = x^T P_i xdot + phi dChat/dt + psi dDeltaPhat/dt`` (``P_i`` symmetric).
    """
    x = sp.Matrix([S.x1, S.x2])
    P = lyapunov_matrix(S)
    vx = (sp.Rational(1, 2) * (xdot.T * P * x + x.T * P * xdot))[0, 0]
    return sp.expand(vx + (S.C_hat - S.C) * C_hat_dot + S.psi * dP_hat_dot)


def quadratic_form(Q: sp.Matrix, S: Symbols = SYM) -> sp.Expr:
    """``x^T Q x`` for ``x = (x_1i, x_2i)``."""
    x = sp.Matrix([S.x1, S.x2])
    return sp.expand((x.T * Q * x)[0, 0])
