"""Single-branch outages: which ones island the network, and each post-outage reduced network.

An N-1 sweep needs, for every in-service branch, whether opening it islands the network (the
outage is then skipped, with the reason) and otherwise the post-outage network Kron-reduced to
the machines' internal nodes, exactly the reduction the bounds use
(:meth:`~toolkit.network.OperatingPoint.reduce`, :func:`~toolkit.network.reduction.kron_reduce`).

- :func:`branch_outages` enumerates the outages in branch-table order, each named as
  :func:`~toolkit.network.reduction.tripped_rows` numbers circuits (``F-T#c``), and finds the
  islanding ones from the bridges of the network graph, found once (Tarjan's algorithm through
  :func:`networkx.bridges`), instead of one connected-components run per branch: a branch with a
  parallel circuit is never a bridge. The reason of a bridge is the sentence
  :func:`~toolkit.network.reduction.check_connected` gives for that trip.
- :class:`OutageReduction` factors the eliminated block of the base network once and gives each
  post-outage reduced matrix by a rank-2 (Woodbury) update of the base reduction: opening a
  branch subtracts its 2 x 2 pi-model stamp (tap ratio and phase shift included, so not
  symmetric with a phase shifter) from the bus block.

The update. With the node admittance matrix split into kept nodes (k, the internal nodes) and
eliminated buses (e), ``Y_red = Y_kk - Y_ke Y_ee^{-1} Y_ek``. A change ``P X P^T`` of the node
matrix (``P`` the columns ``e_f, e_t``, ``X`` minus the branch's stamp) changes it to

``Y_red' = Y_red + (L P) (I + X Z)^{-1} X (P^T R)``,

with ``L = [I, -Y_ke Y_ee^{-1}]``, ``R = [I; -Y_ee^{-1} Y_ek]`` (the rows and columns of
:func:`~toolkit.network.reduction.reduction_derivative`) and ``Z = P_e^T Y_ee^{-1} P_e`` the
2 x 2 block of ``Y_ee^{-1}`` at the branch's buses. The form with ``(I + X Z)^{-1} X`` needs no
inverse of the stamp (singular for a branch without shunt admittance). An endpoint that is a
kept node (an infinite bus keeps its bus) contributes its unit vector to ``L P`` and ``P^T R``
and nothing to ``Z``; an endpoint that is out of service or grounded by a bolted fault is not a
node of the reduction and is dropped.

Examples
--------
>>> from toolkit.cases import NetworkState, load_case
>>> from toolkit.network import operating_point
>>> op = operating_point(load_case("ne39"))
>>> outages = branch_outages(op.power_flow, op.case.buses)
>>> len(outages), outages[0].label
(46, '1-2#1')
>>> [o.label for o in outages if o.island_reason][:3]
['16-19#1', '23-36#1', '2-30#1']
>>> fast = OutageReduction(op)
>>> full = op.reduce(NetworkState(trips=(outages[0].trip,))).Y
>>> bool(np.max(np.abs(fast.reduced(outages[0]) - full)) < 1e-12 * np.max(np.abs(full)))
True
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
from pandapower.pypower.idx_brch import BR_STATUS, F_BUS, T_BUS
from pandapower.pypower.makeYbus import branch_vectors
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

from toolkit.cases.scenario import NetworkState, TripBranch
from toolkit.errors import InputError
from toolkit.network.data import PowerFlow, ReducedNetwork
from toolkit.network.reduction import (
    DENSE_UP_TO,
    check_connected,
    kron_reduce,
    network_admittance,
    tripped_rows,
)

__all__ = ["CONDITION_LIMIT", "BranchOutage", "OutageReduction", "branch_outages"]

CONDITION_LIMIT = 1e8
"""Largest condition number of the 2 x 2 capacitance matrix ``I + X Z`` for which
:class:`OutageReduction` uses the rank-2 update; above it (a branch whose removal nearly
islands the network), the outage is reduced in full."""

CHUNK = 256
"""Outages whose ``Y_ee^{-1}`` columns :meth:`OutageReduction.reduced_many` solves for at once."""


@dataclass(frozen=True)
class BranchOutage:
    """The outage of one in-service branch.

    Attributes
    ----------
    row : int
        Row of the branch in the power flow's branch table.
    trip : TripBranch
        The trip that opens exactly this branch (``at = 0``): from and to bus as in the table
        row, in case bus numbers, and ``circuit`` its 1-based rank among the in-service branches
        between the same two buses in table order, as :func:`tripped_rows` numbers them.
    island_reason : str or None
        None if the network stays connected; else one sentence: what :func:`check_connected`
        says of the trip, and which machines the outage cuts off from the largest island.
    """

    row: int
    trip: TripBranch
    island_reason: str | None = None

    @property
    def label(self) -> str:
        """The branch as ``F-T#c``."""
        return self.trip.label

    @property
    def islands(self) -> bool:
        """Whether the outage islands the network."""
        return self.island_reason is not None


def _endpoints(power_flow: PowerFlow) -> tuple[np.ndarray, np.ndarray]:
    table = power_flow.branch_table
    return table[:, F_BUS].real.astype(int), table[:, T_BUS].real.astype(int)


def _branch_trips(power_flow: PowerFlow) -> dict[int, TripBranch]:
    """The trip of every in-service row, circuits numbered as :func:`tripped_rows` does."""
    f, t = _endpoints(power_flow)
    number = power_flow.bus_number
    in_service = power_flow.branch_table[:, BR_STATUS].real > 0
    count: dict[tuple[int, int], int] = {}
    trips: dict[int, TripBranch] = {}
    for row in np.flatnonzero(in_service):
        a, b = int(number[f[row]]), int(number[t[row]])
        key = (min(a, b), max(a, b))
        count[key] = count.get(key, 0) + 1
        trips[int(row)] = TripBranch(a, b, at=0.0, circuit=count[key])
    return trips


def _components(power_flow: PowerFlow, status: np.ndarray) -> np.ndarray:
    f, t = _endpoints(power_flow)
    active = status > 0
    n = power_flow.bus_table.shape[0]
    graph = sp.coo_matrix((np.ones(int(active.sum())), (f[active], t[active])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def _cut_off(power_flow: PowerFlow, status: np.ndarray, machine_index: np.ndarray) -> str:
    """``, and cuts off the machine(s) at bus(es) ...`` for machines outside the largest island."""
    if machine_index.size == 0:
        return ""
    labels = _components(power_flow, status)
    energised = np.asarray(power_flow.in_service, dtype=bool)
    sizes = np.bincount(labels[energised], minlength=labels.max() + 1)
    main = int(np.argmax(sizes))
    out = sorted({int(power_flow.bus_number[i]) for i in machine_index if labels[i] != main})
    if not out:
        return ""
    shown = ", ".join(map(str, out[:12])) + (", ..." if len(out) > 12 else "")
    return f", and cuts off the machine(s) at bus(es) {shown}"


def _island_reasons(
    power_flow: PowerFlow,
    status: np.ndarray,
    trips: dict[int, TripBranch],
    before: tuple[TripBranch, ...],
    machine_index: np.ndarray,
) -> dict[int, str]:
    """The reason of every row in service in ``status`` whose opening islands the network.

    Bridges of the graph (parallel circuits merged, with their multiplicity) once, in
    O(n_bus + n_branch); then :func:`check_connected` for each bridge only. If the network is
    already split (only possible with ``before`` trips, or an islanded case), every branch
    gets the message of :func:`check_connected`, one run each.
    """
    import networkx as nx

    f, t = _endpoints(power_flow)
    rows = [r for r in np.flatnonzero(status > 0) if int(r) in trips]

    def reason(row: int) -> str | None:
        after = status.copy()
        after[row] = 0
        labels = ", ".join(trip.label for trip in (*before, trips[row]))
        try:
            check_connected(power_flow, after, f"tripping {labels}")
        except InputError as error:
            return str(error) + _cut_off(power_flow, after, machine_index)
        return None

    energised = np.asarray(power_flow.in_service, dtype=bool)
    if np.unique(_components(power_flow, status)[energised]).size > 1:
        candidates = [int(r) for r in rows]
    else:
        graph = nx.Graph()
        between: dict[tuple[int, int], list[int]] = {}
        for row in rows:
            a, b = int(f[row]), int(t[row])
            if a != b:  # a self-loop is never a bridge
                between.setdefault((min(a, b), max(a, b)), []).append(int(row))
        graph.add_edges_from(between)
        candidates = []
        for a, b in nx.bridges(graph):
            circuits = between[(min(a, b), max(a, b))]
            if len(circuits) == 1:
                candidates.append(circuits[0])
    reasons = {}
    for row in sorted(candidates):
        text = reason(row)
        if text is not None:
            reasons[row] = text
    return reasons


def branch_outages(
    power_flow: PowerFlow,
    machine_buses: Sequence[int] | None = None,
    trips: tuple[TripBranch, ...] = (),
) -> list[BranchOutage]:
    """Every single-branch outage of the in-service branches, in branch-table order.

    Parameters
    ----------
    power_flow : PowerFlow
        The solved power flow.
    machine_buses : sequence of int, optional
        Case bus numbers of the machines: an islanding outage's reason then names the machines
        it cuts off from the largest island.
    trips : tuple of TripBranch
        Branches already out (a base state): they are not enumerated, and islanding is judged
        with them out (the reason names them first, as the full reduction would).

    Returns
    -------
    list of BranchOutage
        One per in-service branch not in ``trips``; ``tripped_rows(power_flow, (o.trip,))`` is
        ``[o.row]``. Time O(n_bus + n_branch) for the bridges plus one O(n_bus + n_branch)
        connectivity check per bridge.
    """
    status = power_flow.branch_table[:, BR_STATUS].real.copy()
    status[tripped_rows(power_flow, trips)] = 0
    machine_index = np.array(
        [power_flow.index_of(b) for b in (() if machine_buses is None else machine_buses)],
        dtype=int,
    )
    by_row = _branch_trips(power_flow)
    reasons = _island_reasons(power_flow, status, by_row, tuple(trips), machine_index)
    return [
        BranchOutage(row=row, trip=trip, island_reason=reasons.get(row))
        for row, trip in by_row.items()
        if status[row] > 0
    ]


class _Solver:
    """``Y_ee^{-1} b`` and ``Y_ee^{-T} b``: dense LU up to DENSE_UP_TO buses, sparse above."""

    def __init__(self, block: sp.spmatrix, description: str) -> None:
        self.size = block.shape[0]
        self._dense = self._sparse = None
        try:
            if self.size == 0:
                pass  # every alive bus is kept: nothing to eliminate
            elif self.size <= DENSE_UP_TO:
                self._dense = la.lu_factor(block.toarray(), check_finite=True)
                if np.any(np.diag(self._dense[0]) == 0):
                    raise RuntimeError("singular")
            else:
                self._sparse = splu(sp.csc_matrix(block))
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as error:
            raise InputError(
                f"the network with {description} has a singular bus admittance matrix"
            ) from error

    def solve(self, b: np.ndarray, trans: str = "N") -> np.ndarray:
        if self.size == 0:
            return np.zeros(b.shape, dtype=complex)
        if self._sparse is not None:
            return self._sparse.solve(np.asarray(b, dtype=complex), trans=trans)
        return la.lu_solve(self._dense, b, trans=0 if trans == "N" else 1)


class OutageReduction:
    """The base network's reduction, factored once, and every single-branch outage's by update.

    Parameters
    ----------
    op : toolkit.network.OperatingPoint
        The operating point: its power flow, load admittances, machine buses and impedances are
        those of :meth:`~toolkit.network.OperatingPoint.reduce` (what the bounds reduce).
    base : NetworkState, optional
        The state the outages are taken from (intact by default); its faults stay in force and
        its trips stay out.

    Attributes
    ----------
    Y : numpy.ndarray of complex
        The base state's reduced matrix, machines in case order, pu.
    outages : list of BranchOutage
        :func:`branch_outages` of the base state (the rows it trips left out).
    fallbacks : int
        Outages reduced in full so far (capacitance matrix worse than :data:`CONDITION_LIMIT`).

    Notes
    -----
    Build: the sparse assembly (O(n_bus + n_branch)), one LU of the eliminated block ``Y_ee``
    (dense up to :data:`~toolkit.network.reduction.DENSE_UP_TO` buses, sparse above:
    near-linear in n_bus for power networks), ``W_R = Y_ee^{-1} Y_ek`` (k solves) and, only if
    the matrix is not symmetric (phase shifters), ``W_L = Y_ke Y_ee^{-1}`` (k transposed
    solves; else ``W_L = W_R^T``): O(k n_bus) memory; the bridges once (see
    :func:`branch_outages`).

    Per outage: two solves with the LU (the columns of ``Y_ee^{-1}`` at the branch's buses;
    batched :data:`CHUNK` outages at a time by :meth:`reduced_many`), a 2 x 2 system, and the
    O(k^2) rank-2 update of a copy of :attr:`Y`, against one assembly, one LU and k solves
    for a full reduction. If the 2 x 2 capacitance matrix ``I + X Z`` is singular or its
    condition number exceeds :data:`CONDITION_LIMIT` (the outage nearly splits the network),
    the outage falls back to the full :func:`~toolkit.network.reduction.reduce_network` of its
    state (counted in :attr:`fallbacks`).
    """

    def __init__(self, op, base: NetworkState | None = None) -> None:  # noqa: ANN001
        self.op = op
        self.base = base or NetworkState()
        self.power_flow = pf = op.power_flow
        self.buses = tuple(int(b) for b in op.case.buses)
        self._bus_index = np.asarray(op.machine_bus_index, dtype=int)
        net = network_admittance(pf, op.load_admittance, self.base, self._bus_index,
                                 op.machine_impedance)
        self._alive = net.alive
        keep = np.asarray(net.node, dtype=int)
        self._keep = keep
        is_kept = np.zeros(net.Y.shape[0], dtype=bool)
        is_kept[keep] = True
        eliminated = np.flatnonzero(net.alive & ~is_kept[: net.n_bus])
        self._position = np.full(net.Y.shape[0], -1, dtype=int)
        self._position[eliminated] = np.arange(eliminated.size)
        Y = net.Y.tocsr()
        y_kk = Y[keep][:, keep].toarray()
        y_ke = Y[keep][:, eliminated]
        y_ek = Y[eliminated][:, keep].toarray()
        self._solver = _Solver(Y[eliminated][:, eliminated], self.base.description)
        self._W_R = self._solver.solve(y_ek)  # n_e x k
        asymmetry = abs(Y - Y.T)
        self.symmetric = asymmetry.nnz == 0 or asymmetry.max() == 0
        if self.symmetric:
            self._W_L = self._W_R.T  # k x n_e
        else:
            self._W_L = self._solver.solve(y_ke.toarray().T, trans="T").T
        self.Y = y_kk - y_ke @ self._W_R
        self.fallbacks = 0
        self.outages = branch_outages(pf, self.buses, self.base.trips)
        self._by_row = {o.row: o for o in self.outages}

    def state(self, outage: BranchOutage) -> NetworkState:
        """The network state with the outage: the base state plus its trip."""
        return NetworkState(faults=self.base.faults, trips=(*self.base.trips, outage.trip))

    def _check(self, outage: BranchOutage) -> BranchOutage:
        known = self._by_row.get(outage.row)
        trip = outage.trip
        if known is None or (known.trip.from_bus, known.trip.to_bus, known.trip.circuit) != (
                trip.from_bus, trip.to_bus, trip.circuit):
            raise InputError(
                f"outage {outage.label} (branch-table row {outage.row}) is not an in-service "
                f"branch of the network with {self.base.description}"
            )
        if known.island_reason is not None:
            raise InputError(known.island_reason)
        return known

    def reduced(self, outage: BranchOutage) -> np.ndarray:
        """The reduced matrix (machines in case order, pu) with the outage's branch out.

        Raises
        ------
        InputError
            If the outage islands the network, or is not an in-service branch of the base.
        """
        return next(self.reduced_many([outage]))

    def reduced_network(self, outage: BranchOutage) -> ReducedNetwork:
        """:meth:`reduced` as a :class:`ReducedNetwork` labelled with its state."""
        return ReducedNetwork(Y=self.reduced(outage), buses=self.buses, state=self.state(outage))

    def full(self, outage: BranchOutage) -> np.ndarray:
        """The same matrix by a full reduction of the outage's state (the reference path)."""
        op = self.op
        return kron_reduce(self.power_flow, self._bus_index, op.machine_impedance,
                           op.load_admittance, self.state(outage), self.buses).Y

    def reduced_many(self, outages: Iterable[BranchOutage]) -> Iterator[np.ndarray]:
        """:meth:`reduced` of each outage, in order, the LU solves batched by :data:`CHUNK`.

        A generator (one k x k matrix at a time); every outage is checked before the first is
        yielded, so an islanding one raises :class:`InputError` up front.
        """
        outages = [self._check(o) for o in outages]
        return self._generate(outages)

    def _generate(self, outages: list[BranchOutage]) -> Iterator[np.ndarray]:
        f_all, t_all = _endpoints(self.power_flow)
        table = self.power_flow.branch_table
        for start in range(0, len(outages), CHUNK):
            chunk = outages[start : start + CHUNK]
            ends = []
            for o in chunk:
                nodes = [int(p) for p in (f_all[o.row], t_all[o.row]) if self._alive[p]]
                ends.append(nodes)
            wanted = sorted({int(self._position[p]) for nodes in ends for p in nodes
                             if self._position[p] >= 0})
            column = {e: j for j, e in enumerate(wanted)}
            rhs = np.zeros((self._solver.size, len(wanted)), dtype=complex)
            rhs[wanted, np.arange(len(wanted))] = 1.0
            inverse = self._solver.solve(rhs) if wanted else rhs  # columns of Y_ee^{-1}
            for o, nodes in zip(chunk, ends, strict=True):
                yield self._update(o, table[o.row], nodes, inverse, column)

    def _update(self, outage: BranchOutage, branch: np.ndarray, nodes: list[int],
                inverse: np.ndarray, column: dict[int, int]) -> np.ndarray:
        f, t = int(branch[F_BUS].real), int(branch[T_BUS].real)
        ytt, yff, yft, ytf = (v[0] for v in branch_vectors(branch[None, :], 1))
        stamp = {(f, f): 0j, (f, t): 0j, (t, f): 0j, (t, t): 0j}
        for key, value in (((f, f), yff), ((f, t), yft), ((t, f), ytf), ((t, t), ytt)):
            stamp[key] += value  # a self-loop sums its four entries
        if f == t:
            nodes = nodes[:1]
        r = len(nodes)
        if r == 0:
            return self.Y.copy()  # a branch between dead buses is no part of the reduction
        X = -np.array([[stamp[(p, q)] for q in nodes] for p in nodes], dtype=complex)
        k = self._keep.size
        left = np.zeros((k, r), dtype=complex)
        right = np.zeros((r, k), dtype=complex)
        Z = np.zeros((r, r), dtype=complex)
        for a, p in enumerate(nodes):
            e = int(self._position[p])
            if e >= 0:
                left[:, a] = -self._W_L[:, e]
                right[a, :] = -self._W_R[e, :]
                for b, q in enumerate(nodes):
                    eq = int(self._position[q])
                    if eq >= 0:
                        Z[b, a] = inverse[eq, column[e]]
            kept = self._keep == p
            left[kept, a] += 1.0
            right[a, kept] += 1.0
        capacitance = np.eye(r) + X @ Z
        condition = np.linalg.cond(capacitance)
        if not np.isfinite(condition) or condition > CONDITION_LIMIT:
            self.fallbacks += 1
            return self.full(outage)
        result = left @ (np.linalg.solve(capacitance, X) @ right)  # the O(k^2) rank-r product
        result += self.Y
        return result
