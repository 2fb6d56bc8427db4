"""Machine models: the classical swing model and the Sauer-Pai two-axis model with IEEE DC1.

Classical (constant EMF |E_i| behind x'_d on the network reduced to the internal nodes):

``d delta/dt = omega``, ``M d omega/dt = P_m - P_e - D omega``,
``P_e = Re(E conj(Y E))`` with ``E = |E| e^{j delta}``.

Two-axis (Sauer and Pai, "Power System Dynamics and Stability", sec. 6.5, stator resistance kept,
stator transients and saturation neglected), per machine on the system base:

``T'_d0 dE'_q/dt = -E'_q - (x_d - x'_d) I_d + E_fd``,
``T'_q0 dE'_d/dt = -E'_d + (x_q - x'_q) I_q``,
``0 = E'_d - V_d - r_a I_d + x'_q I_q``, ``0 = E'_q - V_q - r_a I_q - x'_d I_d``,
``P_e = (V_q + r_a I_q) I_q + (V_d + r_a I_d) I_d`` (air-gap power),

with the machine frame ``V_d + j V_q = V e^{-j(delta - pi/2)}``. The IEEE DC1 exciter (no
saturation):

``T_E dE_fd/dt = -K_E E_fd + V_R``, ``T_F dR_f/dt = -R_f + (K_F/T_F) E_fd``,
``T_A dV_R/dt = -V_R + K_A R_f - (K_A K_F / T_F) E_fd + K_A (V_ref - |V_t|)``,

with a non-windup limit ``V_Rmin <= V_R <= V_Rmax``. A machine without exciter keeps E_fd constant.

Left out, in both models: magnetic saturation (the exciter's S_E and the machine's), governors and
turbines (P_m is the controller's output, or constant), subtransient and stator dynamics, and
frequency dependence of the network. The classical model also leaves out flux decay, saliency and
the exciters. Loads are constant admittances at their power-flow voltage in both models.

Notes on the ne39 exciter data: negative K_E (machines 1, 3, 4, 5 and 8) is a self-excited DC
exciter with its shunt field rheostat set beyond the no-load point; with saturation left out its
open-loop pole ``-K_E/T_E`` is in the right half-plane and only the regulator loop stabilises it.
The steady-state regulator output ``V_R0 = K_E E_fd0`` is then negative and small, well inside the
limits; positive K_E (0.63 and 1) is separately excited. The gains and time constants are in the
usual ranges (K_A 5 to 40, T_A 0.02 to 0.06 s, T_E 0.25 to 1.4 s, K_F 0.03 to 0.09, T_F 0.5 to
1.26 s).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from toolkit.cases.case import Case
from toolkit.errors import InputError
from toolkit.network.operating_point import OperatingPoint
from toolkit.units import impedance_on_system_base

MODELS = ("classical", "two-axis")
"""The machine models."""


def classical_power(
    E: ca.SX, delta: ca.SX, G: ca.SX, B: ca.SX
) -> ca.SX:
    """Electrical power of each internal node, ``Re(V conj(Y V))`` with ``V = E e^{j delta}``, pu.

    Parameters
    ----------
    E : casadi.SX
        EMF magnitudes, pu.
    delta : casadi.SX
        Angles, rad.
    G, B : casadi.SX
        Reduced conductance and susceptance matrices, pu.
    """
    vr = E * ca.cos(delta)
    vi = E * ca.sin(delta)
    ir = ca.mtimes(G, vr) - ca.mtimes(B, vi)
    ii = ca.mtimes(B, vr) + ca.mtimes(G, vi)
    return vr * ir + vi * ii


@dataclass(frozen=True)
class TwoAxisData:
    """Two-axis machine data on the system base, and its equilibrium.

    Attributes
    ----------
    ra, xd, xdp, xq, xqp : numpy.ndarray
        Resistance and reactances, pu (system base).
    Td0, Tq0 : numpy.ndarray
        Open-circuit transient time constants, s.
    delta0 : numpy.ndarray
        Rotor angles (q axis), rad.
    eqp0, edp0, efd0 : numpy.ndarray
        Transient EMFs and field voltage at equilibrium, pu.
    id0, iq0 : numpy.ndarray
        Stator currents, pu.
    pm0 : numpy.ndarray
        Mechanical (air-gap) power at equilibrium, pu.
    """

    ra: np.ndarray
    xd: np.ndarray
    xdp: np.ndarray
    xq: np.ndarray
    xqp: np.ndarray
    Td0: np.ndarray
    Tq0: np.ndarray
    delta0: np.ndarray
    eqp0: np.ndarray
    edp0: np.ndarray
    efd0: np.ndarray
    id0: np.ndarray
    iq0: np.ndarray
    pm0: np.ndarray


def two_axis_data(op: OperatingPoint) -> TwoAxisData:
    """Two-axis data on the system base and the equilibrium from the power flow.

    Raises
    ------
    InputError
        If a machine is an infinite bus or lacks two-axis data.
    """
    case: Case = op.case
    base = case.base_mva
    cols: dict[str, list[float]] = {k: [] for k in ("ra", "xd", "xdp", "xq", "xqp", "Td0", "Tq0")}
    for m in case.machines:
        if m.infinite_bus or not m.has_two_axis_data:
            raise InputError(
                f"the two-axis model needs x_d, x'_d, T'_d0, x_q, x'_q, T'_q0 for every machine; "
                f"the machine at bus {m.bus} has none"
            )

        def sys(z: float, m=m) -> float:
            return float(impedance_on_system_base(z, m.mva_base, base).real)

        cols["ra"].append(sys(m.ra_pu))
        cols["xd"].append(sys(m.xd_pu))
        cols["xdp"].append(sys(m.xdp_pu))
        cols["xq"].append(sys(m.xq_pu))
        cols["xqp"].append(sys(m.xqp_pu))
        cols["Td0"].append(float(m.Tdop_s))
        cols["Tq0"].append(float(m.Tqop_s))
    a = {k: np.array(v) for k, v in cols.items()}
    v = op.terminal_voltage
    i = op.current
    e_q = v + (a["ra"] + 1j * a["xq"]) * i
    delta = np.angle(e_q)
    rot = np.exp(-1j * (delta - np.pi / 2))
    idq = i * rot
    vdq = v * rot
    id0, iq0 = idq.real, idq.imag
    vd, vq = vdq.real, vdq.imag
    edp = vd + a["ra"] * id0 - a["xqp"] * iq0
    eqp = vq + a["ra"] * iq0 + a["xdp"] * id0
    efd = eqp + (a["xd"] - a["xdp"]) * id0
    pm = (vq + a["ra"] * iq0) * iq0 + (vd + a["ra"] * id0) * id0
    return TwoAxisData(delta0=delta, eqp0=eqp, edp0=edp, efd0=efd, id0=id0, iq0=iq0, pm0=pm, **a)


def stator_network_residuals(
    delta: ca.SX,
    eqp: ca.SX,
    edp: ca.SX,
    z: dict[str, ca.SX],
    par: dict[str, ca.SX],
) -> tuple[ca.SX, ca.SX]:
    """Algebraic residuals of the two-axis stator and network, and the air-gap powers.

    Parameters
    ----------
    delta, eqp, edp : casadi.SX
        Rotor angles (rad) and transient EMFs (pu).
    z : dict
        ``vr``, ``vi`` (terminal voltage, network frame) and ``id``, ``iq`` (stator currents), pu.
    par : dict
        ``ra``, ``xdp``, ``xqp`` (pu), ``Yr``, ``Yi`` (terminal network, pu) and ``grounded``
        (1 where a bolted fault holds the terminal at V = 0).

    Returns
    -------
    residual : casadi.SX
        Stator (2 n) and network (2 n) residuals, pu.
    pe : casadi.SX
        Air-gap powers, pu.
    """
    vr, vi, id_, iq = z["vr"], z["vi"], z["id"], z["iq"]
    sin_d, cos_d = ca.sin(delta), ca.cos(delta)
    vd = vr * sin_d - vi * cos_d
    vq = vr * cos_d + vi * sin_d
    stator_d = edp - vd - par["ra"] * id_ + par["xqp"] * iq
    stator_q = eqp - vq - par["ra"] * iq - par["xdp"] * id_
    inj_r = id_ * sin_d + iq * cos_d
    inj_i = -id_ * cos_d + iq * sin_d
    yr, yi = par["Yr"], par["Yi"]
    net_r = inj_r - (ca.mtimes(yr, vr) - ca.mtimes(yi, vi))
    net_i = inj_i - (ca.mtimes(yi, vr) + ca.mtimes(yr, vi))
    g = par["grounded"]
    net_r = (1 - g) * net_r + g * vr
    net_i = (1 - g) * net_i + g * vi
    pe = (vq + par["ra"] * iq) * iq + (vd + par["ra"] * id_) * id_
    return ca.vertcat(stator_d, stator_q, net_r, net_i), pe


def two_axis_flux(
    eqp: ca.SX, edp: ca.SX, efd: ca.SX, id_: ca.SX, iq: ca.SX, par: dict[str, ca.SX]
) -> tuple[ca.SX, ca.SX]:
    """Time derivatives of E'_q and E'_d, pu/s."""
    deqp = (-eqp - (par["xd"] - par["xdp"]) * id_ + efd) / par["Td0"]
    dedp = (-edp + (par["xq"] - par["xqp"]) * iq) / par["Tq0"]
    return deqp, dedp


def dc1_exciter(
    efd: ca.SX, rf: ca.SX, vr: ca.SX, vt: ca.SX, par: dict[str, ca.SX]
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Time derivatives of E_fd, R_f and V_R of the IEEE DC1 exciter (no saturation), pu/s."""
    defd = (-par["KE"] * efd + vr) / par["TE"]
    drf = (-rf + par["KF"] / par["TF"] * efd) / par["TF"]
    f = (-vr + par["KA"] * rf - par["KA"] * par["KF"] / par["TF"] * efd
         + par["KA"] * (par["vref"] - vt)) / par["TA"]
    held = ca.logic_or(
        ca.logic_and(vr >= par["VRmax"], f > 0), ca.logic_and(vr <= par["VRmin"], f < 0)
    )
    return defd, drf, ca.if_else(held, 0, f)
