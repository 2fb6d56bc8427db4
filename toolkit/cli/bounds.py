"""``grac bounds CASE``: the interconnection bounds C_i (paper, exact, regional by SDP)."""

from __future__ import annotations

import sys
from collections.abc import Iterable
from typing import Annotated

import typer

from toolkit.cli.options import (
    CaseArgument,
    DampingOption,
    DyrOption,
    IbrAsOption,
    JsonOption,
    MachineDefaultsOption,
    MachinesOption,
    ScenarioHelp,
    disturbance_options,
    resolve_disturbance,
)
from toolkit.errors import InputError

ScenarioOption = Annotated[
    str | None,
    typer.Option("--scenario", help="Use this scenario's post-fault network (reference state: "
                 "the operating point). " + ScenarioHelp),
]
ThetaOption = Annotated[
    float | None,
    typer.Option("--theta", help="Regional bound: |delta_ij - delta_ij^r| <= THETA degrees for "
                 "every pair (0 < THETA < 180).", metavar="DEG"),
]
EmfBandOption = Annotated[
    float | None,
    typer.Option("--emf-band", help="EMFs in [(1-F) E, (1+F) E], 0 <= F < 1 (default: fixed).",
                 metavar="F"),
]


def _g(value: float | None, digits: int = 4) -> str:
    """A compact number for the table ("-" for a missing one)."""
    return "-" if value is None else f"{value:.{digits}g}"


def _progress(items: Iterable[int]) -> Iterable[int]:
    """Show a progress bar on stderr for the regional SDPs when it is a terminal."""
    if sys.stderr.isatty():
        from rich.progress import track

        from toolkit.cli.output import stderr

        return track(list(items), description="regional SDPs", transient=True, console=stderr)
    return items


@disturbance_options
def bounds(
    case: CaseArgument,
    scenario: ScenarioOption = None,
    disturbance: dict | None = None,
    theta: ThetaOption = None,
    emf_band: EmfBandOption = None,
    damping: DampingOption = None,
    machines: MachinesOption = None,
    dyr: DyrOption = None,
    ibr_as: IbrAsOption = None,
    machine_defaults: MachineDefaultsOption = None,
    region_method: Annotated[str, typer.Option(
        "--region-method", help="How --theta bounds are computed: window (partition of the "
        "window position, exact in the limit, scales to thousands of machines) or sdp "
        "(relaxation, small cases).", metavar="window|sdp")] = "window",
    json_output: JsonOption = False,
) -> None:
    """Interconnection bounds C_i of every machine: paper (eqn 12), exact supremum, regional."""
    from toolkit.bounds.problem import bound_problem, check_emf_band, check_theta
    from toolkit.bounds.report import machine_bounds
    from toolkit.cli.output import emit_json, print_table, stdout
    from toolkit.importers.resolve import resolve_case
    from toolkit.network.operating_point import operating_point

    if region_method not in ("window", "sdp"):
        raise InputError(f"--region-method must be window or sdp (got {region_method!r})")
    check_emf_band(emf_band)
    if theta is not None:
        check_theta(theta)
    resolved, chosen = resolve_disturbance(
        resolve_case(case, machines=machines, damping=damping, addfile=dyr,
                     ibr_as=ibr_as, machine_defaults=machine_defaults), scenario, disturbance)
    op = operating_point(resolved)
    problem = bound_problem(op, scenario=chosen and chosen.name, emf_band=emf_band)
    records = machine_bounds(problem, theta, progress=_progress, method=region_method)
    if json_output:
        emit_json({"case": op.case.name, "network": problem.label, "theta_deg": theta,
                   "emf_band": emf_band or 0.0, "units": "pu of the system base",
                   "machines": records})
        return
    columns = ["bus", "P_ref", "C_paper", "C_exact"]
    if theta is not None:
        columns += ["C_region", "lower", "gap",
                    "λ2/λ1" if region_method == "sdp" else "intervals"]
    columns.append("ok")
    rows = []
    for r in records:
        row = [r["bus"], _g(r["P_ref"]), _g(r["C_paper"]), _g(r["C_exact"])]
        if theta is not None:
            row += [_g(r["C_region"]), _g(r["C_region_lower"]), _g(r["gap"], 1),
                    _g(r["eigenvalue_ratio"], 1) if region_method == "sdp"
                    else str(r["intervals"])]
        row.append("yes" if r["verified"] else "NO")
        rows.append(row)
    title = f"{problem.label}: |f_i| <= C_i (pu, system base {op.case.base_mva:g} MVA)"
    if theta is not None:
        title += f", regional |δ_ij - δ_ij^r| <= {theta:g}°"
    print_table(title, columns, rows)
    for r in records:
        if r["reason"]:
            stdout.print(f"bus {r['bus']}: {r['reason']}")
