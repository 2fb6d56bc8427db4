"""The one network core: the admittance matrix of a network state and its Kron reductions.

Every view of the constant-impedance network is built here, from one sparse assembly
(:func:`network_admittance`) of one :class:`~toolkit.cases.NetworkState`:

- the bus admittance matrix rebuilt from pandapower's branch table with the tripped branches out
  (circuit selection as in :func:`tripped_rows`), the loads as constant admittances at their
  power-flow voltage, faults through an impedance as shunt admittances, and a bolted fault as a
  grounded bus (its voltage is exactly zero: it is removed, or its equation replaced by ``V = 0``
  where it must stay a node);
- optionally the machines, each an EMF behind ``r_a + j x'_d`` (system base) on an internal node
  of its own; an infinite bus (``x'_d = 0``) keeps its bus as its node.

From it, :func:`reduce_network` eliminates every bus that is not kept,

``Y_red = Y_kk - Y_ke Y_ee^{-1} Y_ek``,

with a sparse LU of ``Y_ee`` (:func:`kron_reduce`: to the internal nodes, for bounds,
certificates, the classical model and linearisation; :func:`terminal_reduce`: to the terminal
buses without the machines, for the two-axis model), and :func:`reduction_derivative` gives the
exact derivative of the reduced matrix with respect to a branch's series reactance,
``dY_red = L dY R`` with ``L = [I, -Y_ke Y_ee^{-1}]`` and ``R = [I; -Y_ee^{-1} Y_ek]``.
The unreduced matrix itself is what the sparse network formulation of the simulator solves
(:mod:`toolkit.model.network`).

Complexity: assembly O(n_bus + n_branch) time and memory; a reduction to n kept nodes one sparse
LU of the eliminated block (near-linear in n_bus for power networks) and n solves with it, O(n
n_bus) memory for the dense result; the derivative two such solves and a product O(n^2 n_bus).

Examples
--------
>>> from toolkit.cases import load_case
>>> from toolkit.network import operating_point
>>> op = operating_point(load_case("smib"))
>>> network_admittance(op.power_flow, op.load_admittance, NetworkState()).Y.shape  # 2 buses
(2, 2)
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp
from pandapower.pypower.idx_brch import BR_R, BR_STATUS, BR_X, F_BUS, SHIFT, T_BUS, TAP
from pandapower.pypower.makeYbus import makeYbus
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

from toolkit.cases.scenario import NetworkState, TripBranch
from toolkit.errors import InputError
from toolkit.network.data import PowerFlow, ReducedNetwork  # numpy-only data types

# ReducedNetwork is defined in toolkit.network.data and documented here
__all__ = [
    "NetworkAdmittance",
    "ReducedNetwork",
    "branch_derivative",
    "bus_admittance",
    "check_connected",
    "kron_reduce",
    "network_admittance",
    "reduce_network",
    "reduction_derivative",
    "terminal_reduce",
    "tripped_rows",
]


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
                known = ", ".join(f"{trip.from_bus}-{trip.to_bus}#{k}"
                                  for k in range(1, between.size + 1))
                raise InputError(
                    f"branch {trip.from_bus}-{trip.to_bus} has {between.size} circuit(s) in "
                    f"service, {known} (numbered in case order), not a circuit {trip.circuit}"
                )
            between = between[trip.circuit - 1 : trip.circuit]
        rows.extend(int(r) for r in between)
    return sorted(set(rows))


def check_connected(power_flow: PowerFlow, status: np.ndarray, what: str,
                    machine_index: np.ndarray | None = None) -> None:
    """Raise :class:`InputError` naming the islands if the in-service network is not connected.

    With ``machine_index`` (internal bus index of each machine) the sentence also names the
    machines outside the largest island (the ones the trip would cut off).
    """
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
    cut_off = ""
    if machine_index is not None and len(machine_index):
        main = set(islands[-1].tolist())
        out = sorted({int(power_flow.bus_number[i]) for i in machine_index if int(i) not in main})
        if out:
            shown = ", ".join(map(str, out[:12])) + (", ..." if len(out) > 12 else "")
            cut_off = f", and cuts off the machine(s) at bus(es) {shown}"
    raise InputError(
        f"{what} splits the network into {len(islands)} islands: " + " and ".join(described)
        + cut_off
    )


def bus_admittance(power_flow: PowerFlow, trips: tuple[TripBranch, ...] = (),
                   machine_index: np.ndarray | None = None) -> sp.csr_matrix:
    """Bus admittance matrix (internal bus order) with the given branches out of service, pu.

    Raises :class:`InputError` if the trips island the network (naming the machines cut off
    when ``machine_index``, each machine's internal bus index, is given).
    """
    branch = power_flow.branch_table.copy()
    rows = tripped_rows(power_flow, trips)
    branch[rows, BR_STATUS] = 0
    if trips:
        labels = ", ".join(t.label for t in trips)
        check_connected(power_flow, branch[:, BR_STATUS].real, f"tripping {labels}",
                        machine_index)
    ybus, _, _ = makeYbus(power_flow.base_mva, power_flow.bus_table, branch)
    return sp.csr_matrix(ybus)


@dataclass(frozen=True)
class NetworkAdmittance:
    """The admittance matrix of one network state, unreduced and sparse.

    Attributes
    ----------
    Y : scipy.sparse.csc_matrix of complex
        Node admittance matrix, pu: the internal buses first (``n_bus`` rows, with the loads,
        the fault admittances and, with machines, the machines' admittances at their terminals),
        then one internal node per machine behind an impedance (``with_machines``). The rows and
        columns of grounded buses are kept (their voltage is zero).
    n_bus : int
        Number of internal buses.
    node : numpy.ndarray of int
        Node of each machine (its internal node, or its bus for an infinite bus, or its
        terminal bus without machines).
    grounded : numpy.ndarray of bool
        Buses held at ``V = 0`` by a bolted fault (``n_bus``).
    alive : numpy.ndarray of bool
        Buses in service and not grounded (``n_bus``).
    state : NetworkState
        The state.
    """

    Y: sp.csc_matrix
    n_bus: int
    node: np.ndarray
    grounded: np.ndarray
    alive: np.ndarray
    state: NetworkState


def network_admittance(
    power_flow: PowerFlow,
    load_admittance: np.ndarray,
    state: NetworkState,
    machine_bus_index: np.ndarray | None = None,
    machine_impedance: np.ndarray | None = None,
    reactances: dict[int, float] | None = None,
) -> NetworkAdmittance:
    """Assemble the sparse admittance matrix of a network state.

    Parameters
    ----------
    power_flow : PowerFlow
        The solved power flow (topology, bus and branch tables).
    load_admittance : numpy.ndarray of complex
        Constant load admittance at each internal bus, pu.
    state : NetworkState
        Faults in force and branches out of service.
    machine_bus_index : numpy.ndarray of int, optional
        Internal bus index of each machine's terminal (machines left out when omitted).
    machine_impedance : numpy.ndarray of complex, optional
        ``r_a + j x'_d`` of each machine, pu of the system base (0 for an infinite bus); with
        ``machine_bus_index`` it adds an internal node per machine behind an impedance.
    reactances : dict of int to float, optional
        Series reactances (pu) replacing those of the given branch-table rows.

    Returns
    -------
    NetworkAdmittance
        The matrix; O(n_bus + n_branch) time and memory.

    Raises
    ------
    InputError
        If an infinite bus is faulted or the trips island the network.
    """
    if reactances:
        table = power_flow.branch_table.copy()
        for row, x in reactances.items():
            table[row, BR_X] = x
        power_flow = replace(power_flow, branch_table=table)
    ybus = bus_admittance(power_flow, state.trips, machine_bus_index).tocsr()
    n_bus = ybus.shape[0]
    # the diagonal summed in one fixed order (bus admittance, load, fault, machines), so that a
    # state's matrix is the same to the bit however it is reduced
    diag = ybus.diagonal().astype(complex) + np.asarray(load_admittance, dtype=complex)
    grounded = np.zeros(n_bus, dtype=bool)
    for fault in state.faults:
        index = power_flow.index_of(fault.bus)
        if fault.impedance == 0:
            grounded[index] = True
        else:
            diag[index] += 1.0 / complex(fault.impedance)
    off = ybus.tocoo()
    keep_off = off.row != off.col
    rows, cols = [off.row[keep_off]], [off.col[keep_off]]
    vals = [off.data[keep_off].astype(complex)]
    size = n_bus
    if machine_bus_index is None:
        node = np.zeros(0, dtype=int)
    else:
        machine_bus_index = np.asarray(machine_bus_index, dtype=int)
        node = machine_bus_index.copy()
    if machine_impedance is not None and node.size:
        impedance = np.asarray(machine_impedance, dtype=complex)
        behind = impedance != 0
        if np.any(grounded[machine_bus_index[~behind]]):
            bus = power_flow.bus_number[machine_bus_index[~behind][grounded[
                machine_bus_index[~behind]]][0]]
            raise InputError(f"bus {int(bus)} is an infinite bus and cannot be faulted")
        k = np.flatnonzero(behind)
        y = 1.0 / impedance[k]
        internal = n_bus + np.arange(k.size)
        bus = machine_bus_index[k]
        np.add.at(diag, bus, y)
        rows += [internal, internal, bus]
        cols += [internal, bus, internal]
        vals += [y, -y, -y]
        node[k] = internal
        size = n_bus + k.size
    rows.append(np.arange(n_bus))
    cols.append(np.arange(n_bus))
    vals.append(diag)
    Y = sp.csc_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(size, size)
    )
    alive = np.asarray(power_flow.in_service, dtype=bool) & ~grounded
    return NetworkAdmittance(Y, n_bus, node, grounded, alive, state)


DENSE_UP_TO = 500
"""Most eliminated buses for which a reduction uses a dense LU (LAPACK): below it, faster than
a sparse one; above it, the sparse LU's near-linear cost in the number of buses wins."""


def _blocks(net: NetworkAdmittance, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The kept nodes and the eliminated ones (alive buses not kept)."""
    is_kept = np.zeros(net.Y.shape[0], dtype=bool)
    is_kept[keep] = True
    eliminated = np.flatnonzero(net.alive & ~is_kept[: net.n_bus])
    return keep, eliminated


def _factor(net: NetworkAdmittance, eliminated: np.ndarray):  # noqa: ANN202 - SuperLU
    try:
        return splu(net.Y[eliminated][:, eliminated].tocsc())
    except RuntimeError as error:
        raise InputError(
            f"the network with {net.state.description} has a singular bus admittance matrix"
        ) from error


def reduce_network(net: NetworkAdmittance, keep: np.ndarray) -> np.ndarray:
    """Eliminate every alive bus not in ``keep``: the Schur complement on the kept nodes, pu.

    Parameters
    ----------
    net : NetworkAdmittance
        The assembled matrix.
    keep : numpy.ndarray of int
        Nodes kept, in the order of the result.

    Returns
    -------
    numpy.ndarray of complex
        ``Y_kk - Y_ke Y_ee^{-1} Y_ek`` (dense, len(keep) squared). A dense LU up to
        :data:`DENSE_UP_TO` eliminated buses (O(n_e^3)), a sparse one above.

    Raises
    ------
    InputError
        If the eliminated block is singular.
    """
    keep, eliminated = _blocks(net, np.asarray(keep, dtype=int))
    if eliminated.size <= DENSE_UP_TO:
        order = np.concatenate([keep, eliminated])
        full = net.Y[order][:, order].toarray()
        k = keep.size
        a, b, c, d = full[:k, :k], full[:k, k:], full[k:, :k], full[k:, k:]
        if d.shape[0] == 0:
            return a.copy()
        try:
            return a - b @ np.linalg.solve(d, c)
        except np.linalg.LinAlgError as error:
            raise InputError(f"the network with {net.state.description} has a singular bus "
                             "admittance matrix") from error
    Y = net.Y.tocsr()
    y_kk = Y[keep][:, keep].toarray()
    y_ke = Y[keep][:, eliminated]
    y_ek = Y[eliminated][:, keep].toarray()
    solved = _factor(net, eliminated).solve(y_ek)
    return y_kk - y_ke @ solved


def branch_derivative(
    power_flow: PowerFlow, rows: list[int], state: NetworkState | None = None
) -> sp.csc_matrix:
    """Derivative of the bus admittance matrix with respect to a series reactance, pu per pu.

    The reactances of all the given branch-table rows change together (parallel circuits of one
    line); a branch out of service (in ``state`` or in the table) contributes nothing. Each
    branch contributes its pi-model stamp: O(len(rows)) time, an n_bus x n_bus sparse result.
    """
    table = power_flow.branch_table
    out_rows = set(tripped_rows(power_flow, state.trips)) if state and state.trips else set()
    r_, c_, v_ = [], [], []
    for row in rows:
        if row in out_rows or table[row, BR_STATUS].real <= 0:
            continue
        ys = 1.0 / complex(table[row, BR_R].real, table[row, BR_X].real)
        dys = -1j * ys * ys
        ratio = table[row, TAP].real or 1.0
        tap = ratio * np.exp(1j * np.deg2rad(table[row, SHIFT].real))
        f, t = int(table[row, F_BUS].real), int(table[row, T_BUS].real)
        r_ += [f, f, t, t]
        c_ += [f, t, f, t]
        v_ += [dys / (tap * np.conj(tap)), -dys / np.conj(tap), -dys / tap, dys]
    n = power_flow.bus_table.shape[0]
    return sp.csc_matrix((np.array(v_, dtype=complex), (r_, c_)), shape=(n, n))


def reduction_derivative(
    net: NetworkAdmittance, keep: np.ndarray, d_bus: sp.spmatrix
) -> np.ndarray:
    """Exact derivative of :func:`reduce_network` for a change ``d_bus`` of the bus block, pu.

    ``dY_red = L dY R`` with ``L = [I, -Y_ke Y_ee^{-1}]``, ``R = [I; -Y_ee^{-1} Y_ek]``; the rows
    and columns of grounded buses of ``d_bus`` are dropped (their voltage is zero).
    """
    keep, eliminated = _blocks(net, np.asarray(keep, dtype=int))
    size = net.Y.shape[0]
    d = sp.csr_matrix(d_bus)
    d.resize((size, size))
    d = d.tocsr()
    d_kk = d[keep][:, keep].toarray()
    if eliminated.size == 0:
        return d_kk
    Y = net.Y.tocsr()
    lu = _factor(net, eliminated)
    right = -lu.solve(Y[eliminated][:, keep].toarray())  # n_e x k
    left = -lu.solve(Y[keep][:, eliminated].toarray().T, trans="T").T  # k x n_e
    d_ke, d_ek, d_ee = d[keep][:, eliminated], d[eliminated][:, keep], d[eliminated][:, eliminated]
    return d_kk + d_ke @ right + left @ d_ek + left @ (d_ee @ right)


def kron_reduce(
    power_flow: PowerFlow,
    machine_bus_index: np.ndarray,
    machine_impedance: np.ndarray,
    load_admittance: np.ndarray,
    state: NetworkState,
    buses: tuple[int, ...],
    reactances: dict[int, float] | None = None,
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
    reactances : dict of int to float, optional
        Series reactances (pu) replacing those of the given branch-table rows.
    """
    net = network_admittance(power_flow, load_admittance, state, machine_bus_index,
                             machine_impedance, reactances)
    return ReducedNetwork(Y=reduce_network(net, net.node), buses=buses, state=state)


def terminal_reduce(
    power_flow: PowerFlow,
    machine_bus_index: np.ndarray,
    load_admittance: np.ndarray,
    state: NetworkState,
) -> tuple[np.ndarray, np.ndarray]:
    """The network reduced to the machines' terminal buses, the machines left out, pu.

    A grounded terminal bus stays a node (its column multiplies ``V = 0``; the caller replaces
    its row by ``V = 0``).

    Returns
    -------
    Y : numpy.ndarray of complex
        ``I_inj = Y V`` at the terminal buses, machines in the given order, pu.
    grounded : numpy.ndarray of bool
        Machines whose terminal bus carries a bolted fault.
    """
    net = network_admittance(power_flow, load_admittance, state, machine_bus_index)
    index = np.asarray(machine_bus_index, dtype=int)
    return reduce_network(net, index), net.grounded[index]
