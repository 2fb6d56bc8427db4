"""``grac certify`` and ``grac verify``: write a gain certificate, re-check one without solvers."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from toolkit.cli.controller_options import certify_gains
from toolkit.cli.gains import KMaxOption
from toolkit.cli.options import (
    AutoOption,
    BetaOption,
    CaseArgument,
    DampingOption,
    DRangeOption,
    DyrOption,
    EmfBandOption,
    EpsilonOption,
    GainsOption,
    IbrAsOption,
    JsonOption,
    MachineDefaultsOption,
    MachinesOption,
    NoCacheOption,
    RegionMethodOption,
    ScenarioHelp,
    ThetaOption,
    disturbance_options,
    parse_c_hat0,
    parse_c_max,
    parse_gains,
    resolve_disturbance,
)
from toolkit.errors import InputError, VerificationFailed
from toolkit.gains.constants import DEFAULT_K_MAX


@disturbance_options
def certify(
    case: CaseArgument,
    out: Annotated[Path | None, typer.Option(
        "--out", help="Certificate file to write (default: CASE-certificate.json).",
        metavar="CERT.json")] = None,
    report: Annotated[Path | None, typer.Option(
        "--report", help="Also write a Markdown report.", metavar="CERT.md")] = None,
    scenario: Annotated[str | None, typer.Option(
        "--scenario", help="Post-fault network of this scenario; the initial state is simulated "
        "through its fault-on period. " + ScenarioHelp)] = None,
    disturbance: dict | None = None,
    gains: GainsOption = None,
    auto: AutoOption = False,
    d_range: DRangeOption = None,
    theta: ThetaOption = None,
    emf_band: EmfBandOption = None,
    region_method: RegionMethodOption = "window",
    damping: DampingOption = None,
    k_max: KMaxOption = DEFAULT_K_MAX,
    c_max: Annotated[str | None, typer.Option(
        "--c-max", help="C_max in pu for every machine, or 'rating' for each machine's rating "
        "S_m/S_b (default: 1.05 C_i rounded up).")] = None,
    pm_limits: Annotated[tuple[float, float] | None, typer.Option(
        "--pm-limits", help="Also certify a region for the loop with the P_m limits "
        "MIN <= P_m <= RATIO P_m^d (pu, ratio; needs --theta), e.g. 0 1.05.",
        metavar="MIN RATIO")] = None,
    epsilon: EpsilonOption = None,
    beta: BetaOption = None,
    c_hat0: Annotated[str | None, typer.Option(
        "--c-hat0", help="C_hat(t0) in pu, or 'bound' to start each at its C_i.")] = None,
    machines: MachinesOption = None,
    dyr: DyrOption = None,
    ibr_as: IbrAsOption = None,
    machine_defaults: MachineDefaultsOption = None,
    no_cache: NoCacheOption = False,
    json_output: JsonOption = False,
) -> None:
    """Certify the theorem's conditions for a case machine by machine and write the certificate."""
    from toolkit.atomic import atomic_writes
    from toolkit.certificates.build import CertifyOptions, proof_obligations
    from toolkit.certificates.build import certify as certify_case
    from toolkit.certificates.report import SUMMARY_COLUMNS, markdown_report, summary_rows
    from toolkit.cli.output import emit_json, print_table, print_warnings, stdout
    from toolkit.importers import resolve_case
    from toolkit.verifier.schema import dump_certificate

    c_max_value = parse_c_max(c_max)
    if pm_limits is not None and theta is None:
        raise InputError("--pm-limits needs --theta: the region lies inside the regional "
                         "bounds' Theta")
    if pm_limits is not None and not all(math.isfinite(v) for v in pm_limits):
        raise InputError(f"--pm-limits must be two finite numbers (got {pm_limits})")
    for name, value in (("--k-max", k_max), ("--epsilon", epsilon),
                        ("--beta", beta), ("--theta", theta), ("--emf-band", emf_band),
                        ("--damping", damping)):
        if value is not None and not math.isfinite(value):
            raise InputError(f"{name} must be a finite number (got {value})")
    if d_range is not None and not all(math.isfinite(v) for v in d_range):
        raise InputError(f"--d-range must be two finite numbers (got {d_range[0]} {d_range[1]})")
    resolved = resolve_case(case, machines=machines, damping=damping, addfile=dyr,
                                     ibr_as=ibr_as, machine_defaults=machine_defaults)
    resolved.M_over_D()  # one sentence when the controller's M/D does not exist
    resolved, chosen = resolve_disturbance(resolved, scenario, disturbance)
    scenario = None if chosen is None else chosen.name
    c_hat0 = parse_c_hat0(c_hat0)
    gain_values = parse_gains(gains)
    if gain_values is not None and auto:
        raise InputError("give either --gains or --auto, not both")
    options = CertifyOptions(
        scenario=scenario, gains=certify_gains(resolved, gain_values), auto=auto,
        d_range_pu=d_range if d_range is not None else (0.0, 0.0), theta_deg=theta,
        emf_band=emf_band, k_max_pu=k_max, c_max=c_max_value, epsilon=epsilon, beta=beta,
        c_hat0=c_hat0, region_method=region_method, pm_limits=pm_limits,
    )
    certificate = certify_case(resolved, options,
                               obligations=proof_obligations(use_cache=not no_cache))
    target = out or Path(f"{resolved.name}-certificate.json")
    # both files are written completely or not at all; an old certificate stays intact
    texts = [dump_certificate(certificate)]
    targets = [target]
    if report is not None:
        texts.append(markdown_report(certificate))
        targets.append(report)
    with atomic_writes(targets) as temporaries:
        for temporary, text in zip(temporaries, texts, strict=True):
            temporary.write_text(text, encoding="utf-8")
    print_warnings(certificate.warnings)
    if json_output:
        emit_json({"certificate": str(target), "holds": certificate.holds,
                   "failures": certificate.failures, "warnings": certificate.warnings})
    else:
        keep = (0, 1, 2, 4, 5, 6, 7, 10)
        print_table(
            f"{resolved.name}: certificate on the {certificate.network.state} network",
            [SUMMARY_COLUMNS[k] for k in keep],
            [[row[k] for k in keep] for row in summary_rows(certificate)],
        )
        if certificate.regional is not None:
            r = certificate.regional
            stdout.print(
                f"regional: certified angle excursions {float(r.max_pair_excursion):.4g} rad vs "
                f"Theta = {float(r.theta_deg):g} deg: "
                + ("self-consistent" if r.self_consistent else "NOT self-consistent")
            )
        if certificate.region is not None:
            region = certificate.region
            worst = min(region.machines, key=lambda e: e.x1_radius)
            stdout.print(
                f"region for {float(region.pm_min):g} <= P_m <= {float(region.pm_max_ratio):g} "
                f"P_m^d: " + ("holds" if region.holds else "does NOT hold")
                + f"; it admits |x1| <= {float(worst.x1_radius):.3g} rad at bus {worst.label} "
                f"(largest {float(max(e.x1_radius for e in region.machines)):.3g} rad), "
                f"entry levels {float(min(e.entry_level for e in region.machines)):.3g} to "
                f"{float(max(e.entry_level for e in region.machines)):.3g}"
            )
        verdict = "holds" if certificate.holds else "does NOT hold"
        stdout.print(f"certificate {verdict}; written to {target}"
                     + (f", report {report}" if report else ""))
    if not certificate.holds:
        raise VerificationFailed("; ".join(certificate.failures[:3])
                                 + (" ..." if len(certificate.failures) > 3 else ""))


@disturbance_options
def verify(
    certificate: Annotated[Path, typer.Argument(help="The certificate file (or a robust "
                                                "certificate).", metavar="CERT.json")],
    case: Annotated[str | None, typer.Option(
        "--case", help="Also compare with this case's own data (fingerprint, network, machines; "
        "every listed contingency of a robust certificate)."
    )] = None,
    scenario: Annotated[str | None, typer.Option(
        "--scenario", help="With --case: the scenario file (FILE.toml) the certificate was made "
        "with, when the case does not know its scenario by name (or the fault options).")
    ] = None,
    disturbance: dict | None = None,
    machines: MachinesOption = None,
    dyr: DyrOption = None,
    ibr_as: IbrAsOption = None,
    machine_defaults: MachineDefaultsOption = None,
    json_output: JsonOption = False,
) -> None:
    """Re-check a certificate exactly, with no solver: exit 0 holds, 1 fails, 2 bad file.

    Without --case the claims are checked against the numbers in the file only; --case also
    recomputes every datum from the case (power flow, reduction, fault-on simulation) and
    compares exactly. A robust certificate (grac sweep --certify) is checked member by member
    and certifies exactly the contingencies it lists.
    """
    import json

    from toolkit.certificates.verification import NOT_COMPARED
    from toolkit.certificates.verification import verify as verify_certificate
    from toolkit.verifier.reading import read_any_certificate
    from toolkit.verifier.schema import RobustCertificate

    parsed = read_any_certificate(certificate)
    robust = isinstance(parsed, RobustCertificate)
    against = None
    if case is not None:
        from toolkit.importers import resolve_case

        against = resolve_case(case, machines=machines, addfile=dyr,
                     ibr_as=ibr_as, machine_defaults=machine_defaults)
        # a certificate made with --damping D: rebuild the case with the same uniform damping
        # (a robust certificate's members share its case section, the verifier checks)
        network = (parsed.members[0].certificate.network if parsed.members else None) \
            if robust else parsed.network
        damping = parsed.case.damping_pu
        fixed = network.fixed if network is not None and len(network.fixed) == len(damping) \
            else [False] * len(damping)
        dynamic = {d for d, f in zip(damping, fixed, strict=True) if not f}
        if len(dynamic) == 1 and tuple(against.damping_pu) != tuple(damping):
            against = against.with_damping(float(dynamic.pop()))
        if scenario is not None or any(v not in (None, []) for v in (disturbance or {}).values()):
            against, _ = resolve_disturbance(against, scenario, disturbance)
    elif scenario is not None or any(v not in (None, []) for v in (disturbance or {}).values()):
        raise InputError("--scenario and the fault options of verify go with --case CASE")
    result = verify_certificate(parsed, against)
    compared = f"compared exactly with case {against.name!r}" if against is not None \
        else NOT_COMPARED
    # plain output (no rich): verify is the one command run by third parties, keep it lean
    if json_output:
        report = {"holds": result.holds, "failures": list(result.failures),
                  "checked": result.checked, "case_compared": against is not None,
                  "note": compared}
        if robust:
            report["members"] = list(result.members)
        print(json.dumps(report, indent=2))
    elif result.holds:
        print(f"{certificate}: holds ({result.checked} checks recomputed exactly); {compared}")
        if robust:
            print(f"it certifies exactly these {len(result.members)} contingencies:")
            for name in result.members:
                print(f"  {name}")
    if not result.holds:
        if not json_output:
            for line in result.failures:
                print(line)
        raise typer.Exit(code=1)
