"""Kron reduction of the network to the machines' internal nodes.

The loads are constant admittances at their power-flow voltage; each machine is an EMF behind
``r_a + j x'_d`` (system base). For a network state (faults in force, branches out of service) the
bus admittance matrix is rebuilt from pandapower's branch table, a bolted fault grounds its bus
exactly (the bus is removed, its voltage being zero), a fault through an impedance adds its
admittance to the bus, and all buses are eliminated:

``Y_red = Y_mm - Y_mb Y_bb^{-1} Y_bm``.

An infinite bus (x'_d = 0) keeps its bus as its node.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from pandapower.pypower.idx_brch import BR_STATUS, F_BUS, T_BUS
from pandapower.pypower.makeYbus import makeYbus
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

from toolkit.cases.scenario import NetworkState, TripBranch
from toolkit.errors import InputError
from toolkit.network.data import PowerFlow, ReducedNetwork  # numpy-only data types

# ReducedNetwork is defined in toolkit.network.data and documented here
__all__ = ["ReducedNetwork", "tripped_rows", "check_connected", "bus_admittance", "kron_reduce"]


def tripped_rows(power_flow: PowerFlow, trips: tuple[TripBranch, ...]) -> list[int]:
    """Rows of the branch table opened by the trips; unknown branches raise :class:`InputError`."""
    table = power_flow.branch_table
    frm = power_flow.bus_number[table[:, F_BUS].real.astype(int)]
    to = power_flow.bus_number[table[:, T_BUS].real.astype(int)]
    in_service = table[:, BR_STATUS].real > 0
    rows: list[int] = []
    for trip in trips:
        between = np.flatnonzero(
            in_service
            & (((frm == trip.from_bus) & (to == trip.to_bus))
               | ((frm == trip.to_bus) & (to == trip.from_bus)))
        )
        if between.size == 0:
            raise InputError(
                f"there is no in-service branch between buses {trip.from_bus} and {trip.to_bus}"
            )
        if trip.circuit is not None:
            if not 1 <= trip.circuit <= between.size:
                raise InputError(
                    f"branch {trip.from_bus}-{trip.to_bus} has {between.size} circuit(s), "
                    f"not a circuit {trip.circuit}"
                )
            between = between[trip.circuit - 1 : trip.circuit]
        rows.extend(int(r) for r in between)
    return sorted(set(rows))


def check_connected(power_flow: PowerFlow, status: np.ndarray, what: str) -> None:
    """Raise :class:`InputError` naming the islands if the in-service network is not connected."""
    table = power_flow.branch_table
    active = status > 0
    frm = table[active, F_BUS].real.astype(int)
    to = table[active, T_BUS].real.astype(int)
    n = power_flow.bus_table.shape[0]
    graph = sp.coo_matrix((np.ones(frm.size), (frm, to)), shape=(n, n))
    count, labels = connected_components(graph, directed=False)
    energised = power_flow.in_service
    islands = [np.flatnonzero((labels == k) & energised) for k in range(count)]
    islands = [island for island in islands if island.size]
    if len(islands) <= 1:
        return
    islands.sort(key=len)
    described = []
    for island in islands:
        numbers = sorted(int(b) for b in power_flow.bus_number[island] if b >= 0)
        shown = ", ".join(map(str, numbers[:12])) + (", ..." if len(numbers) > 12 else "")
        described.append(f"{{{shown}}}")
    raise InputError(
        f"{what} splits the network into {len(islands)} islands: " + " and ".join(described)
    )


def bus_admittance(power_flow: PowerFlow, trips: tuple[TripBranch, ...] = ()) -> sp.csr_matrix:
    """Bus admittance matrix (internal bus order) with the given branches out of service, pu.

    Raises :class:`InputError` if the trips island the network.
    """
    branch = power_flow.branch_table.copy()
    rows = tripped_rows(power_flow, trips)
    branch[rows, BR_STATUS] = 0
    if trips:
        labels = ", ".join(t.label for t in trips)
        check_connected(power_flow, branch[:, BR_STATUS].real, f"tripping {labels}")
    ybus, _, _ = makeYbus(power_flow.base_mva, power_flow.bus_table, branch)
    return sp.csr_matrix(ybus)


def kron_reduce(
    power_flow: PowerFlow,
    machine_bus_index: np.ndarray,
    machine_impedance: np.ndarray,
    load_admittance: np.ndarray,
    state: NetworkState,
    buses: tuple[int, ...],
) -> ReducedNetwork:
    """Reduce the network in a given state to the machines' internal nodes.

    Parameters
    ----------
    power_flow : PowerFlow
        The solved power flow (topology, bus and branch tables).
    machine_bus_index : numpy.ndarray of int
        Internal bus index of each machine's terminal.
    machine_impedance : numpy.ndarray of complex
        r_a + j x'_d of each machine, pu of the system base (0 for an infinite bus).
    load_admittance : numpy.ndarray of complex
        Constant load admittance at each internal bus, pu.
    state : NetworkState
        Faults in force and branches out of service.
    buses : tuple of int
        Case bus numbers of the machines (labels of the result).
    """
    n_bus = power_flow.bus_table.shape[0]
    n_machine = machine_bus_index.size
    ybus = bus_admittance(power_flow, state.trips).tolil()
    ybus.setdiag(ybus.diagonal() + load_admittance)
    behind = machine_impedance != 0
    y_machine = np.zeros(n_machine, dtype=complex)
    y_machine[behind] = 1.0 / machine_impedance[behind]
    for k in np.flatnonzero(behind):
        ybus[machine_bus_index[k], machine_bus_index[k]] += y_machine[k]
    grounded: set[int] = set()
    for fault in state.faults:
        index = power_flow.index_of(fault.bus)
        if index in machine_bus_index[~behind]:
            raise InputError(f"bus {fault.bus} is an infinite bus and cannot be faulted")
        if fault.impedance == 0:
            grounded.add(index)
        else:
            ybus[index, index] += 1.0 / complex(fault.impedance)
    retained_bus = {int(machine_bus_index[k]): k for k in np.flatnonzero(~behind)}
    keep = power_flow.in_service.copy()
    keep[list(grounded)] = False
    eliminated = np.array(
        [b for b in range(n_bus) if keep[b] and b not in retained_bus], dtype=int
    )
    ybus = ybus.tocsc()
    y_ee = ybus[eliminated][:, eliminated].tocsc()
    # coupling of each machine node to the eliminated buses, and among machine nodes
    position = {int(b): i for i, b in enumerate(eliminated)}
    y_me = np.zeros((n_machine, eliminated.size), dtype=complex)
    y_mm = np.zeros((n_machine, n_machine), dtype=complex)
    for k in range(n_machine):
        bus = int(machine_bus_index[k])
        if behind[k]:
            y_mm[k, k] = y_machine[k]
            if bus in position:
                y_me[k, position[bus]] = -y_machine[k]
        else:
            row = ybus[bus]
            for j in range(n_machine):
                other = int(machine_bus_index[j])
                if not behind[j]:
                    y_mm[k, j] = row[0, other]
            y_me[k] = row[0, eliminated].toarray().ravel()
    if eliminated.size:
        try:
            solved = splu(y_ee).solve(y_me.T.copy())
        except RuntimeError as error:
            raise InputError(
                f"the network with {state.description} has a singular bus admittance matrix"
            ) from error
        reduced = y_mm - y_me @ solved
    else:
        reduced = y_mm
    return ReducedNetwork(Y=reduced, buses=buses, state=state)
