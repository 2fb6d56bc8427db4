"""Numeric network matrices that the closed-loop model takes as parameters, with exact derivatives.

Two views of the same constant-impedance network, for one :class:`~toolkit.cases.NetworkState`:

- :func:`internal_network`: reduced to the machines' internal nodes (EMF behind r_a + j x'_d), the
  classical model's network; it equals :meth:`OperatingPoint.reduce` (a test checks this).
- :func:`terminal_network`: reduced to the machines' terminal buses, without the machines, the
  two-axis model's algebraic network ``I_inj = Y_t V_t``. A bolted fault at a terminal bus cannot
  be eliminated; it is returned as a mask and the model replaces that bus's equation by ``V = 0``.

:func:`internal_network_derivative` is the exact derivative of the reduced matrix with respect to a
branch's series reactance: for the Schur complement ``Y_r = A - B D^{-1} C`` of the full matrix,
``dY_r = L dY L'`` with ``L = [I, -B D^{-1}]`` and ``L' = [I; -D^{-1} C]``.

All admittances are in pu of the system base.

Examples
--------
>>> from toolkit.cases import load_case
>>> from toolkit.network import operating_point
>>> op = operating_point(load_case("smib"))
>>> bool(abs(internal_network(op) - op.reduced.Y).max() < 1e-12)
True
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from pandapower.pypower.idx_brch import BR_STATUS, BR_X, F_BUS, SHIFT, T_BUS, TAP

from toolkit.cases.scenario import NetworkState
from toolkit.errors import InputError
from toolkit.network.operating_point import OperatingPoint
from toolkit.network.reduction import bus_admittance, tripped_rows


@dataclass(frozen=True)
class _Full:
    """The full admittance matrix of the network with the retained nodes first."""

    Y: np.ndarray  # retained nodes first, then eliminated buses
    bus_position: dict[int, int]  # internal bus index -> row of Y (absent if grounded)
    n_keep: int


def _branch_table(op: OperatingPoint, reactances: dict[int, float] | None) -> np.ndarray:
    table = op.power_flow.branch_table.copy()
    for row, x in (reactances or {}).items():
        table[row, BR_X] = x
    return table


def _full_matrix(
    op: OperatingPoint,
    state: NetworkState,
    with_machines: bool,
    reactances: dict[int, float] | None = None,
) -> tuple[_Full, np.ndarray]:
    """The full matrix for a state; returns it and the mask of machines at a grounded bus."""
    pf = op.power_flow
    if reactances:
        pf = replace(pf, branch_table=_branch_table(op, reactances))
    ybus = bus_admittance(pf, state.trips).toarray()
    ybus = ybus + np.diag(op.load_admittance)
    n_bus = ybus.shape[0]
    machine_bus = op.machine_bus_index
    impedance = op.machine_impedance
    n = machine_bus.size
    grounded: set[int] = set()
    for fault in state.faults:
        index = pf.index_of(fault.bus)
        if fault.impedance == 0:
            grounded.add(index)
        else:
            ybus[index, index] += 1.0 / complex(fault.impedance)
    faulted_machine = np.array([int(b) in grounded for b in machine_bus])
    if with_machines:
        behind = impedance != 0
        if np.any(faulted_machine & ~behind):
            raise InputError("an infinite bus cannot be faulted")
        size = n_bus + n
        full = np.zeros((size, size), dtype=complex)
        full[:n_bus, :n_bus] = ybus
        node = np.empty(n, dtype=int)
        for k in range(n):
            if behind[k]:
                y = 1.0 / impedance[k]
                i, b = n_bus + k, int(machine_bus[k])
                full[i, i] += y
                full[b, b] += y
                full[i, b] -= y
                full[b, i] -= y
                node[k] = i
            else:
                node[k] = int(machine_bus[k])
        keep = list(node)
    else:
        full = ybus
        keep = [int(b) for b in machine_bus]
    alive = [b for b in range(n_bus) if pf.in_service[b] and b not in grounded]
    eliminated = [b for b in alive if b not in keep]
    order = keep + eliminated
    position = {int(b): i for i, b in enumerate(order) if b < n_bus}
    return _Full(full[np.ix_(order, order)], position, len(keep)), faulted_machine


def _schur(full: _Full) -> np.ndarray:
    k = full.n_keep
    a, b, c, d = full.Y[:k, :k], full.Y[:k, k:], full.Y[k:, :k], full.Y[k:, k:]
    if d.shape[0] == 0:
        return a.copy()
    try:
        return a - b @ np.linalg.solve(d, c)
    except np.linalg.LinAlgError as error:
        raise InputError("the disturbed network has a singular bus admittance matrix") from error


def internal_network(
    op: OperatingPoint,
    state: NetworkState | None = None,
    reactances: dict[int, float] | None = None,
) -> np.ndarray:
    """The network reduced to the machines' internal nodes, Y = G + jB (pu, machines in case order).

    Parameters
    ----------
    op : OperatingPoint
        The operating point (loads as constant admittances at their power-flow voltage).
    state : NetworkState, optional
        Faults and trips in force (intact when omitted).
    reactances : dict of int to float, optional
        Series reactances (pu) replacing those of the given branch-table rows.
    """
    full, _ = _full_matrix(op, state or NetworkState(), True, reactances)
    return _schur(full)


def terminal_network(
    op: OperatingPoint, state: NetworkState | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The network reduced to the machines' terminal buses (machines excluded), pu.

    Returns
    -------
    Y : numpy.ndarray of complex
        ``I_inj = Y V`` at the terminal buses (machines in case order), pu.
    grounded : numpy.ndarray of bool
        Machines whose terminal bus carries a bolted fault in this state (their rows of ``Y``
        are meaningless; the model sets ``V = 0`` there).
    """
    full, grounded = _full_matrix(op, state or NetworkState(), False)
    # a grounded terminal bus stays retained: its column multiplies V = 0, its row is replaced
    return _schur(full), grounded


def branch_rows(op: OperatingPoint, from_bus: int, to_bus: int) -> list[int]:
    """Branch-table rows of the in-service branches between two buses (either direction)."""
    from toolkit.cases.scenario import TripBranch

    return tripped_rows(op.power_flow, (TripBranch(from_bus, to_bus, at=0.0),))


def internal_network_derivative(
    op: OperatingPoint, state: NetworkState | None, rows: list[int]
) -> np.ndarray:
    """Exact derivative of :func:`internal_network` with respect to the series reactance (pu).

    The reactances of all the given branch-table rows change together (parallel circuits of one
    line). A branch out of service in ``state`` contributes nothing.

    Parameters
    ----------
    op : OperatingPoint
        The operating point.
    state : NetworkState or None
        The network state.
    rows : list of int
        Branch-table rows.

    Returns
    -------
    numpy.ndarray of complex
        dY/dx, pu per pu of reactance (n x n).
    """
    state = state or NetworkState()
    full, _ = _full_matrix(op, state, True)
    pf = op.power_flow
    table = pf.branch_table
    out_rows = set(tripped_rows(pf, state.trips)) if state.trips else set()
    k = full.n_keep
    size = full.Y.shape[0]
    d_full = np.zeros((size, size), dtype=complex)
    for row in rows:
        if row in out_rows or table[row, BR_STATUS].real <= 0:
            continue
        z = complex(table[row, 2].real, table[row, BR_X].real)
        ys = 1.0 / z
        dys = -1j * ys * ys
        ratio = table[row, TAP].real or 1.0
        tap = ratio * np.exp(1j * np.deg2rad(table[row, SHIFT].real))
        f = full.bus_position.get(int(table[row, F_BUS].real))
        t = full.bus_position.get(int(table[row, T_BUS].real))
        block = {(f, f): dys / (tap * np.conj(tap)), (f, t): -dys / np.conj(tap),
                 (t, f): -dys / tap, (t, t): dys}
        for (i, j), value in block.items():
            if i is not None and j is not None:
                d_full[i, j] += value
    if k == size:
        return d_full
    b, c, d = full.Y[:k, k:], full.Y[k:, :k], full.Y[k:, k:]
    left = np.hstack([np.eye(k), -np.linalg.solve(d.T, b.T).T])
    right = np.vstack([np.eye(k), -np.linalg.solve(d, c)])
    return left @ d_full @ right
