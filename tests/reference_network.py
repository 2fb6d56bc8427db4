"""An independent Kron reduction for the tests: dense numpy, pi-model assembly from MATPOWER data.

It shares no code with toolkit.network: the branch data come from pandapower's MATPOWER export
(case bus numbers, 1-based), the admittance matrix is assembled here from the pi model, loads and
machines are added from the power-flow results, and buses are eliminated with a dense solve.
"""

from __future__ import annotations

import warnings

import numpy as np
import pandapower as pp
from pandapower.converter.matpower import to_mpc


def solved_mpc(net):
    """Run the power flow on a copy and return (mpc dict, res_bus by bus number, net)."""
    import copy

    net = copy.deepcopy(net)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pp.runpp(net, numba=False, tolerance_mva=1e-10)
        mpc = to_mpc(net)["mpc"]
    return mpc, net


def ybus_from_mpc(mpc, trips=(), numbers=None):
    """Dense bus admittance matrix from MATPOWER bus/branch data, with branches (F, T) removed.

    Bus shunts GS/BS only: the exported PD/QD are handled by the caller as admittances.
    """
    bus = np.asarray(mpc["bus"], dtype=float)
    branch = np.asarray(mpc["branch"], dtype=float)
    numbers = bus[:, 0].astype(int) if numbers is None else numbers
    index = {int(b): k for k, b in enumerate(numbers)}
    base = float(mpc["baseMVA"])
    n = bus.shape[0]
    Y = np.zeros((n, n), dtype=complex)
    removed = {frozenset(t) for t in trips}
    for row in branch:
        f, t = int(row[0]), int(row[1])
        if row[10] <= 0 or frozenset((f, t)) in removed:
            continue
        r, x, b = row[2], row[3], row[4]
        ratio = row[8] if row[8] != 0 else 1.0
        tap = ratio * np.exp(1j * np.deg2rad(row[9]))
        ys = 1.0 / complex(r, x)
        i, j = index[f], index[t]
        Y[i, i] += (ys + 0.5j * b) / abs(tap) ** 2
        Y[j, j] += ys + 0.5j * b
        Y[i, j] += -ys / np.conj(tap)
        Y[j, i] += -ys / tap
    Y[np.diag_indices(n)] += (bus[:, 4] + 1j * bus[:, 5]) / base
    return Y, index


def independent_reduction(case, trips=(), bolted=(), impedance_faults=()):
    """Reduced Y of a grac Case computed without toolkit.network; machines in case order.

    trips: (F, T) bus-number pairs; bolted: bus numbers grounded exactly; impedance_faults:
    (bus, z) pairs. Returns (Y_red, E phasors, Pm).
    """
    mpc, net = solved_mpc(case.net)
    base = float(mpc["baseMVA"])
    bus = np.asarray(mpc["bus"], dtype=float)
    numbers = bus[:, 0].astype(int)
    Y, index = ybus_from_mpc(mpc, trips)
    name_of = {int(i): int(str(net.bus.at[i, "name"])) for i in net.bus.index}
    V = np.zeros(len(numbers), dtype=complex)
    for i in net.bus.index:
        V[index[name_of[i]]] = net.res_bus.at[i, "vm_pu"] * np.exp(
            1j * np.deg2rad(net.res_bus.at[i, "va_degree"])
        )
    vm = np.abs(V)
    # loads as constant admittance at their power-flow voltage
    S_load = np.zeros(len(numbers), dtype=complex)
    for i in net.load.index[net.load["in_service"]]:
        S_load[index[name_of[int(net.load.at[i, "bus"])]]] += (
            net.res_load.at[i, "p_mw"] + 1j * net.res_load.at[i, "q_mvar"]
        ) / base
    Y[np.diag_indices(len(numbers))] += np.conj(S_load) / vm**2
    S_gen = np.zeros(len(numbers), dtype=complex)
    for table in ("gen", "ext_grid"):
        frame, res = getattr(net, table), getattr(net, f"res_{table}")
        for i in frame.index[frame["in_service"]]:
            S_gen[index[name_of[int(frame.at[i, "bus"])]]] += (
                res.at[i, "p_mw"] + 1j * res.at[i, "q_mvar"]
            ) / base
    m = len(case.machines)
    z = np.array([complex(mc.ra_pu, mc.xdp_pu) * base / mc.mva_base for mc in case.machines])
    at = np.array([index[mc.bus] for mc in case.machines])
    current = np.conj(S_gen[at] / V[at])
    E = V[at] + z * current
    Pm = np.real(E * np.conj(current))
    for k in range(m):
        Y[at[k], at[k]] += 1.0 / z[k]
    for b, zf in impedance_faults:
        Y[index[b], index[b]] += 1.0 / zf
    keep = [k for k in range(len(numbers)) if int(numbers[k]) not in set(bolted)]
    Ybb = Y[np.ix_(keep, keep)]
    Ymb = np.zeros((m, len(keep)), dtype=complex)
    pos = {k: i for i, k in enumerate(keep)}
    for k in range(m):
        if at[k] in pos:
            Ymb[k, pos[at[k]]] = -1.0 / z[k]
    Ymm = np.diag(1.0 / z)
    return Ymm - Ymb @ np.linalg.solve(Ybb, Ymb.T), E, Pm
