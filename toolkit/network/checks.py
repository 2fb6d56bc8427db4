"""Checks of a network's data before its power flow and reduction: one sentence per problem.

pandapower drops or zeroes some bad data without a word (a NaN load is solved as no load, an
islanded machine is de-energised) and crashes on other data deep inside its admittance build
(a NaN or zero branch impedance). These checks turn each into an :class:`InputError` that names
the element by its case bus numbers:

- :func:`check_injections`: every in-service load, generator, shunt and bus has finite data;
- :func:`check_branches`: every branch has a finite, nonzero series impedance and finite
  charging, tap and shift, and not every in-service branch has a reactance ``x <= 0``;
- :func:`check_islands`: the in-service branches connect every bus with a machine, a load or a
  generator to the slack bus.

Units: the branch table is pandapower's internal MATPOWER-format table, in pu of the system base.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from pandapower.pypower.idx_brch import BR_B, BR_R, BR_STATUS, BR_X, F_BUS, SHIFT, T_BUS, TAP
from pandapower.pypower.idx_bus import BUS_TYPE, REF
from scipy.sparse.csgraph import connected_components

from toolkit.cases.case import bus_numbers
from toolkit.errors import InputError

__all__ = ["check_injections", "check_branches", "check_islands", "ZERO_IMPEDANCE_PU"]

#: a series impedance |r + jx| at or below this (pu) is treated as zero (its admittance overflows)
ZERO_IMPEDANCE_PU = 1e-10

#: element table -> (what it is, columns that must be finite on in-service rows)
INJECTION_COLUMNS = {
    "load": ("load", ("p_mw", "q_mvar", "scaling")),
    "sgen": ("static generator", ("p_mw", "q_mvar", "scaling")),
    "gen": ("generator", ("p_mw", "vm_pu", "scaling")),
    "ext_grid": ("external grid", ("vm_pu", "va_degree")),
    "shunt": ("shunt", ("p_mw", "q_mvar", "step")),
}

BRANCH_COLUMNS = (
    (BR_R, "resistance r"),
    (BR_X, "reactance x"),
    (BR_B, "charging susceptance b"),
    (TAP, "tap ratio"),
    (SHIFT, "phase shift"),
    (BR_STATUS, "status"),
)


def _finite(value: object) -> bool:
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


def check_injections(net, name: str) -> None:  # noqa: ANN001 - pandapowerNet
    """Raise :class:`InputError` if an in-service load, generator, shunt or bus has non-finite data.

    Parameters
    ----------
    net : pandapowerNet
        The network.
    name : str
        Case name (for the message).
    """
    numbers = bus_numbers(net)
    buses = net.bus[net.bus["in_service"].astype(bool)]
    for index, value in buses["vn_kv"].items():
        if not (_finite(value) and float(value) > 0):
            raise InputError(
                f"case {name!r}: bus {numbers[int(index)]} has a nominal voltage vn_kv = {value}, "
                "not a finite number > 0"
            )
    for table, (what, columns) in INJECTION_COLUMNS.items():
        frame = getattr(net, table, None)
        if frame is None or len(frame) == 0:
            continue
        active = frame[frame["in_service"].astype(bool)]
        for column in columns:
            if column not in active:
                continue
            for index, value in active[column].items():
                if not _finite(value):
                    bus = numbers.get(int(active.at[index, "bus"]), active.at[index, "bus"])
                    raise InputError(
                        f"case {name!r}: the {what} at bus {bus} has a non-finite {column} "
                        f"({value})"
                    )


def _bus_label(number: int) -> str:
    return f"bus {number}" if number >= 0 else "an auxiliary bus"


def branch_label(branch: np.ndarray, row: int, bus_number: np.ndarray) -> str:
    """``the branch from bus F to bus T`` for a row of the branch table (case bus numbers)."""
    frm = int(bus_number[int(branch[row, F_BUS].real)])
    to = int(bus_number[int(branch[row, T_BUS].real)])
    return f"the branch from {_bus_label(frm)} to {_bus_label(to)}"


def check_branches(branch: np.ndarray, bus_number: np.ndarray, name: str) -> None:
    """Raise :class:`InputError` for branch data the bus admittance matrix cannot represent.

    Parameters
    ----------
    branch : numpy.ndarray
        pandapower's internal MATPOWER-format branch table (pu).
    bus_number : numpy.ndarray of int
        Case bus number of each internal bus (-1 for auxiliary buses).
    name : str
        Case name (for the message).
    """
    table = np.asarray(branch)
    for column, what in BRANCH_COLUMNS:
        values = table[:, column]
        bad = np.flatnonzero(~(np.isfinite(values.real) & np.isfinite(values.imag)))
        if bad.size:
            row = int(bad[0])
            raise InputError(
                f"case {name!r}: {branch_label(table, row, bus_number)} has a non-finite {what} "
                f"({values[row].real})"
            )
    impedance = np.abs(table[:, BR_R].real + 1j * table[:, BR_X].real)
    zero = np.flatnonzero(impedance <= ZERO_IMPEDANCE_PU)
    if zero.size:
        raise InputError(
            f"case {name!r}: {branch_label(table, int(zero[0]), bus_number)} has zero impedance "
            "(r = x = 0), which the bus admittance matrix cannot represent: give it a small "
            "reactance or merge its two buses"
        )
    active = table[:, BR_STATUS].real > 0
    if active.any() and np.all(table[active, BR_X].real <= 0):
        raise InputError(
            f"case {name!r}: every in-service branch has a reactance x <= 0, which no real "
            "network has (a single negative reactance can be a series capacitor, not all of "
            "them): check the sign of the branch reactances"
        )


def check_islands(net, branch: np.ndarray, bus_table: np.ndarray,  # noqa: ANN001
                  lookup: np.ndarray, bus_number: np.ndarray, machine_buses: tuple[int, ...],
                  name: str) -> None:
    """Raise :class:`InputError` naming the buses that the in-service branches cut off.

    Every in-service pandapower bus that carries a machine, a load, a generator or a shunt must
    be connected to the slack bus; pandapower would de-energise the others without a word.

    Parameters
    ----------
    net : pandapowerNet
        The network (its element tables say which buses carry something).
    branch, bus_table : numpy.ndarray
        pandapower's internal branch and bus tables.
    lookup : numpy.ndarray of int
        pandapower bus index -> internal bus index.
    bus_number : numpy.ndarray of int
        Case bus number of each internal bus (-1 for auxiliary buses).
    machine_buses : tuple of int
        Case bus numbers of the machines.
    name : str
        Case name (for the message).
    """
    n = bus_table.shape[0]
    table = np.asarray(branch)
    active = table[:, BR_STATUS].real > 0
    frm = table[active, F_BUS].real.astype(int)
    to = table[active, T_BUS].real.astype(int)
    graph = sp.coo_matrix((np.ones(frm.size), (frm, to)), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    in_service = net.bus.index[net.bus["in_service"].astype(bool)]
    mapped = {int(lookup[int(i)]) for i in net.bus.index}
    intended = {int(lookup[int(i)]) for i in in_service}
    intended |= {b for b in range(n) if b not in mapped}  # auxiliary buses (3-winding trafos)
    loaded: set[int] = set()
    for table_name in ("load", "sgen", "gen", "ext_grid", "shunt"):
        frame = getattr(net, table_name, None)
        if frame is not None and len(frame):
            loaded |= {int(lookup[int(b)])
                       for b in frame[frame["in_service"].astype(bool)]["bus"]}
    machines = {int(np.flatnonzero(bus_number == b)[0]) for b in machine_buses
                if np.any(bus_number == b)}
    loaded |= machines
    reference = np.flatnonzero(bus_table[:, BUS_TYPE].real == REF)
    reference = [int(r) for r in reference if int(r) in intended]
    if not reference:
        return  # no slack: the power flow says so in its own words
    main = labels[reference[0]]
    cut = sorted(b for b in intended & loaded if labels[b] != main)
    if not cut:
        return
    count = len({labels[b] for b in intended & loaded} | {main})
    shown = sorted(int(bus_number[b]) for b in cut if bus_number[b] >= 0)
    listed = ", ".join(map(str, shown[:12])) + (", ..." if len(shown) > 12 else "")
    cut_machines = sorted(int(bus_number[b]) for b in cut if b in machines)
    who = ""
    if cut_machines:
        who = (" (with the machine" + ("s" if len(cut_machines) > 1 else "") + " at bus"
               + ("es " if len(cut_machines) > 1 else " ")
               + ", ".join(map(str, cut_machines)) + ")")
    raise InputError(
        f"case {name!r}: the in-service branches split the network into {count} islands and "
        f"bus{'es' if len(shown) > 1 else ''} {listed}{who} "
        f"{'are' if len(shown) > 1 else 'is'} cut off from the slack bus "
        f"{int(bus_number[reference[0]])}: put a branch back in service or remove what is cut off"
    )
