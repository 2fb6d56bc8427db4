"""``grac design``: optimise the controller on scenarios with the certificate as a constraint.

Writes the design file (``--out``, :mod:`toolkit.design.schema`) and its robust certificate
(``--certificate``, one member per design scenario), both atomically. ``--json`` prints
``{"case", "objective", "machines": [{"bus", "k1", "k2", "epsilon", "beta", "C_max"}],
"objective_default", "objective_designed", "held_out_default", "held_out_designed",
"certificate", "certificate_holds"}`` (a contract). Exit codes: 0 when the certificate holds
(verified by the trusted base and compared with the case) and the a posteriori checks pass; 1
when either fails or no feasible design is found (the files are written all the same when there
is a design, saying so); 2 for bad input.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Annotated

import typer

from toolkit.cli.options import (
    CaseArgument,
    DampingOption,
    DRangeOption,
    DyrOption,
    IbrAsOption,
    JsonOption,
    MachineDefaultsOption,
    MachinesOption,
    NoCacheOption,
    ThetaOption,
)
from toolkit.errors import InputError, VerificationFailed

OBJECTIVES = ("effort", "swing", "cct")


def design(
    case: CaseArgument,
    scenarios: Annotated[str, typer.Option(
        "--scenarios", help="Design scenarios, comma-separated: the case's (d1, d2) or "
        "contingency names.", metavar="LIST")] = "d1,d2",
    study: Annotated[Path | None, typer.Option(
        "--study", help="The study whose other contingencies are held out (TOML; default: "
        "every N-1 outage with a fault at each end, at the design scenarios' times).",
        metavar="STUDY.toml")] = None,
    objective: Annotated[str, typer.Option(
        "--objective", help="effort (total integral of (P_m - P_m0)^2), swing (largest angle "
        "deviation) or cct (smallest critical clearing time, maximised).",
        metavar="effort|swing|cct")] = "effort",
    gain_box: Annotated[str | None, typer.Option(
        "--gain-box", help="Bounds NAME=LO:HI (or NAME=VALUE to fix it), comma-separated, "
        "for k1, k2 (pu/rad, pu s/rad, on the system base: one box for every machine), "
        "epsilon (rad), beta (1/s), c_max (pu); default "
        "k1=0.01:10,k2=0.01:10,epsilon=0.02:10,beta=0.01:0.5.", metavar="BOX")] = None,
    c_max_fraction: Annotated[float | None, typer.Option(
        "--c-max-fraction", help="Authority: C_max at most F times each machine's rating.",
        metavar="F")] = None,
    groups: Annotated[str, typer.Option(
        "--groups", help="Machines sharing values: each (default), all, or buses like "
        "30,31;32,33.", metavar="GROUPS")] = "each",
    d_range: DRangeOption = None,
    theta: ThetaOption = None,
    starts: Annotated[int, typer.Option("--starts", min=1, help="Starting points.")] = 4,
    iterations: Annotated[int, typer.Option(
        "--iterations", min=1, help="SLSQP iterations from the best start.")] = 60,
    stress_duration: Annotated[float, typer.Option(
        "--stress-duration", help="cct: how long the stressed design faults last, s.")] = 0.5,
    held_out: Annotated[bool, typer.Option(
        "--held-out/--no-held-out", help="Evaluate on the held-out contingencies.")] = True,
    workers: Annotated[int, typer.Option(
        "--workers", min=1, help="Processes for the evaluation's runs.")] = 1,
    out: Annotated[Path | None, typer.Option(
        "--out", help="Design file to write (default CASE-design.json).",
        metavar="DESIGN.json")] = None,
    certificate: Annotated[Path | None, typer.Option(
        "--certificate", help="Certificate file to write (default "
        "CASE-design-certificate.json).", metavar="CERT.json")] = None,
    damping: DampingOption = None,
    machines: MachinesOption = None,
    dyr: DyrOption = None,
    ibr_as: IbrAsOption = None,
    machine_defaults: MachineDefaultsOption = None,
    no_cache: NoCacheOption = False,
    json_output: JsonOption = False,
) -> None:
    """Design k1, k2, epsilon, beta and C_max per machine, certified, checked and evaluated."""
    from toolkit.atomic import atomic_writes
    from toolkit.cli.output import emit_json, print_table, stderr, stdout
    from toolkit.design.design import design as run_design
    from toolkit.design.optimise import DesignFailed
    from toolkit.design.problem import DesignOptions
    from toolkit.design.variables import parse_gain_box
    from toolkit.importers import resolve_case
    from toolkit.verifier.schema import dump_certificate

    if objective not in OBJECTIVES:
        raise InputError(f"--objective must be one of {', '.join(OBJECTIVES)} (got "
                         f"{objective!r})")
    for name, value in (("--c-max-fraction", c_max_fraction), ("--theta", theta),
                        ("--damping", damping), ("--stress-duration", stress_duration)):
        if value is not None and not math.isfinite(value):
            raise InputError(f"{name} must be a finite number (got {value})")
    if c_max_fraction is not None and c_max_fraction <= 0:
        raise InputError(f"--c-max-fraction must be > 0 (got {c_max_fraction:g})")
    if stress_duration <= 0:
        raise InputError(f"--stress-duration must be > 0 s (got {stress_duration:g})")
    if d_range is not None and not all(math.isfinite(v) for v in d_range):
        raise InputError(f"--d-range must be two finite numbers (got {d_range[0]} {d_range[1]})")
    names = [s.strip() for s in scenarios.split(",") if s.strip()]
    if not names:
        raise InputError("--scenarios needs at least one scenario (e.g. d1,d2)")
    box = parse_gain_box(gain_box)
    resolved = resolve_case(case, machines=machines, damping=damping, addfile=dyr,
                     ibr_as=ibr_as, machine_defaults=machine_defaults)
    options = DesignOptions(
        objective=objective, box=box, groups=groups, c_max_fraction=c_max_fraction,
        d_range_pu=d_range if d_range is not None else (0.0, 0.0), theta_deg=theta,
        starts=starts, iterations=iterations, stress_duration=stress_duration)
    design_path = out or Path(f"{resolved.name}-design.json")
    cert_path = certificate or Path(f"{resolved.name}-design-certificate.json")
    if design_path.resolve() == cert_path.resolve():
        raise InputError("--out and --certificate must name two different files")
    for path in (design_path, cert_path):  # before the work, not after it
        folder = path.parent if str(path.parent) else Path(".")
        if not folder.is_dir():
            raise InputError(f"cannot write {path}: the folder {folder} does not exist")
    tty = sys.stderr.isatty() and not json_output

    def say(text: str) -> None:
        if tty:
            stderr.print(f"[dim]{text}[/dim]")

    try:
        result = run_design(resolved, names, options, study, certificate_path=cert_path,
                            held_out=held_out, workers=workers, use_cache=not no_cache,
                            progress=say)
    except DesignFailed as error:
        raise VerificationFailed(f"no design: {error}") from None
    file = result.file
    with atomic_writes([design_path, cert_path]) as (design_tmp, cert_tmp):
        design_tmp.write_text(file.model_dump_json(indent=1) + "\n", encoding="utf-8")
        cert_tmp.write_text(dump_certificate(result.certificate.certificate), encoding="utf-8")
    if json_output:
        emit_json(file.summary())
    else:
        rows = [(m.bus, m.group, m.k1, m.k2, m.epsilon, m.beta, m.C_max, m.C_bound)
                for m in file.machines]
        print_table(f"{resolved.name}: designed for {objective} on {', '.join(file.scenarios)}",
                    ("bus", "group", "k1 pu/rad (system base)", "k2 pu s/rad (system base)",
                     "epsilon rad", "beta 1/s",
                     "C_max pu", "C_i pu"), rows)
        unit = {"effort": "pu^2 s (total)", "swing": "rad (largest)",
                "cct": "s (smallest)"}[objective]

        def shown(value: float | None) -> str:
            return "-" if value is None else f"{value:.5g}"

        print_table(f"{objective}, applied loop (P_m limits and anti-windup on), {unit}",
                    ("controller", "design scenarios", f"held-out ({len(file.held_out)})"),
                    [(e.name, shown(e.objective_design), shown(e.objective_held_out))
                     for e in file.evaluation])
        final = file.optimisation.final
        stdout.print(f"SLSQP: {final.message} after {final.iterations} iterations from "
                     f"{final.start!r} ({'converged' if final.converged else 'not converged'}); "
                     f"a posteriori checks " + ("passed" if file.checks.passed else "FAILED"))
        verdict = "holds" if file.certificate_holds else "does NOT hold"
        stdout.print(f"certificate {verdict} (trusted base, compared with the case); written: "
                     f"{design_path}, {cert_path}")
    if not file.certificate_holds:
        failures = file.certificate.failures
        raise VerificationFailed("the design's certificate does not hold: "
                                 + "; ".join(failures[:3]) + (" ..." if len(failures) > 3
                                                              else ""))
    if not file.checks.passed:
        raise VerificationFailed("the a posteriori checks of the design failed (see "
                                 f"'checks' in {design_path})")
