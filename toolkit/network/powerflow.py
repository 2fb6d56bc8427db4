"""Power flow (pandapower) and the network data the reductions need.

:func:`solve_power_flow` runs pandapower's Newton-Raphson power flow on a copy of the case's net and
returns a :class:`PowerFlow`: bus voltages, generator injections and load powers by case bus number,
and the branch and bus tables of pandapower's internal (MATPOWER-format) case, from which the bus
admittance matrix of any topology is rebuilt.
"""

from __future__ import annotations

import copy
import warnings

import numpy as np
import pandapower as pp
from pandapower.pypower.idx_brch import BR_STATUS, F_BUS, T_BUS
from pandapower.pypower.idx_bus import BUS_TYPE, NONE

from toolkit.cases.case import Case, bus_numbers
from toolkit.errors import InputError
from toolkit.network.checks import check_branches, check_injections, check_islands
from toolkit.network.data import PowerFlow  # defined with the other data types, numpy only

# PowerFlow is defined in toolkit.network.data and documented here
__all__ = ["PowerFlow", "UNSUPPORTED_ELEMENTS", "solve_power_flow"]

UNSUPPORTED_ELEMENTS = ("ward", "xward", "dcline", "storage", "motor", "asymmetric_load", "svc")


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
        If the power flow does not converge, the net has elements grac does not model, or its
        data are unusable (non-finite loads or branch data, zero-impedance branches, every
        reactance negative, buses with machines or loads cut off from the slack bus).
    """
    net = copy.deepcopy(case.net)
    _check_supported(net, case.name)
    check_injections(net, case.name)
    net["_ppc"] = None  # pandapower stores its internal case here before it solves
    failure = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            pp.runpp(
                net, algorithm="nr", tolerance_mva=tolerance_mva, max_iteration=max_iteration,
                numba=False, init="dc", calculate_voltage_angles=True,
            )
    except pp.LoadflowNotConverged:
        failure = f"the power flow of case {case.name!r} did not converge in {max_iteration} " \
                  "iterations"
    except (UserWarning, ValueError, KeyError, IndexError, ArithmeticError) as error:
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        failure = f"the power flow of case {case.name!r} cannot run: {first}"
    ppc = net["_ppc"] if "_ppc" in net else None
    if ppc is None or "branch" not in ppc:
        raise InputError(failure or f"the power flow of case {case.name!r} cannot run")
    lookup = net._pd2ppc_lookups["bus"]
    numbers = bus_numbers(net)
    n_internal = ppc["bus"].shape[0]
    bus_number = np.full(n_internal, -1, dtype=int)
    for pp_index, number in numbers.items():
        bus_number[lookup[pp_index]] = number
    # the data problems pandapower crashes on, or solves without a word, come before its result
    check_branches(ppc["branch"], bus_number, case.name)
    check_islands(net, ppc["branch"], ppc["bus"], lookup, bus_number, case.buses, case.name)
    if failure is not None:
        raise InputError(failure)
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
