"""``grac simulate`` and ``grac sensitivity``: closed-loop simulation and metric sensitivities.

The CSV of ``grac simulate --out`` has the columns ``t`` (s), then for every machine
``delta_<bus>`` (rad, synchronous frame), ``omega_<bus>`` (rad/s, deviation from synchronous speed)
and ``Pm_<bus>`` (pu), sampled every ``--dt`` s.

Both commands take the controller options of :mod:`toolkit.cli.controller_options` (``--k1``,
``--c-max``, ... and ``--certificate``); after a run with ``--certificate``, ``grac simulate``
reports the largest ratio of each certified bound reached
(:func:`toolkit.certificates.controller.bound_report`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from toolkit.cli.controller_options import (
    CertificateOption,
    choose_controller,
    control_help,
    control_name,
    controller_options,
)
from toolkit.cli.options import (
    MODEL_HELP,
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
    str | None, typer.Option("--scenario", help=ScenarioHelp + " With --certificate and no "
                             "disturbance given, the certificate's.")
]
ControlOption = Annotated[
    str | None, typer.Option("--control", help=control_help("simulate")[:-1] + "; required, "
                             "with --certificate adaptive by default.")
]
ModelOption = Annotated[
    str, typer.Option("--model", help="Machine model: " + MODEL_HELP)
]
TEndOption = Annotated[float, typer.Option("--t-end", help="End time, s.")]
AntiWindupOption = Annotated[
    bool, typer.Option("--anti-windup/--no-anti-windup", help="Stop the adaptive laws while the "
                       "demanded P_m is saturated and adapting would deepen it (conditional "
                       "integration, on by default; no effect without the P_m limits); "
                       "--no-anti-windup is the paper's law.")
]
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


def _scenario(case, scenario, disturbance):  # noqa: ANN001, ANN202
    """The case knowing the disturbance of ``--scenario`` or the fault options, and it."""
    return resolve_disturbance(case, scenario, disturbance, required=True)


def _certified_scenario(choice, scenario, fault_bus, custom=True):  # noqa: ANN001, ANN202
    """``--scenario``, or with a certificate and no disturbance given the certificate's."""
    certified = choice.certified
    if certified is None or scenario is not None or fault_bus is not None:
        return scenario
    default = certified.default_scenario()
    if default is None and len(certified.scenarios) > 1:
        raise InputError(f"{certified.source} certifies {len(certified.scenarios)} contingencies: "
                         f"give --scenario, one of them (e.g. {certified.scenarios[0]!r})")
    if default is None:
        raise InputError(f"{certified.source} certifies the undisturbed network (no scenario): "
                         "give a disturbance, --scenario NAME"
                         + (" or --fault-bus B" if custom else ""))
    return default


def _controller_json(loop) -> dict:  # noqa: ANN001
    """The controller values of a closed loop, per controlled machine."""
    return {"buses": list(loop.model.dynamic_buses),
            **{name: values.tolist() for name, values in loop.controller.items()}}


def _print_bounds(report) -> None:  # noqa: ANN001
    """The certified-bounds table of a run and a verdict."""
    from toolkit.certificates.controller import BOUND_QUANTITIES
    from toolkit.cli.output import print_table, stdout

    def number(value: float | None) -> str:
        return "-" if value is None else f"{value:.4g}"

    rows = []
    for name, bound in report.bounds.items():
        where = (f"{bound.pair[0]}-{bound.pair[1]}" if bound.pair else
                 "-" if bound.bus is None else str(bound.bus))
        rows.append((BOUND_QUANTITIES[name], number(bound.ratio), where, number(bound.t),
                     number(bound.value), number(bound.bound), bound.unit))
    member = f", member {report.member!r}" if report.member else ""
    scenario = report.scenario or "no disturbance"
    if report.t0 is None:
        stdout.print(f"certified bounds: no member of {report.source} certifies this "
                     "disturbance; nothing to compare")
    else:
        print_table(
            f"certified bounds of {report.source} (scenario {scenario}{member}), t >= "
            f"{report.t0:g} s, P_m limits {'on' if report.limits else 'off'}",
            ("bound", "largest ratio", "bus", "at t (s)", "value", "certified", "unit"), rows)
    exceeded = report.exceeded
    if exceeded:
        worst = ", ".join(f"{name} (ratio {report.bounds[name].ratio:.4g})" for name in exceeded)
        stdout.print(f"the trajectory LEFT the certified bound of {worst}"
                     + ("; the run is the certified one, so this contradicts the certificate"
                        if report.covered else ""))
    elif report.within:
        stdout.print("the trajectory stayed within every certified bound")
    if not report.covered:
        stdout.print("not the certified run: " + "; ".join(report.reasons)
                     + (" (--no-limits simulates the certified loop)" if report.limits else ""))


@controller_options
@disturbance_options
def simulate(
    case: CaseArgument,
    control: ControlOption = None,
    scenario: ScenarioOption = None,
    disturbance: dict | None = None,
    model: ModelOption = "classical",
    damping: DampingOption = None,
    t_end: TEndOption = 20.0,
    dt: Annotated[float, typer.Option("--dt", help="Sample step of the output, s.")] = 0.01,
    out: Annotated[Path | None, typer.Option(
        "--out", help="Write the trajectory CSV: t (s), then delta (rad), omega (rad/s), Pm "
        "(pu) per machine, then c_hat, dp_hat (adaptive estimates, pu) and Pe (pu); the units "
        "of every column beside it in FILE.units.json.")] = None,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write a PNG figure.")] = None,
    no_limits: Annotated[
        bool, typer.Option("--no-limits", help="Switch off the mechanical power limits.")
    ] = False,
    anti_windup: AntiWindupOption = True,
    controller: dict | None = None,
    certificate: CertificateOption = None,
    machines: MachinesOption = None,
    dyr: DyrOption = None,
    ibr_as: IbrAsOption = None,
    machine_defaults: MachineDefaultsOption = None,
    json_output: JsonOption = False,
) -> None:
    """Simulate a case through a disturbance with a controller on every machine.

    With --certificate the controller is the certificate's, the scenario by default too, and
    the largest ratio of each certified bound reached after the clearing time is reported.
    """
    from toolkit.cli.output import emit_json, print_table, stdout, use_file_backend
    from toolkit.importers.resolve import resolve_case
    from toolkit.model.closed_loop import closed_loop
    from toolkit.model.machines import MODELS
    from toolkit.network import operating_point
    from toolkit.simulation.integrate import SimulationFailed, Simulator
    from toolkit.simulation.metrics import outcome

    if control is None:
        if certificate is None:
            raise InputError("give --control none, primitive, adaptive or stabiliser")
        control = "adaptive"
    control = control_name(control, "simulate")
    if model not in MODELS:
        raise InputError(f"unknown model {model!r} (known: {', '.join(MODELS)})")
    if not (math.isfinite(dt) and dt > 0):
        raise InputError(f"--dt must be > 0 s (got {dt})")
    if not (math.isfinite(t_end) and t_end > 0):
        raise InputError(f"--t-end must be > 0 s (got {t_end})")
    _check_samples(t_end, dt, "--dt")
    if plot is not None and plot.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise InputError(f"--plot must name a .png, .pdf or .svg file (got {plot})")
    if control == "primitive" or (control == "adaptive" and anti_windup and not no_limits):
        from toolkit.simulation.integrate import DEFAULT_FIXED_STEP

        _check_samples(t_end, DEFAULT_FIXED_STEP, f"the {control} control's fixed step")
    resolved = resolve_case(case, machines=machines, damping=damping, addfile=dyr,
                     ibr_as=ibr_as, machine_defaults=machine_defaults)
    choice = choose_controller(controller or {}, resolved, certificate)
    scenario = _certified_scenario(choice, scenario, (disturbance or {}).get("fault_bus"))
    resolved, disturbance = _scenario(resolved, scenario, disturbance)
    late = [t for t in disturbance.breakpoints if t >= t_end]
    if late:
        raise InputError(
            f"the disturbance has an event at {late[0]:g} s, not before --t-end {t_end:g} s"
        )
    if control not in ("none", "stabiliser"):
        resolved.M_over_D()
    op = operating_point(resolved)
    loop = closed_loop(op, model=model, control=control, limits=not no_limits,
                       anti_windup=anti_windup, **choice.parameters)
    simulator = Simulator(loop, disturbance, t_end=t_end, dt=dt)
    try:
        traj = simulator.run()
    except SimulationFailed as error:
        raise InputError(str(error)) from None
    result = outcome(traj)
    report = None
    if choice.certified is not None:
        from toolkit.certificates.controller import bound_report

        report = bound_report(choice.certified, traj, resolved, limits=not no_limits,
                              overridden=choice.overridden)
    try:
        if out is not None:
            # the long file: t, delta, omega, Pm per machine (as before), then c_hat, dp_hat
            # and Pe, the units beside it (FILE.units.json)
            from toolkit.simulation.trajectory import electrical_powers

            traj.to_csv(out, traj.export_columns(electrical_powers(simulator, traj)),
                        units=True)
        if plot is not None:
            use_file_backend()
            from toolkit.simulation.figures import plot_trajectory

            plot_trajectory(traj, plot, case_name=resolved.name)
    except OSError as error:
        raise InputError(f"cannot write {error.filename}: {error.strerror}") from None
    summary = {
        "case": resolved.name,
        "scenario": disturbance.name,
        "description": disturbance.description,
        "model": model,
        "control": control,
        "limits": not no_limits,
        "anti_windup": anti_windup,
        "t_end": t_end,
        "reference_bus": traj.reference_bus,
        **result.as_dict(),
        "quadratures": dict(traj.quadratures),
        "controller": _controller_json(loop),
        **choice.summary(),
        "certified_bounds": None if report is None else report.as_dict(),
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
    if report is not None:
        overridden = (f" (options replace its {', '.join(choice.overridden)})"
                      if choice.overridden else "")
        stdout.print(f"controller from {report.source}{overridden}")
        _print_bounds(report)


@controller_options
@disturbance_options
def sensitivity(
    case: CaseArgument,
    scenario: Annotated[str | None, typer.Option(
        "--scenario", help=ScenarioHelp + " Required unless --fault-bus is given; with "
        "--certificate the certificate's by default.")] = None,
    disturbance: dict | None = None,
    wrt: Annotated[
        str,
        typer.Option("--wrt", help="Comma-separated parameters: k1,k2,epsilon,beta,c_max,M,D, "
                     "NAME@BUS, x@F-T or lines."),
    ] = "k1,k2,epsilon,beta,c_max",
    control: Annotated[str, typer.Option("--control", help=control_help("sensitivity"))] = (
        "adaptive"
    ),
    model: ModelOption = "classical",
    metric: Annotated[
        str,
        typer.Option("--metric", help="Metric that ranks the table: angle_error, "
                     "peak_deviation, pm_effort, pm_effort_sq or pm_excess."),
    ] = "angle_error",
    method: Annotated[
        str, typer.Option("--method", help="forward (cost grows with the number of "
                          "parameters) or adjoint (reverse mode: cost independent of it).")
    ] = "forward",
    damping: DampingOption = None,
    t_end: TEndOption = 10.0,
    anti_windup: Annotated[
        bool, typer.Option("--anti-windup/--no-anti-windup", help="Differentiate the loop with "
                           "anti-windup (off by default here, unlike grac simulate: its "
                           "switches are held where they fall, and where the solution slides "
                           "along a limit the derivatives are meaningless); by default the "
                           "paper's smooth law.")
    ] = False,
    controller: dict | None = None,
    certificate: CertificateOption = None,
    machines: MachinesOption = None,
    dyr: DyrOption = None,
    ibr_as: IbrAsOption = None,
    machine_defaults: MachineDefaultsOption = None,
    json_output: JsonOption = False,
) -> None:
    """Rank parameters by the sensitivity of a trajectory metric.

    The derivatives are taken at the controller's values: the defaults, the controller options
    given, or a certificate's constants (--certificate). The P_m limits are on and the
    adaptive laws are the paper's (no anti-windup: a smooth right-hand side, CVODES/IDAS
    sensitivities); --anti-windup differentiates the default loop of grac simulate through its
    fixed steps, the switches held where they fall.
    """
    from toolkit.cli.output import emit_json, print_table
    from toolkit.importers.resolve import resolve_case
    from toolkit.model.closed_loop import QUADRATURES, closed_loop
    from toolkit.network import operating_point
    from toolkit.simulation.integrate import SimulationFailed, Simulator
    from toolkit.simulation.sensitivity import METRIC_UNITS, METRICS, sensitivities

    control = control_name(control, "sensitivity")
    if metric not in METRICS:
        raise InputError(f"unknown metric {metric!r} (known: {', '.join(METRICS)})")
    if not (math.isfinite(t_end) and t_end > 0):
        raise InputError(f"--t-end must be > 0 s (got {t_end})")
    _check_samples(t_end, SENSITIVITY_DT, "the sample step")
    if control == "primitive" or (control == "adaptive" and anti_windup):
        from toolkit.simulation.integrate import DEFAULT_FIXED_STEP

        _check_samples(t_end, DEFAULT_FIXED_STEP, f"the {control} control's fixed step")
    resolved = resolve_case(case, machines=machines, damping=damping, addfile=dyr,
                     ibr_as=ibr_as, machine_defaults=machine_defaults)
    choice = choose_controller(controller or {}, resolved, certificate)
    scenario = _certified_scenario(choice, scenario, (disturbance or {}).get("fault_bus"))
    resolved, disturbance = _scenario(resolved, scenario, disturbance)
    scenario = disturbance.name
    op = operating_point(resolved)
    loop = closed_loop(op, model=model, control=control, anti_windup=anti_windup,
                       quadratures=QUADRATURES, **choice.parameters)
    sim = Simulator(loop, disturbance, t_end=t_end, dt=SENSITIVITY_DT)
    try:
        result = sensitivities(sim, wrt, method=method)
    except SimulationFailed as error:
        raise InputError(str(error)) from None
    if json_output:
        emit_json({
            "case": resolved.name, "scenario": scenario, "model": model, "control": control,
            "method": method, "t_end": t_end, "anti_windup": anti_windup,
            "controller": _controller_json(loop), **choice.summary(),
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
