"""``grac cct``: the simulated and the certified critical clearing time of one scenario."""

from __future__ import annotations

import math
from typing import Annotated

import typer

from toolkit.cli.options import (
    BetaOption,
    CaseArgument,
    DampingOption,
    DyrOption,
    EpsilonOption,
    GainsOption,
    IbrAsOption,
    JsonOption,
    MachineDefaultsOption,
    MachinesOption,
    ScenarioHelp,
    ThetaOption,
    disturbance_options,
    parse_c_hat0,
    parse_c_max,
    parse_gains,
    resolve_disturbance,
)
from toolkit.errors import InputError

#: the adaptive controller's constants when none is given: C_hat starts at its bound, and the
#: smoothing's total contribution epsilon C_max / beta stays far below the region's levels
DEFAULT_EPSILON = 1e-5
DEFAULT_BETA = 1.0


@disturbance_options
def cct(
    case: CaseArgument,
    scenario: Annotated[str | None, typer.Option(
        "--scenario", help="A scenario with one fault and its clearing (trips at the clearing "
        "move with it). " + ScenarioHelp)] = None,
    disturbance: dict | None = None,
    control: Annotated[str, typer.Option(
        "--control", help="none (certified by the closest-UEP energy function) or adaptive "
        "(certified by a region certificate with the P_m limits).",
        metavar="none|adaptive")] = "adaptive",
    theta: ThetaOption = None,
    max_duration: Annotated[float, typer.Option(
        "--max-duration", help="Longest fault duration searched, s.")] = 2.0,
    tol: Annotated[float, typer.Option("--tol", help="Bisection tolerance, s.")] = 1e-3,
    gains: GainsOption = None,
    epsilon: EpsilonOption = None,
    beta: BetaOption = None,
    c_max: Annotated[str | None, typer.Option(
        "--c-max", help="C_max in pu for every machine, or 'rating' (each machine's rating; "
        "default: 1.05 C_i rounded up).")] = None,
    c_hat0: Annotated[str, typer.Option(
        "--c-hat0", help="C_hat before the fault in pu, or 'bound' (each machine's C_i).")
    ] = "bound",
    dp_hat0: Annotated[float | None, typer.Option(
        "--dp-hat0", help="dP_hat before the fault, pu.")] = None,
    pm_min: Annotated[float, typer.Option("--pm-min", help="Lower P_m limit, pu.")] = 0.0,
    pm_max_ratio: Annotated[float, typer.Option(
        "--pm-max-ratio", help="Upper P_m limit over the pre-fault P_m.")] = 1.05,
    damping: DampingOption = None,
    machines: MachinesOption = None,
    dyr: DyrOption = None,
    ibr_as: IbrAsOption = None,
    machine_defaults: MachineDefaultsOption = None,
    json_output: JsonOption = False,
) -> None:
    """Simulated and certified critical clearing time of a scenario, and their ratio."""
    from toolkit.certificates.build import CertifyOptions
    from toolkit.certified_clearing.cct import certified_clearing
    from toolkit.cli.output import emit_json, stdout
    from toolkit.importers import resolve_case

    for name, value in (("--max-duration", max_duration), ("--tol", tol),
                        ("--epsilon", epsilon), ("--beta", beta), ("--theta", theta),
                        ("--pm-min", pm_min), ("--pm-max-ratio", pm_max_ratio),
                        ("--dp-hat0", dp_hat0)):
        if value is not None and not math.isfinite(value):
            raise InputError(f"{name} must be a finite number (got {value})")
    if max_duration <= 0 or tol <= 0:
        raise InputError("--max-duration and --tol must be positive")
    resolved, chosen = resolve_disturbance(
        resolve_case(case, machines=machines, damping=damping, addfile=dyr, ibr_as=ibr_as,
                     machine_defaults=machine_defaults),
        scenario, disturbance, required=True)
    scenario = chosen.name
    c_max_value = parse_c_max(c_max)
    c_hat_value = parse_c_hat0(c_hat0)
    options = CertifyOptions(
        gains=parse_gains(gains), c_max=c_max_value, c_hat0=c_hat_value, dp_hat0=dp_hat0,
        epsilon=DEFAULT_EPSILON if epsilon is None else epsilon,
        beta=DEFAULT_BETA if beta is None else beta)
    result = certified_clearing(resolved, scenario, control, options=options, theta_deg=theta,
                                max_duration=max_duration, tol=tol,
                                pm_limits=(pm_min, pm_max_ratio))
    if json_output:
        emit_json(result.record())
        return
    ratio = result.ratio
    capped = " (capped: stable at the longest)" if result.simulated_capped else ""
    stdout.print(f"{resolved.name}, {scenario}, control {control}")
    stdout.print(f"  simulated CCT: {result.cct_simulated_s:.4g} s{capped}")
    stdout.print(f"  certified CCT: {result.cct_certified_s:.4g} s ({result.method}); "
                 f"limiting machines {', '.join(map(str, result.machines_limiting)) or '-'}")
    stdout.print("  ratio certified/simulated: "
                 + ("-" if ratio is None else f"{ratio:.3g}"))
    stdout.print(f"  {result.note}")
