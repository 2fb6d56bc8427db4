"""``grac network CASE``: the operating point and the intact reduced network."""

from __future__ import annotations

from typing import TYPE_CHECKING

from toolkit.cli.options import CaseArgument, DampingOption, DyrOption, JsonOption, MachinesOption

if TYPE_CHECKING:
    from toolkit.network.operating_point import OperatingPoint


def network_summary(op: OperatingPoint) -> dict:
    """The JSON document of ``grac network``: machines in case order, all on the system base.

    Fields per machine: ``bus``, ``H_s`` (s), ``M`` (pu s^2/rad), ``D`` (pu s/rad), ``E`` (pu),
    ``delta0`` (rad), ``Pm0`` (pu), ``infinite_bus``; ``G`` and ``B`` (pu) indexed like machines.
    Infinite buses have null ``H_s``, ``M`` and ``D``.
    """
    case = op.case
    machines = []
    for k, machine in enumerate(case.machines):
        finite = not machine.infinite_bus
        machines.append(
            {
                "bus": machine.bus,
                "H_s": float(case.H_system[k]) if finite else None,
                "M": float(case.M[k]) if finite else None,
                "D": float(case.D[k]) if finite else None,
                "E": float(op.E[k]),
                "delta0": float(op.delta0[k]),
                "Pm0": float(op.Pm0[k]),
                "infinite_bus": machine.infinite_bus,
            }
        )
    return {
        "case": case.name,
        "base_mva": case.base_mva,
        "f_hz": case.f_hz,
        "damping_note": case.damping_note,
        "machines": machines,
        "G": op.reduced.G.tolist(),
        "B": op.reduced.B.tolist(),
    }


def network(
    case: CaseArgument,
    damping: DampingOption = None,
    machines: MachinesOption = None,
    dyr: DyrOption = None,
    json_output: JsonOption = False,
) -> None:
    """Show the operating point and the intact reduced network of a case."""
    import numpy as np

    from toolkit.cli.output import emit_json, print_table, stdout
    from toolkit.importers.resolve import resolve_case
    from toolkit.network.operating_point import operating_point

    op = operating_point(resolve_case(case, machines=machines, damping=damping, addfile=dyr))
    summary = network_summary(op)
    if json_output:
        emit_json(summary)
        return
    rows = []
    for m in summary["machines"]:
        rows.append(
            (
                m["bus"],
                "inf" if m["H_s"] is None else m["H_s"],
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
        ("bus", "H (s)", "M (pu s²/rad)", "D (pu s/rad)", "E (pu)", "δ0 (deg)", "Pm0 (pu)"),
        rows,
    )
    buses = [str(b) for b in op.case.buses]
    magnitude = np.abs(op.reduced.Y)
    print_table(
        "|Y_ij| of the reduced network (pu)",
        ("bus", *buses),
        [(b, *map(float, row)) for b, row in zip(buses, magnitude, strict=True)],
    )
    stdout.print(f"damping: {op.case.damping_note}")
