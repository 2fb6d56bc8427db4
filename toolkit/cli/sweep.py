"""``grac sweep``: a contingency study (N-1 outages, faults) on Dask, into a Parquet store.

The rows (``--json``: ``{"case", "rows": [...]}``) have the fields of
:mod:`toolkit.contingency.rows`; the first eight (``trip``, ``fault_bus``, ``control``,
``status``, ``reason``, ``cct_s``, ``certificate_holds``, ``limiting_machine``) are a contract.
Exit codes: 0 when every row is computed (ok or skipped) and a requested robust certificate
holds; 1 when a row failed or the robust certificate does not hold (the rows are printed and
stored all the same); 2 for bad input.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from toolkit.cli.controller_options import certify_gains
from toolkit.cli.gains import KMaxOption
from toolkit.cli.options import (
    MODEL_HELP,
    AutoOption,
    BetaOption,
    CaseArgument,
    DampingOption,
    DRangeOption,
    DyrOption,
    EmfBandOption,
    EpsilonOption,
    GainsOption,
    JsonOption,
    MachinesOption,
    NoCacheOption,
    RegionMethodOption,
    ThetaOption,
    parse_gains,
)
from toolkit.errors import InputError, VerificationFailed
from toolkit.gains.constants import DEFAULT_K_MAX

EXACT_UP_TO = 40
"""Most controlled machines for which ``--certificate-method auto`` certifies each contingency
exactly (above it, each contingency is screened in floating point)."""
WORST_SHOWN = 10
"""Rows of the summary table of the worst contingencies."""


def _controls(text: str) -> tuple[str, ...]:
    return tuple(part.strip() for part in text.split(",") if part.strip())


def sweep(
    case: CaseArgument,
    contingencies: Annotated[str | None, typer.Option(
        "--contingencies", help="Generated outages: n-1 (every single branch outage; those that "
        "island the network are listed as skipped).", metavar="n-1")] = None,
    faults: Annotated[str | None, typer.Option(
        "--faults", help="Generated faults: at-ends (a bolted fault at each end of the tripped "
        "branch, cleared by the trip) or buses (a fault at every bus, no trip).",
        metavar="at-ends|buses")] = None,
    study_file: Annotated[Path | None, typer.Option(
        "--file", help="A study file (TOML) listing scenarios and settings; flags override its "
        "settings.", metavar="STUDY.toml")] = None,
    controls: Annotated[str | None, typer.Option(
        "--controls", help="Controls to compare, comma-separated: none, adaptive (default "
        "none,adaptive; primitive only in a study without faults: it has no CCT engine).",
        metavar="LIST")] = None,
    fault_at: Annotated[float | None, typer.Option(
        "--fault-at", help="Time of the faults (or trips without a fault), s (default 1).")
    ] = None,
    clear_after: Annotated[float | None, typer.Option(
        "--clear-after", help="Nominal fault duration, s: the certificates' clearing, and the "
        "reference of the CCT margins (default 0.1).")] = None,
    cct_tol: Annotated[float | None, typer.Option(
        "--cct-tol", help="Bisection tolerance of the critical clearing times, s (default "
        "0.002).")] = None,
    max_duration: Annotated[float | None, typer.Option(
        "--max-duration", help="Longest fault searched, s (default 1).")] = None,
    t_end: Annotated[float | None, typer.Option(
        "--t-end", help="Horizon of each simulation of the CCT search, s (default 10).")] = None,
    model: Annotated[str, typer.Option(
        "--model", help="Machine model of the simulations: " + MODEL_HELP)
    ] = "classical",
    certify_out: Annotated[Path | None, typer.Option(
        "--certify", help="Write one robust certificate whose gains hold for every "
        "post-contingency network of the study.", metavar="CERT.json")] = None,
    gains: GainsOption = None,
    auto: AutoOption = False,
    d_range: DRangeOption = None,
    theta: ThetaOption = None,
    emf_band: EmfBandOption = None,
    region_method: RegionMethodOption = "window",
    damping: DampingOption = None,
    k_max: KMaxOption = DEFAULT_K_MAX,
    c_max: Annotated[float | None, typer.Option(
        "--c-max", help="C_max in pu for every machine, in the simulations and the "
        "certificates (default: 1.05 x each machine's largest C_i over the study, rounded up; "
        "with the screen, each network's own).")] = None,
    epsilon: EpsilonOption = None,
    beta: BetaOption = None,
    certificate_method: Annotated[str, typer.Option(
        "--certificate-method", help="exact (the trusted base decides each contingency's "
        f"certificate), screen (floating point) or auto (exact up to {EXACT_UP_TO} machines).",
        metavar="auto|exact|screen")] = "auto",
    machines: MachinesOption = None,
    dyr: DyrOption = None,
    store_dir: Annotated[Path | None, typer.Option(
        "--store", help="Results store directory (Parquet; default CASE-sweep).",
        metavar="DIR")] = None,
    resume: Annotated[bool, typer.Option(
        "--resume", help="Continue the study in --store: keep its rows, compute the rest (and "
        "retry its failed rows).")] = False,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", help="Run on this existing Dask scheduler instead of a local cluster.",
        metavar="ADDRESS")] = None,
    workers: Annotated[int | None, typer.Option(
        "--workers", help="Processes of the local cluster (default: the cores).")] = None,
    serial: Annotated[bool, typer.Option(
        "--serial", help="Compute in this process, without Dask.")] = False,
    chunk_size: Annotated[int | None, typer.Option(
        "--chunk-size", help="Tasks per Dask task (default: about four per worker).")] = None,
    figure: Annotated[Path | None, typer.Option(
        "--figure", help="Write the CCT per contingency, sorted, per control (PNG/PDF/SVG).",
        metavar="FILE")] = None,
    diagram: Annotated[Path | None, typer.Option(
        "--diagram", help="Write a one-line diagram coloured by CCT margin (cases with bus "
        "coordinates).", metavar="FILE")] = None,
    certified_figure: Annotated[Path | None, typer.Option(
        "--certified-figure", help="Write the distribution of certified over simulated CCT, "
        "per control (PNG/PDF/SVG).", metavar="FILE")] = None,
    no_cache: NoCacheOption = False,
    json_output: JsonOption = False,
) -> None:
    """Run a contingency study: CCT per control and certificate status for every contingency."""
    from toolkit.certificates.build import CertifyOptions
    from toolkit.contingency.study import StudySettings, build_study
    from toolkit.importers import resolve_case
    from toolkit.network import operating_point

    for name, value in (("--fault-at", fault_at), ("--clear-after", clear_after),
                        ("--cct-tol", cct_tol), ("--max-duration", max_duration),
                        ("--t-end", t_end), ("--k-max", k_max), ("--c-max", c_max),
                        ("--epsilon", epsilon), ("--beta", beta), ("--theta", theta),
                        ("--emf-band", emf_band), ("--damping", damping)):
        if value is not None and not math.isfinite(value):
            raise InputError(f"{name} must be a finite number (got {value})")
    if d_range is not None and not all(math.isfinite(v) for v in d_range):
        raise InputError(f"--d-range must be two finite numbers (got {d_range[0]} {d_range[1]})")
    if certificate_method not in ("auto", "exact", "screen"):
        raise InputError(f"--certificate-method must be auto, exact or screen "
                         f"(got {certificate_method!r})")
    if serial and scheduler is not None:
        raise InputError("give either --serial or --scheduler, not both")
    if workers is not None and workers < 1:
        raise InputError(f"--workers must be at least 1 (got {workers})")
    if chunk_size is not None and chunk_size < 1:
        raise InputError(f"--chunk-size must be at least 1 (got {chunk_size})")
    if workers is not None and (scheduler is not None or serial):
        raise InputError("--workers sizes the local cluster: not with --serial or "
                         "--scheduler")
    gain_values = parse_gains(gains)
    if gain_values is not None and auto:
        raise InputError("give either --gains or --auto, not both")

    spec = None
    if study_file is not None:
        from toolkit.contingency.study_file import read_study_file

        spec = read_study_file(study_file)

    def pick(flag, key, default):  # noqa: ANN001, ANN202 - flag over file over default
        if flag is not None:
            return flag
        value = getattr(spec, key) if spec is not None else None
        return default if value is None else value

    settings = StudySettings(
        fault_at=pick(fault_at, "fault_at", 1.0), clear_after=pick(clear_after, "clear_after", 0.1),
        t_end=pick(t_end, "t_end", 10.0), max_duration=pick(max_duration, "max_duration", 1.0),
        cct_tol=pick(cct_tol, "cct_tol", 2e-3), model=model)
    control_list = _controls(controls) if controls is not None else tuple(
        pick(None, "controls", ["none", "adaptive"]))
    outages = pick(contingencies, "outages", None)
    fault_set = pick(faults, "faults", None)

    resolved = resolve_case(case, machines=machines, damping=damping, addfile=dyr)
    resolved.M_over_D()
    op = operating_point(resolved)
    explicit = []
    if spec is not None:
        from toolkit.contingency.study_file import listed_contingencies

        explicit = listed_contingencies(spec, resolved, settings.fault_at, settings.clear_after)
    study = build_study(op, control_list, outages, fault_set, explicit, settings)
    # what the outputs need, checked before any task runs
    if certify_out is not None and not study.contingencies:
        raise InputError("--certify: the study has no contingency to certify (every one is "
                         "skipped)")
    if figure is not None and not any(c.fault_bus is not None for c in study.contingencies):
        raise InputError("--figure draws critical clearing times, and no contingency of the "
                         "study has a fault")
    if diagram is not None:
        from toolkit.contingency.figures import has_bus_coordinates

        if not has_bus_coordinates(resolved):
            raise InputError(f"--diagram: case {resolved.name!r} has no bus coordinates")
    options = CertifyOptions(
        gains=certify_gains(resolved, gain_values), auto=auto,
        d_range_pu=d_range if d_range is not None else (0.0, 0.0),
        theta_deg=theta, emf_band=emf_band, k_max_pu=k_max, c_max=c_max, epsilon=epsilon,
        beta=beta, region_method=region_method)
    from toolkit.contingency.run import prepare_setup

    method = certificate_method
    if method == "auto":
        method = "exact" if int(sum(resolved.dynamic)) <= EXACT_UP_TO else "screen"
    if method == "screen" and theta is not None:
        raise InputError("--theta needs the exact certificates (--certificate-method exact): "
                         f"the screen{' chosen by auto' if certificate_method == 'auto' else ''} "
                         "computes global bounds only")
    setup = prepare_setup(
        resolved, op, case, settings, options, method, machines=machines, damping=damping,
        dyr=dyr, need_obligations="adaptive" in control_list or certify_out is not None,
        use_cache=not no_cache,
        # the study's C_max (one controller) matters to the adaptive rows and the certificate
        contingencies=[c.name for c in study.contingencies]
        if "adaptive" in control_list or "primitive" in control_list or certify_out else ())
    from toolkit.contingency.run import execute

    outcome = execute(
        study, setup, store_dir or Path(f"{resolved.name}-sweep"), resume=resume,
        scheduler=scheduler, workers=workers, serial=serial, chunk_size=chunk_size,
        show_progress=True)
    robust = None
    output_errors: list[InputError] = []  # the rows are reported even if an output fails
    if certify_out is not None:
        from toolkit.contingency.run import write_robust_certificate

        try:
            robust = write_robust_certificate(resolved, study, setup, certify_out)
        except InputError as error:
            output_errors.append(InputError(f"--certify: {error}"))
    if figure is not None or diagram is not None or certified_figure is not None:
        from toolkit.cli.output import use_file_backend

        use_file_backend()
        from toolkit.contingency.figures import cct_figure, margin_diagram
        from toolkit.contingency.figures import certified_figure as draw_certified

        drawings = []
        if figure is not None:
            drawings.append(("--figure", lambda: cct_figure(
                outcome.rows, figure, title=f"{resolved.name}: {study.description}")))
        if diagram is not None:
            drawings.append(("--diagram", lambda: margin_diagram(
                resolved, op, outcome.rows, diagram)))
        if certified_figure is not None:
            drawings.append(("--certified-figure", lambda: draw_certified(
                outcome.rows, certified_figure, title=f"{resolved.name}: {study.description}")))
        for flag, draw in drawings:
            try:
                draw()
            except InputError as error:
                output_errors.append(InputError(f"{flag}: {error}"))
    controlled = [b for b, d in zip(resolved.buses, resolved.dynamic, strict=True) if d]
    try:
        _report(resolved.name, controlled, study, outcome, robust, certify_out, json_output)
    finally:
        if output_errors:
            raise output_errors[0]


def _report(name, machines, study, outcome, robust, certify_out,  # noqa: ANN001
            json_output) -> None:
    from toolkit.cli.output import emit_json, print_table, stdout
    from toolkit.contingency.run import summary

    rows = outcome.rows
    failed = [r for r in rows if r["status"] == "failed"]
    if json_output:
        data = {"case": name, "study": study.description, "store": str(outcome.store),
                "machines": list(machines), "rows": rows}
        if robust is not None:
            data["certificate"] = {"file": str(certify_out), "holds": robust.holds,
                                   "failures": list(robust.failures)}
        emit_json(data)
    else:
        counts = summary(rows)
        print_table(f"{name}: worst contingencies by CCT margin ({study.description})",
                    counts.columns, counts.worst[:WORST_SHOWN])
        stdout.print(counts.text + f"; rows in {outcome.store}")
        if robust is not None:
            verdict = "holds" if robust.holds else "does NOT hold"
            stdout.print(f"robust certificate over {len(robust.members)} contingencies "
                         f"{verdict}; written to {certify_out}")
    problems = []
    if failed:
        problems.append(f"{len(failed)} of {len(rows)} rows failed (see their reason)")
    if robust is not None and not robust.holds:
        problems.append("the robust certificate does not hold: " + "; ".join(
            list(robust.failures)[:2]))
    if problems:
        raise VerificationFailed("; ".join(problems))
