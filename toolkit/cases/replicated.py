"""The replicated New England family: ``k`` copies of ne39 joined by tie lines, N = 10 k machines.

A scale test bed with the paper's system inside it. Copy 0 *is* ne39 (same network, dispatch and
machine data), so ``ne39x1`` reproduces ne39 exactly; copies 1 .. k-1 are ne39 again, with
generated machine data (inertia and transient reactance of each machine scaled by factors drawn
uniformly from [0.85, 1.15] and [0.9, 1.1], seeded, so a case is the same on every machine) and
their slack generator turned into a PV generator at ne39's slack dispatch, so every copy balances
itself and the ties carry little power. Copy ``c`` numbers its buses ``100 c + b`` (b = 1 .. 39)
and its machines ``10 c + m``. Consecutive copies are joined by two tie lines, bus 16 to bus 16
and bus 3 to bus 3, each with the series impedance of ne39's line 16-17 times ``tie_factor``.

The scenarios are ne39's ``d1`` and ``d2`` in copy 0.

Examples
--------
>>> case = replicated_ne39(2)
>>> len(case.machines), case.buses[:3], case.buses[10:13]
(20, (30, 31, 32), (130, 131, 132))
"""

from __future__ import annotations

import math

from toolkit.cases.case import Case
from toolkit.cases.records import MachineRecord
from toolkit.errors import InputError

__all__ = ["MAX_COPIES", "replicated_ne39", "replicated_name"]

#: most copies (2000 machines)
MAX_COPIES = 200
#: the tie lines between consecutive copies: (bus in copy c, bus in copy c + 1)
TIES = ((16, 16), (3, 3))


def replicated_name(copies: int) -> str:
    """The built-in name of the family member with ``copies`` copies (``ne39x20``)."""
    return f"ne39x{copies}"


def _machines(copies: int, seed: int) -> tuple[MachineRecord, ...]:
    import numpy as np

    from toolkit.cases.builtin import DATA
    from toolkit.cases.records import read_records

    base = tuple(read_records(DATA / "ne39_machines.csv", MachineRecord))
    rng = np.random.default_rng(seed)
    out: list[MachineRecord] = []
    for c in range(copies):
        inertia = rng.uniform(0.85, 1.15, len(base)) if c else np.ones(len(base))
        reactance = rng.uniform(0.9, 1.1, len(base)) if c else np.ones(len(base))
        for k, m in enumerate(base):
            out.append(m.model_copy(update={
                "machine": 10 * c + m.machine, "bus": 100 * c + m.bus,
                "H_s": float(m.H_s * inertia[k]), "xdp_pu": float(m.xdp_pu * reactance[k]),
                "xqp_pu": None if m.xqp_pu is None else float(m.xqp_pu * reactance[k]),
            }))
    return tuple(out)


def _network(copies: int, tie_factor: float):  # noqa: ANN202 - pandapowerNet
    import pandapower as pp
    from pandapower.toolbox import merge_nets

    from toolkit.cases.builtin import _ne39_net

    base = _ne39_net()
    pp.runpp(base, init="flat", calculate_voltage_angles=True)
    slack_p = float(base.res_ext_grid.p_mw.iloc[0])
    line = base.line[(base.line.from_bus == 15) & (base.line.to_bus == 16)].iloc[0]
    net = pp.create_empty_network(sn_mva=float(base.sn_mva), f_hz=float(base.f_hz))
    for c in range(copies):
        part = _ne39_net()
        part.bus["name"] = [str(100 * c + int(name)) for name in part.bus["name"]]
        if c:
            grid = part.ext_grid.iloc[0]
            pp.create_gen(part, int(grid.bus), p_mw=slack_p, vm_pu=float(grid.vm_pu),
                          name=f"slack of copy {c}")
            part.ext_grid.drop(part.ext_grid.index, inplace=True)
        net = part if c == 0 else merge_nets(net, part, validate=False, merge_results=False,
                                                     std_prio_on_net1=True)
    index = {int(name): int(i) for i, name in zip(net.bus.index, net.bus["name"], strict=True)}
    for c in range(copies - 1):
        for a, b in TIES:
            pp.create_line_from_parameters(
                net, index[100 * c + a], index[100 * (c + 1) + b], length_km=1.0,
                r_ohm_per_km=float(line.r_ohm_per_km * line.length_km) * tie_factor,
                x_ohm_per_km=float(line.x_ohm_per_km * line.length_km) * tie_factor,
                c_nf_per_km=0.0, max_i_ka=10.0, name=f"tie {c}-{c + 1} at bus {a}",
            )
    return net


def replicated_ne39(copies: int, seed: int = 0, tie_factor: float = 1.0) -> Case:
    """``copies`` copies of ne39 joined by tie lines (module docstring); ``10 copies`` machines.

    Parameters
    ----------
    copies : int
        Number of copies, 1 to :data:`MAX_COPIES`.
    seed : int
        Seed of the generated machine data of copies 1 and up.
    tie_factor : float
        Series impedance of each tie line in units of ne39's line 16-17 (> 0).
    """
    from toolkit.cases.builtin import NE39_DAMPING_NOTE, NE39_DAMPING_PU, ne39

    if isinstance(copies, bool) or not isinstance(copies, int) or not 1 <= copies <= MAX_COPIES:
        raise InputError(f"the replicated ne39 family has 1 to {MAX_COPIES} copies "
                         f"(got {copies!r})")
    if not (math.isfinite(tie_factor) and tie_factor > 0):
        raise InputError(f"the tie-line impedance factor must be > 0 (got {tie_factor})")
    machines = _machines(copies, seed)
    reference = ne39()
    return Case(
        name=replicated_name(copies),
        description=(f"{copies} copies of the New England system joined by tie lines "
                     f"({10 * copies} machines; copies 1 and up with generated machine data)"),
        net=_network(copies, tie_factor),
        machines=machines,
        damping_pu=(NE39_DAMPING_PU,) * len(machines),
        damping_note=NE39_DAMPING_NOTE,
        f_hz=60.0,
        scenarios=dict(reference.scenarios),
    )
