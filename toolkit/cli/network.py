"""``grac network CASE``: the operating point and the intact reduced network."""

from __future__ import annotations

from typing import TYPE_CHECKING

from toolkit.cli.options import (
    CaseArgument,
    DampingOption,
    DyrOption,
    IbrAsOption,
    JsonOption,
    MachineDefaultsOption,
    MachinesOption,
)

if TYPE_CHECKING:
    from toolkit.network.operating_point import OperatingPoint


def network_summary(op: OperatingPoint) -> dict:
    """The JSON document of ``grac network``: machines in case order, system base unless said.

    Fields per machine: ``bus``, ``mva_base`` (the machine's rating S_m, MVA), ``H_machine_s``
    (H on the machine's own base, s: the value data sheets and ANDES show), ``H_s`` (H on the
    system base, ``H S_m / S_b``, s), ``M`` (pu s^2/rad), ``D`` (pu s/rad), ``E`` (pu),
    ``delta0`` (rad), ``Pm0`` (pu), ``infinite_bus``; ``G`` and ``B`` (pu) indexed like machines;
    ``warnings``: the plausibility warnings (:mod:`toolkit.network.plausibility`), one sentence
    each. Infinite buses have null ``H_machine_s``, ``H_s``, ``M`` and ``D``.
    """
    from toolkit.network.plausibility import plausibility_warnings

    case = op.case
    machines = []
    for k, machine in enumerate(case.machines):
        finite = not machine.infinite_bus
        machines.append(
            {
                "bus": machine.bus,
                "mva_base": float(machine.mva_base),
                "H_machine_s": float(machine.H_s) if finite else None,
                "H_s": float(case.H_system[k]) if finite else None,
                "M": float(case.M[k]) if finite else None,
                "D": float(case.D[k]) if finite else None,
                "E": float(op.E[k]),
                "delta0": float(op.delta0[k]),
                "Pm0": float(op.Pm0[k]),
                "infinite_bus": machine.infinite_bus,
            } | ({"unit": machine.unit, "label": machine.label} if case.multi_unit else {})
        )
    return {
        "case": case.name,
        "base_mva": case.base_mva,
        "f_hz": case.f_hz,
        "damping_note": case.damping_note,
        "machines": machines,
        "G": op.reduced.G.tolist(),
        "B": op.reduced.B.tolist(),
        "warnings": plausibility_warnings(op),
    } | ({"notes": list(case.notes)} if case.notes else {})


def network(
    case: CaseArgument,
    damping: DampingOption = None,
    machines: MachinesOption = None,
    dyr: DyrOption = None,
    ibr_as: IbrAsOption = None,
    machine_defaults: MachineDefaultsOption = None,
    json_output: JsonOption = False,
) -> None:
    """Show the operating point and the intact reduced network of a case.

    H is shown on each machine's own base (S_m, shown too), M, D, E and the powers on the system
    base. Implausible data (:mod:`toolkit.network.plausibility`) are warned about on stderr.
    """
    import numpy as np

    from toolkit.cli.output import emit_json, print_table, print_warnings, stdout
    from toolkit.importers.resolve import resolve_case
    from toolkit.network.operating_point import operating_point

    op = operating_point(resolve_case(case, machines=machines, damping=damping, addfile=dyr,
                                     ibr_as=ibr_as, machine_defaults=machine_defaults))
    summary = network_summary(op)
    print_warnings(summary["warnings"])
    if json_output:
        emit_json(summary)
        return
    rows = []
    for m in summary["machines"]:
        rows.append(
            (
                m.get("label", m["bus"]),
                m["mva_base"],
                "inf" if m["H_machine_s"] is None else m["H_machine_s"],
                "-" if m["M"] is None else m["M"],
                "-" if m["D"] is None else m["D"],
                m["E"],
                float(np.rad2deg(m["delta0"])),
                m["Pm0"],
            )
        )
    print_table(
        f"{op.case.name}: operating point (system base {op.case.base_mva:g} MVA, "
        f"{op.case.f_hz:g} Hz)",
        ("bus", "S_m (MVA)", "H (s, machine base)", "M (pu s²/rad)", "D (pu s/rad)", "E (pu)",
         "δ0 (deg)", "Pm0 (pu)"),
        rows,
    )
    buses = list(op.case.labels)
    magnitude = np.abs(op.reduced.Y)
    print_table(
        "|Y_ij| of the reduced network (pu)",
        ("bus", *buses),
        [(b, *map(float, row)) for b, row in zip(buses, magnitude, strict=True)],
    )
    stdout.print(f"damping: {op.case.damping_note}")
    for note in op.case.notes:
        stdout.print(f"note: {note}")
