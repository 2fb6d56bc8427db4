"""Power flow (pandapower) and the network data the reductions need.

:func:`solve_power_flow` runs pandapower's Newton-Raphson power flow on a copy of the case's net and
returns a :class:`PowerFlow`: bus voltages, generator injections and load powers by case bus number,
and the branch and bus tables of pandapower's internal (MATPOWER-format) case, from which the bus
admittance matrix of any topology is rebuilt.
"""

from __future__ import annotations

import copy
import warnings
from dataclasses import dataclass

import numpy as np
import pandapower as pp
from pandapower.pypower.idx_brch import BR_STATUS, F_BUS, T_BUS
from pandapower.pypower.idx_bus import BUS_TYPE, NONE

from toolkit.cases.case import Case, bus_numbers
from toolkit.errors import InputError

UNSUPPORTED_ELEMENTS = ("ward", "xward", "dcline", "storage", "motor", "asymmetric_load", "svc")


@dataclass(frozen=True)
class PowerFlow:
    """A solved power flow, in pu of the system base.

    Attributes
    ----------
    base_mva : float
        System base, MVA.
    bus_number : numpy.ndarray of int
        Case bus number of each internal bus (-1 for auxiliary buses pandapower adds).
    in_service : numpy.ndarray of bool
        Internal buses that are energised.
    voltage : numpy.ndarray of complex
        Bus voltage phasors, pu, by internal bus.
    generation : numpy.ndarray of complex
        Complex power of the generators (gen and ext_grid) at each internal bus, pu.
    load : numpy.ndarray of complex
        Complex power drawn by loads (and minus static generators) at each internal bus, pu.
    bus_table, branch_table : numpy.ndarray
        pandapower's internal MATPOWER-format bus and branch matrices (internal bus indices).
    branch_names : tuple of str
        ``F-T`` (case bus numbers) for every branch row.
    iterations : int
        Newton-Raphson iterations.
    mismatch_tolerance_mva : float
        The power-flow tolerance on the bus power mismatch, MVA.
    """

    base_mva: float
    bus_number: np.ndarray
    in_service: np.ndarray
    voltage: np.ndarray
    generation: np.ndarray
    load: np.ndarray
    bus_table: np.ndarray
    branch_table: np.ndarray
    branch_names: tuple[str, ...]
    iterations: int
    mismatch_tolerance_mva: float

    def index_of(self, bus: int) -> int:
        """Internal index of a case bus number; unknown buses raise :class:`InputError`."""
        hits = np.flatnonzero(self.bus_number == bus)
        if hits.size == 0:
            raise InputError(f"the network has no bus {bus}")
        return int(hits[0])


def _check_supported(net, name: str) -> None:  # noqa: ANN001 - pandapowerNet
    for element in UNSUPPORTED_ELEMENTS:
        frame = getattr(net, element, None)
        if frame is not None and len(frame) and bool(frame["in_service"].any()):
            raise InputError(
                f"case {name!r} has in-service {element} elements, which grac does not model"
            )


def solve_power_flow(case: Case, tolerance_mva: float = 1e-8, max_iteration: int = 30) -> PowerFlow:
    """Run pandapower's power flow for a case and collect what the reductions need.

    Parameters
    ----------
    case : Case
        The case; its net is copied, never modified.
    tolerance_mva : float
        Convergence tolerance on the bus power mismatch, MVA.
    max_iteration : int
        Newton-Raphson iteration limit.

    Raises
    ------
    InputError
        If the power flow does not converge or the net has elements grac does not model.
    """
    net = copy.deepcopy(case.net)
    _check_supported(net, case.name)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            pp.runpp(
                net, algorithm="nr", tolerance_mva=tolerance_mva, max_iteration=max_iteration,
                numba=False, init="dc", calculate_voltage_angles=True,
            )
    except pp.LoadflowNotConverged:
        raise InputError(
            f"the power flow of case {case.name!r} did not converge in {max_iteration} iterations"
        ) from None
    except (UserWarning, ValueError, KeyError, IndexError) as error:
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise InputError(f"the power flow of case {case.name!r} cannot run: {first}") from None
    ppc = net._ppc
    lookup = net._pd2ppc_lookups["bus"]
    numbers = bus_numbers(net)
    n_internal = ppc["bus"].shape[0]
    bus_number = np.full(n_internal, -1, dtype=int)
    for pp_index, number in numbers.items():
        bus_number[lookup[pp_index]] = number
    base = float(ppc["baseMVA"])
    voltage = np.zeros(n_internal, dtype=complex)
    res = net.res_bus
    for pp_index in net.bus.index:
        vm, va = res.at[pp_index, "vm_pu"], res.at[pp_index, "va_degree"]
        if np.isfinite(vm):
            voltage[lookup[pp_index]] = vm * np.exp(1j * np.deg2rad(va))
    generation = np.zeros(n_internal, dtype=complex)
    for table, result in (("gen", net.res_gen), ("ext_grid", net.res_ext_grid)):
        frame = getattr(net, table)
        for index in frame.index[frame["in_service"]]:
            bus = lookup[int(frame.at[index, "bus"])]
            generation[bus] += (result.at[index, "p_mw"] + 1j * result.at[index, "q_mvar"]) / base
    load = np.zeros(n_internal, dtype=complex)
    for table, sign in (("load", 1.0), ("sgen", -1.0)):
        frame = getattr(net, table)
        if len(frame) == 0:
            continue
        result = getattr(net, f"res_{table}")
        for index in frame.index[frame["in_service"]]:
            bus = lookup[int(frame.at[index, "bus"])]
            load[bus] += sign * (result.at[index, "p_mw"] + 1j * result.at[index, "q_mvar"]) / base
    bus_table = np.array(ppc["bus"], dtype=float)
    branch_table = np.array(ppc["branch"])
    names = tuple(
        f"{bus_number[int(row[F_BUS].real)]}-{bus_number[int(row[T_BUS].real)]}"
        for row in branch_table
    )
    in_service = bus_table[:, BUS_TYPE] != NONE
    branch_table[:, BR_STATUS] = np.where(branch_table[:, BR_STATUS].real > 0, 1, 0)
    return PowerFlow(
        base_mva=base,
        bus_number=bus_number,
        in_service=in_service,
        voltage=voltage,
        generation=generation,
        load=load,
        bus_table=bus_table,
        branch_table=branch_table,
        branch_names=names,
        iterations=int(ppc.get("iterations", 0)),
        mismatch_tolerance_mva=tolerance_mva,
    )
