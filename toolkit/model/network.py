"""Numeric network data that the closed-loop model takes as parameters, with exact derivatives.

Three views of the same constant-impedance network, for one :class:`~toolkit.cases.NetworkState`,
all from the one network core :mod:`toolkit.network.reduction`:

- :func:`internal_network`: reduced to the machines' internal nodes (EMF behind r_a + j x'_d), the
  classical model's network in its reduced formulation; it is :meth:`OperatingPoint.reduce`.
- :func:`terminal_network`: reduced to the machines' terminal buses, without the machines, the
  two-axis model's algebraic network ``I_inj = Y_t V_t``. A bolted fault at a terminal bus cannot
  be eliminated; it is returned as a mask and the model replaces that bus's equation by ``V = 0``.
- :func:`bus_network`: not reduced at all, the sparse bus admittance matrix with the machines'
  admittances at their terminals, the classical model's network in its sparse formulation
  (O(n_bus + n_branch) nonzeros, where the reduced matrices have n^2).

:func:`internal_network_derivative` is the exact derivative of the reduced matrix with respect to a
branch's series reactance (:func:`~toolkit.network.reduction.reduction_derivative`).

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

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from toolkit.cases.scenario import NetworkState
from toolkit.network.operating_point import OperatingPoint
from toolkit.network.reduction import (
    branch_derivative,
    kron_reduce,
    network_admittance,
    reduction_derivative,
    terminal_reduce,
    tripped_rows,
)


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
    return kron_reduce(op.power_flow, op.machine_bus_index, op.machine_impedance,
                       op.load_admittance, state or NetworkState(), op.case.buses,
                       reactances).Y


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
    return terminal_reduce(op.power_flow, op.machine_bus_index, op.load_admittance,
                           state or NetworkState())


@dataclass(frozen=True)
class BusNetwork:
    """The unreduced network of a state in the form the sparse formulation takes as parameters.

    Attributes
    ----------
    rows, cols : numpy.ndarray of int
        Nonzero pattern (bus positions among the live buses), the union over every state of the
        intact pattern and the diagonal.
    Y : numpy.ndarray of complex
        Nonzero values on that pattern, pu: bus admittance matrix with the loads, the fault
        admittances and the machines' admittances ``1 / (r_a + j x'_d)`` at their terminals.
    fixed : numpy.ndarray of float
        1 where the bus voltage is held (a bolted fault: ``V = 0``), else 0 (per live bus).
    """

    rows: np.ndarray
    cols: np.ndarray
    Y: np.ndarray
    fixed: np.ndarray


def live_buses(op: OperatingPoint) -> np.ndarray:
    """Internal indices of the energised buses, in the order of the sparse formulation.

    The order is a reverse Cuthill-McKee ordering of the intact network: it keeps the band of
    the matrix narrow, hence the fill of its sparse LU small (O(n_bus b^2) time for a band b,
    a few dozen buses on meshed transmission networks). O(n_bus + n_branch) time.
    """
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    from toolkit.network.reduction import bus_admittance

    live = np.flatnonzero(np.asarray(op.power_flow.in_service, dtype=bool))
    ybus = bus_admittance(op.power_flow).tocsr()[live][:, live]
    graph = sp.csr_matrix((abs(ybus) + abs(ybus.T)) > 0, dtype=float)
    return live[reverse_cuthill_mckee(graph, symmetric_mode=True)]


def bus_pattern(op: OperatingPoint) -> tuple[np.ndarray, np.ndarray]:
    """The nonzero pattern of the sparse formulation's matrix (positions among live buses).

    The intact in-service branches and the diagonal: trips and faults only remove entries or
    change the diagonal, so every state's matrix fits this pattern. O(n_branch) time.
    """
    from toolkit.network.reduction import bus_admittance

    live = live_buses(op)
    ybus = bus_admittance(op.power_flow).tocsr()[live][:, live]
    pattern = (abs(ybus) + abs(ybus.T)).tocoo()
    rows = np.concatenate([pattern.row, np.arange(live.size)])
    cols = np.concatenate([pattern.col, np.arange(live.size)])
    order = np.unique(np.column_stack([cols, rows]), axis=0)  # column-major, like casadi
    return order[:, 1].astype(int), order[:, 0].astype(int)


def bus_network(
    op: OperatingPoint,
    state: NetworkState | None = None,
    pattern: tuple[np.ndarray, np.ndarray] | None = None,
) -> BusNetwork:
    """The sparse network of a state on :func:`bus_pattern` (O(n_bus + n_branch) time, memory).

    Machines behind an impedance (not infinite buses) add their admittance at the terminal; a
    bolted fault holds its bus at ``V = 0`` (``fixed``). The machines' EMFs drive the network
    through ``I = y_m E e^{j delta}`` at their terminals (:mod:`toolkit.model.closed_loop`).
    """
    state = state or NetworkState()
    rows, cols = pattern if pattern is not None else bus_pattern(op)
    impedance = np.asarray(op.machine_impedance, dtype=complex)
    net = network_admittance(op.power_flow, op.load_admittance, state)
    Y = net.Y.tocsc()
    behind = np.flatnonzero(impedance != 0)
    index = op.machine_bus_index[behind]
    Y = Y + sp.csc_matrix((1.0 / impedance[behind], (index, index)), shape=Y.shape)
    live = live_buses(op)
    sub = Y[live][:, live].tocoo()
    n = live.size
    keys = cols.astype(np.int64) * n + rows
    found = sub.col.astype(np.int64) * n + sub.row
    at = np.minimum(np.searchsorted(keys, found), keys.size - 1)
    if np.any((keys[at] != found) & (sub.data != 0)):
        raise AssertionError("the network state does not fit the intact pattern")
    values = np.zeros(keys.size, dtype=complex)
    np.add.at(values, at, sub.data)
    return BusNetwork(rows, cols, values, net.grounded[live].astype(float))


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
    net = network_admittance(op.power_flow, op.load_admittance, state, op.machine_bus_index,
                             op.machine_impedance)
    return reduction_derivative(net, net.node, branch_derivative(op.power_flow, rows, state))


@dataclass(frozen=True)
class BusStructure:
    """The structure of the sparse formulation: which buses, which pattern, where the machines are.

    Attributes
    ----------
    labels : tuple of str
        One label per live bus (its case number, ``aux<k>`` for a bus pandapower added).
    rows, cols : numpy.ndarray of int
        Nonzero pattern of the network matrix (:func:`bus_pattern`), column-major.
    terminal : numpy.ndarray of int
        Position among the live buses of each machine's terminal (case order).
    behind : numpy.ndarray of bool
        Machines behind an impedance (False for an infinite bus).
    """

    labels: tuple[str, ...]
    rows: np.ndarray
    cols: np.ndarray
    terminal: np.ndarray
    behind: np.ndarray


def bus_structure(op: OperatingPoint) -> BusStructure:
    """The :class:`BusStructure` of an operating point's network (O(n_bus + n_branch))."""
    live = live_buses(op)
    position = np.full(op.power_flow.bus_number.size, -1, dtype=int)
    position[live] = np.arange(live.size)
    numbers = op.power_flow.bus_number[live]
    labels = tuple(str(int(b)) if b >= 0 else f"aux{int(k)}" for k, b in zip(live, numbers,
                                                                             strict=True))
    rows, cols = bus_pattern(op)
    terminal = position[op.machine_bus_index]
    return BusStructure(labels, rows, cols, terminal, np.asarray(op.machine_impedance) != 0)
