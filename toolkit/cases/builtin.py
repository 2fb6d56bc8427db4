"""The built-in cases, loadable by name: ``ne39``, ``wscc9`` and ``smib``.

Each builder returns a fresh :class:`~toolkit.cases.case.Case`; the data files ship in
``toolkit/cases/data``. Its net (pandapower) is built on first use: the network data, power flow
and intact reduction of a built-in case are cached (:mod:`toolkit.cases.cache`), so that a case
whose cache entry is filled loads and solves without importing pandapower.

Examples
--------
>>> case = load_case("wscc9")
>>> case.buses
(1, 2, 3)
"""

from __future__ import annotations

import copy
import functools
import math
from collections.abc import Callable
from importlib.resources import files
from pathlib import Path

from toolkit.cases.cache import BuiltinNetwork
from toolkit.cases.case import Case
from toolkit.cases.records import ExciterRecord, MachineRecord, read_records
from toolkit.cases.scenario import ClearFault, Fault, Scenario, TripBranch
from toolkit.errors import InputError

DATA = Path(str(files("toolkit.cases") / "data"))

NE39_DAMPING_PU = 1.0
NE39_DAMPING_NOTE = (
    "The source (Athay, Podmore, Virmani 1979) gives no damping. The paper's controller needs "
    "D_i > 0 and uses M_i/D_i, so grac assumes a light uniform D = 1 pu (pu power per pu speed) on "
    "each machine's own 1000 MVA base, the usual stand-in for damper windings and load frequency "
    "dependence in the classical model: M_i/D_i = 2 H_i / D = 4.9 to 8.4 s for machines 1-9 and "
    "100 s for machine 10."
)
WSCC9_DAMPING_PU = 1.0
WSCC9_DAMPING_NOTE = (
    "Anderson and Fouad give no damping for the classical 9-bus data. grac assumes a light uniform "
    "D = 1 pu on the 100 MVA base on which the data are tabulated, so that the controller's "
    "M_i/D_i = 2 H_i / D = 47.3, 12.8 and 6.0 s exist."
)
SMIB_DAMPING_PU = 2.0
SMIB_DAMPING_NOTE = (
    "A textbook single-machine example: D = 2 pu on the 100 MVA machine base (M/D = 2H/D = 5 s), "
    "so the analytic small-signal mode is lightly damped."
)


@functools.cache
def _pandapower_network(name: str):  # noqa: ANN202 - pandapowerNet
    """pandapower's built-in network (parsed once per process; callers get a deep copy)."""
    import pandapower.networks as pn

    return getattr(pn, name)()


def _network(name: str):  # noqa: ANN202 - pandapowerNet
    return copy.deepcopy(_pandapower_network(name))


def _ne39_net():  # noqa: ANN202 - pandapowerNet
    return _network("case39")


def _wscc9_net():  # noqa: ANN202 - pandapowerNet
    net = _network("case9")
    # MATPOWER's case9 sets every generator to 1 pu; Anderson and Fouad's operating point has
    # 1.04, 1.025 and 1.025 pu at buses 1, 2 and 3.
    net.ext_grid["vm_pu"] = 1.04
    net.gen["vm_pu"] = 1.025
    return net


def ne39() -> Case:
    """The New England 39-bus, 10-machine system.

    Network and dispatch: MATPOWER ``case39`` (pandapower). Machines: Athay, Podmore and Virmani
    (1979) as tabulated by Pai (1989), machine i at bus 29 + i, all on a 1000 MVA machine base;
    IEEE DC1 exciters on machines 1-9.
    """
    machines = tuple(read_records(DATA / "ne39_machines.csv", MachineRecord))
    exciters = tuple(read_records(DATA / "ne39_exciters.csv", ExciterRecord))
    six_cycles = 6.0 / 60.0
    scenarios = {
        "d1": Scenario(
            "d1",
            "paper's disturbance 1: three-phase bolted fault at bus 2 at 0.5 s, cleared at 0.6 s "
            "by tripping line 1-2",
            (Fault(bus=2, at=0.5), ClearFault(bus=2, at=0.6), TripBranch(1, 2, at=0.6)),
        ),
        "d2": Scenario(
            "d2",
            "paper's disturbance 2: three-phase bolted fault at bus 26 at 0.5 s, cleared after six "
            "cycles by tripping line 25-26",
            (
                Fault(bus=26, at=0.5),
                ClearFault(bus=26, at=0.5 + six_cycles),
                TripBranch(25, 26, at=0.5 + six_cycles),
            ),
        ),
    }
    return Case(
        name="ne39",
        description="New England 39-bus system: MATPOWER case39 with Athay/Pai machine data",
        net=BuiltinNetwork("ne39", _ne39_net),
        machines=machines,
        damping_pu=(NE39_DAMPING_PU,) * len(machines),
        damping_note=NE39_DAMPING_NOTE,
        f_hz=60.0,
        exciters=exciters,
        scenarios=scenarios,
    )


def wscc9() -> Case:
    """The WSCC 3-machine 9-bus system (Anderson and Fouad), classical data on 100 MVA.

    Network and dispatch: MATPOWER ``case9``, the same system in MATPOWER's bus numbering (Anderson
    and Fouad's bus 7 is bus 8 here, their line 5-7 is line 8-9), with their generator voltages
    (1.04, 1.025, 1.025 pu). Two-axis data: Sauer and Pai.
    """
    machines = tuple(read_records(DATA / "wscc9_machines.csv", MachineRecord))
    clear = 0.1 + 5.0 / 60.0
    scenarios = {
        "f8": Scenario(
            "f8",
            "three-phase bolted fault at bus 8 at 0.1 s, cleared after five cycles by tripping "
            "line 8-9 (Anderson and Fouad's fault near bus 7 cleared by opening line 5-7)",
            (Fault(bus=8, at=0.1), ClearFault(bus=8, at=clear), TripBranch(8, 9, at=clear)),
        )
    }
    return Case(
        name="wscc9",
        description="WSCC 3-machine 9-bus system (Anderson and Fouad) on MATPOWER case9",
        net=BuiltinNetwork("wscc9", _wscc9_net),
        machines=machines,
        damping_pu=(WSCC9_DAMPING_PU,) * len(machines),
        damping_note=WSCC9_DAMPING_NOTE,
        f_hz=60.0,
        scenarios=scenarios,
    )


SMIB_P_PU = 0.9
SMIB_LINE_X_PU = 1.0
SMIB_H_S = 5.0
SMIB_XDP_PU = 0.3


def smib() -> Case:
    """One machine on an infinite bus through two parallel lines.

    Machine: H = 5 s, x'_d = 0.3 pu, r_a = 0 on 100 MVA, at bus 1 with P = 0.9 pu and |V| = 1 pu.
    Two lossless lines of x = 1.0 pu each (0.5 pu together) to the infinite bus 2 (1 pu, 0 rad).
    The analytic equilibrium angle and small-signal frequency are in the tests and the docs.
    """
    machines = (
        MachineRecord(machine=1, bus=1, mva_base=100.0, H_s=SMIB_H_S, xdp_pu=SMIB_XDP_PU),
        MachineRecord(
            machine=2, bus=2, mva_base=100.0, H_s=math.inf, xdp_pu=0.0, infinite_bus=True
        ),
    )
    scenarios = {
        "f1": Scenario(
            "f1",
            "three-phase bolted fault at bus 1 at 0.1 s, cleared at 0.2 s by tripping circuit 2 "
            "of line 1-2",
            (Fault(bus=1, at=0.1), ClearFault(bus=1, at=0.2), TripBranch(1, 2, at=0.2, circuit=2)),
        )
    }
    return Case(
        name="smib",
        description="single machine on an infinite bus through two parallel lines",
        net=BuiltinNetwork("smib", _smib_net),
        machines=machines,
        damping_pu=(SMIB_DAMPING_PU, 0.0),
        damping_note=SMIB_DAMPING_NOTE,
        f_hz=60.0,
        scenarios=scenarios,
    )


def _smib_net():  # noqa: ANN202 - pandapowerNet
    import pandapower as pp

    net = pp.create_empty_network(sn_mva=100.0, f_hz=60.0)
    vn_kv = 100.0
    z_base = vn_kv**2 / 100.0
    b1 = pp.create_bus(net, vn_kv=vn_kv, name="1")
    b2 = pp.create_bus(net, vn_kv=vn_kv, name="2")
    for _ in range(2):
        pp.create_line_from_parameters(
            net, b1, b2, length_km=1.0, r_ohm_per_km=0.0, x_ohm_per_km=SMIB_LINE_X_PU * z_base,
            c_nf_per_km=0.0, max_i_ka=10.0,
        )
    pp.create_gen(net, b1, p_mw=SMIB_P_PU * 100.0, vm_pu=1.0)
    pp.create_ext_grid(net, b2, vm_pu=1.0, va_degree=0.0)
    return net


BUILTIN_CASES: dict[str, Callable[[], Case]] = {"ne39": ne39, "wscc9": wscc9, "smib": smib}


def load_case(name: str, damping: float | None = None) -> Case:
    """Load a built-in case by name, optionally with a uniform damping (pu, machine base).

    Parameters
    ----------
    name : str
        ``ne39``, ``wscc9`` or ``smib``; or ``ne39xK``, K copies of ne39 joined by tie lines
        (:func:`toolkit.cases.replicated.replicated_ne39`, 10 K machines).
    damping : float, optional
        D in pu power per pu speed on each machine's own base, for every machine; the case's
        documented default when omitted.

    Raises
    ------
    InputError
        For an unknown name or a negative damping.
    """
    if name.startswith("ne39x") and name[5:].isdigit():
        from toolkit.cases.replicated import replicated_ne39

        return replicated_ne39(int(name[5:])).with_damping(damping)
    try:
        builder = BUILTIN_CASES[name]
    except KeyError:
        known = ", ".join(sorted(BUILTIN_CASES))
        raise InputError(f"unknown case {name!r} (known: {known}, and ne39xK for K copies of "
                         "ne39)") from None
    return builder().with_damping(damping)
