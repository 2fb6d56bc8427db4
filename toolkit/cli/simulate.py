"""``grac simulate`` and ``grac sensitivity``: closed-loop simulation and metric sensitivities.

The CSV of ``grac simulate --out`` has the columns ``t`` (s), then for every machine
``delta_<bus>`` (rad, synchronous frame), ``omega_<bus>`` (rad/s, deviation from synchronous speed)
and ``Pm_<bus>`` (pu), sampled every ``--dt`` s.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from toolkit.cli.options import CaseArgument, DampingOption, DyrOption, JsonOption, MachinesOption
from toolkit.errors import InputError

ScenarioOption = Annotated[
    str | None, typer.Option("--scenario", help="A named scenario of the case (e.g. d1).")
]
ControlOption = Annotated[
    str, typer.Option("--control", help="Controller: none, primitive or adaptive.")
]
ModelOption = Annotated[
    str, typer.Option("--model", help="Machine model: classical or two-axis.")
]
TEndOption = Annotated[float, typer.Option("--t-end", help="End time, s.")]
SENSITIVITY_DT = 0.01
"""Sample step of ``grac sensitivity``'s trajectories, s."""


def _check_samples(t_end: float, step: float, what: str) -> None:
    """One sentence (before anything is allocated) when t_end / step exceeds the sample limit."""
    from toolkit.simulation.integrate import MAX_SAMPLES, sample_count

    count = sample_count(0.0, t_end, step)
    if count > MAX_SAMPLES:
        shown = f"{count:,.0f}" if math.isfinite(count) else "too many"
        raise InputError(
            f"--t-end {t_end:g} s with {what} {step:g} s needs {shown} samples, more than the "
            f"limit of {MAX_SAMPLES:,}: give a larger step or a shorter --t-end"
        )


def _scenario(case, scenario, fault_bus, fault_at, clear_at, trips, impedance):  # noqa: ANN001, ANN202
    from toolkit.simulation.events import fault_scenario

    if scenario is not None and fault_bus is not None:
        raise InputError("give either --scenario or --fault-bus, not both")
    if scenario is not None:
        if fault_at is not None or clear_at is not None or trips or impedance is not None:
            raise InputError("--fault-at, --clear-at, --trip and --fault-impedance go with "
                             "--fault-bus, not with --scenario")
        return case.scenario(scenario)
    if fault_bus is None:
        raise InputError("give a disturbance: --scenario NAME or --fault-bus B with --fault-at T "
                         "and --clear-at T")
    if fault_at is None or clear_at is None:
        raise InputError("--fault-bus needs --fault-at and --clear-at")
    parsed = []
    for trip in [t for value in trips or [] for t in value.split(",") if t.strip()]:
        parts = trip.split("-")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise InputError(f"--trip takes a branch as F-T (got {trip!r})")
        parsed.append((int(parts[0]), int(parts[1])))
    z = 0j
    if impedance is not None:
        try:
            z = complex(impedance.replace(" ", ""))
        except ValueError:
            raise InputError(f"--fault-impedance must be a complex number such as 0.01j "
                             f"(got {impedance!r})") from None
        if not (math.isfinite(z.real) and math.isfinite(z.imag)):
            raise InputError("--fault-impedance must be finite")
    return fault_scenario(fault_bus, fault_at, clear_at, tuple(parsed), z)


def simulate(
    case: CaseArgument,
    control: ControlOption = ...,
    scenario: ScenarioOption = None,
    fault_bus: Annotated[int | None, typer.Option("--fault-bus", help="Faulted bus.")] = None,
    fault_at: Annotated[float | None, typer.Option("--fault-at", help="Fault time, s.")] = None,
    clear_at: Annotated[float | None, typer.Option("--clear-at", help="Clearing time, s.")] = None,
    trip: Annotated[
        list[str] | None,
        typer.Option("--trip", help="Branch F-T tripped at the clearing time (repeatable, or "
                     "comma-separated)."),
    ] = None,
    fault_impedance: Annotated[
        str | None, typer.Option("--fault-impedance", help="Fault impedance, pu (e.g. 0.01j).")
    ] = None,
    model: ModelOption = "classical",
    damping: DampingOption = None,
    t_end: TEndOption = 20.0,
    dt: Annotated[float, typer.Option("--dt", help="Sample step of the output, s.")] = 0.01,
    out: Annotated[Path | None, typer.Option("--out", help="Write the trajectory CSV.")] = None,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write a PNG figure.")] = None,
    no_limits: Annotated[
        bool, typer.Option("--no-limits", help="Switch off the mechanical power limits.")
    ] = False,
    machines: MachinesOption = None,
    dyr: DyrOption = None,
    json_output: JsonOption = False,
) -> None:
    """Simulate a case through a disturbance with a controller on every machine."""
    from toolkit.cli.output import emit_json, print_table, stdout, use_file_backend
    from toolkit.importers.resolve import resolve_case
    from toolkit.model.controllers import check_control
    from toolkit.model.machines import MODELS
    from toolkit.network import operating_point
    from toolkit.simulation.integrate import SimulationFailed
    from toolkit.simulation.integrate import simulate as run
    from toolkit.simulation.metrics import outcome

    check_control(control)
    if model not in MODELS:
        raise InputError(f"unknown model {model!r} (known: {', '.join(MODELS)})")
    if not (math.isfinite(dt) and dt > 0):
        raise InputError(f"--dt must be > 0 s (got {dt})")
    if not (math.isfinite(t_end) and t_end > 0):
        raise InputError(f"--t-end must be > 0 s (got {t_end})")
    _check_samples(t_end, dt, "--dt")
    if plot is not None and plot.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise InputError(f"--plot must name a .png, .pdf or .svg file (got {plot})")
    if control == "primitive":
        from toolkit.simulation.integrate import DEFAULT_FIXED_STEP

        _check_samples(t_end, DEFAULT_FIXED_STEP, "the primitive control's fixed step")
    resolved = resolve_case(case, machines=machines, damping=damping, addfile=dyr)
    disturbance = _scenario(resolved, scenario, fault_bus, fault_at, clear_at, trip,
                            fault_impedance)
    late = [t for t in disturbance.breakpoints if t >= t_end]
    if late:
        raise InputError(
            f"the disturbance has an event at {late[0]:g} s, not before --t-end {t_end:g} s"
        )
    if control not in ("none", "stabiliser"):
        resolved.M_over_D()
    op = operating_point(resolved)
    try:
        traj = run(op, disturbance, control=control, model=model, t_end=t_end, dt=dt,
                   limits=not no_limits)
    except SimulationFailed as error:
        raise InputError(str(error)) from None
    result = outcome(traj)
    try:
        if out is not None:
            traj.to_csv(out)
        if plot is not None:
            use_file_backend()
            from toolkit.simulation.figures import plot_trajectory

            plot_trajectory(traj, plot)
    except OSError as error:
        raise InputError(f"cannot write {error.filename}: {error.strerror}") from None
    summary = {
        "case": resolved.name,
        "scenario": disturbance.name,
        "description": disturbance.description,
        "model": model,
        "control": control,
        "limits": not no_limits,
        "t_end": t_end,
        "reference_bus": traj.reference_bus,
        **result.as_dict(),
        "quadratures": dict(traj.quadratures),
    }
    if json_output:
        emit_json(summary)
        return
    rows = [
        (bus, result.peak_swing_deg[bus], result.pm_sign_changes[bus], result.first_dip_pu[bus])
        for bus in result.peak_swing_deg
    ]
    print_table(
        f"{resolved.name} {disturbance.name}: {model} model, {control} control "
        f"(angles relative to bus {traj.reference_bus})",
        ("bus", "peak swing (deg)", "sign changes of Pm-Pm0", "first Pm dip (pu)"),
        rows,
    )
    settle = result.settling_time_s
    stdout.print(
        f"settled (1 deg) after {settle:.2f} s" if settle is not None else "not settled by the end"
    )
    stdout.print(f"largest separation {result.max_separation_deg:.1f} deg; "
                 f"{'stable' if result.stable else 'not stable'}")


def sensitivity(
    case: CaseArgument,
    scenario: Annotated[str, typer.Option("--scenario", help="A named scenario of the case.")],
    wrt: Annotated[
        str,
        typer.Option("--wrt", help="Comma-separated parameters: k1,k2,epsilon,beta,c_max,M,D, "
                     "NAME@BUS, x@F-T or lines."),
    ] = "k1,k2,epsilon,beta,c_max",
    control: Annotated[str, typer.Option("--control", help="none, primitive or adaptive.")] = (
        "adaptive"
    ),
    model: ModelOption = "classical",
    metric: Annotated[
        str,
        typer.Option("--metric", help="Metric that ranks the table: angle_error, "
                     "peak_deviation or pm_effort."),
    ] = "angle_error",
    method: Annotated[
        str, typer.Option("--method", help="forward (cost grows with the number of "
                          "parameters) or adjoint (reverse mode: cost independent of it).")
    ] = "forward",
    damping: DampingOption = None,
    t_end: TEndOption = 10.0,
    machines: MachinesOption = None,
    dyr: DyrOption = None,
    json_output: JsonOption = False,
) -> None:
    """Rank parameters by the sensitivity of a trajectory metric."""
    from toolkit.cli.output import emit_json, print_table
    from toolkit.importers.resolve import resolve_case
    from toolkit.model.closed_loop import closed_loop
    from toolkit.network import operating_point
    from toolkit.simulation.integrate import SimulationFailed, Simulator
    from toolkit.simulation.sensitivity import METRIC_UNITS, METRICS, sensitivities

    if metric not in METRICS:
        raise InputError(f"unknown metric {metric!r} (known: {', '.join(METRICS)})")
    if not (math.isfinite(t_end) and t_end > 0):
        raise InputError(f"--t-end must be > 0 s (got {t_end})")
    _check_samples(t_end, SENSITIVITY_DT, "the sample step")
    if control == "primitive":
        from toolkit.simulation.integrate import DEFAULT_FIXED_STEP

        _check_samples(t_end, DEFAULT_FIXED_STEP, "the primitive control's fixed step")
    resolved = resolve_case(case, machines=machines, damping=damping, addfile=dyr)
    disturbance = resolved.scenario(scenario)
    op = operating_point(resolved)
    loop = closed_loop(op, model=model, control=control)
    sim = Simulator(loop, disturbance, t_end=t_end, dt=SENSITIVITY_DT)
    try:
        result = sensitivities(sim, wrt, method=method)
    except SimulationFailed as error:
        raise InputError(str(error)) from None
    if json_output:
        emit_json({
            "case": resolved.name, "scenario": scenario, "model": model, "control": control,
            "method": method, "t_end": t_end,
            "metrics": {m: {"value": result.metrics[m], "unit": METRIC_UNITS[m]} for m in METRICS},
            "parameters": [
                {"name": d.name, "value": d.value, "unit": d.unit,
                 **{f"d_{m}": float(result.gradient[m][k]) for m in METRICS},
                 **{f"elasticity_{m}": float(result.elasticity(m)[k]) for m in METRICS}}
                for k, d in enumerate(result.directions)
            ],
            "ranked_by": metric,
            "ranking": [row[0] for row in result.ranked(metric)],
        })
        return
    units = {d.name: d.unit for d in result.directions}
    rows = [(name, value, units[name], grad, el) for name, value, grad, el in result.ranked(metric)]
    print_table(
        f"{resolved.name} {scenario}: sensitivity of {metric} = {result.metrics[metric]:.6g} "
        f"{METRIC_UNITS[metric]} ({model}, {control}, {t_end:g} s, {method})",
        ("parameter", "value", "unit", f"d{metric}/dθ", "elasticity (θ/J dJ/dθ)"),
        rows,
    )
