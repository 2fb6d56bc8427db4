"""``verify``: re-check a certificate from the file alone, in exact arithmetic, with no solver.

Every condition is recomputed from its formula (:mod:`toolkit.certificates.checks`) and compared
with what the file records; the regional section, ``holds`` and ``failures`` are recomputed too.
With a case, the file's data are also compared with the case's own: the fingerprint, the reduced
network, the reference state and the machine data (the simulated initial state is not re-run).

Result: ``holds`` (exit 0) or a list of failed checks, one line each (exit 1); a malformed file
raises :class:`toolkit.errors.InputError` (exit 2).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np

from toolkit.cases.case import Case
from toolkit.cases.fingerprint import fingerprint
from toolkit.certificates.build import ASSUMPTIONS, failure_lines
from toolkit.certificates.checks import (
    close,
    machine_conditions,
    network_conditions,
    required_obligations_hold,
)
from toolkit.certificates.regional import regional_section
from toolkit.certificates.schema import Certificate, parse_certificate
from toolkit.errors import InputError

#: relative tolerance when the file's data are compared with a case recomputed on this machine
CASE_RTOL = Fraction(1, 10**7)


@dataclass(frozen=True)
class Verification:
    """Outcome of a verification.

    Attributes
    ----------
    holds : bool
        The certificate is internally consistent, every condition passes and (with a case) it
        matches the case.
    failures : tuple of str
        One line per failed check.
    checked : int
        Number of conditions recomputed.
    """

    holds: bool
    failures: tuple[str, ...]
    checked: int


def read_certificate(path: str | Path) -> Certificate:
    """Read and parse a certificate file (InputError for a missing or malformed file)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise InputError(f"cannot read {path}: {error.strerror}") from error
    return parse_certificate(text, source=str(path))


def verify(certificate: Certificate, case: Case | None = None) -> Verification:
    """Re-check a parsed certificate; optionally against a case's own data.

    A number so large or so degenerate that a check cannot be evaluated (an overflow, a division
    by zero) fails that certificate with one line; it never escapes as an exception.
    """
    try:
        return _verify(certificate, case)
    except (OverflowError, ZeroDivisionError, ValueError, FloatingPointError) as error:
        line = f"a check could not be evaluated on these numbers ({type(error).__name__}: {error})"
        return Verification(holds=False, failures=(line,), checked=0)


def _verify(certificate: Certificate, case: Case | None) -> Verification:
    failures: list[str] = []
    checked = 0
    for condition in network_conditions(certificate):
        checked += 1
        if not condition.passed:
            failures.append(f"network: {condition.name} fails")
    obligations = required_obligations_hold(certificate)
    checked += 1
    if not obligations.passed:
        failures.append("obligations: the listed proof obligations or statuses are not the ones "
                        "this toolkit proves")
    if certificate.assumptions != list(ASSUMPTIONS):
        failures.append("assumptions: the stated assumptions are not the ones this certificate "
                        "format certifies under")
    buses = [m.bus for m in certificate.machines]
    indices = [m.index for m in certificate.machines]
    network = certificate.network
    expected = [k for k in range(len(network.buses)) if not network.fixed[k]] \
        if len(network.fixed) == len(network.buses) else []
    if len(set(buses)) != len(buses) or indices != expected:
        failures.append("machines: not exactly one entry per controlled node of the network")
    cache: dict = {}
    for machine in certificate.machines:
        recomputed = machine_conditions(certificate, machine, cache)
        checked += len(recomputed)
        stored = {c.name: c for c in machine.conditions}
        names = [c.name for c in recomputed]
        if [c.name for c in machine.conditions] != names:
            failures.append(f"bus {machine.bus}: the recorded conditions are not the ones checked")
        for condition in recomputed:
            record = stored.get(condition.name)
            if not condition.passed:
                failures.append(f"bus {machine.bus}: {condition.name} fails ({condition.detail})")
            elif record is None or record.passed != condition.passed \
                    or record.detail != condition.detail:
                failures.append(f"bus {machine.bus}: {condition.name}: the record differs from "
                                "the recomputed check")
        holds = all(c.passed for c in recomputed)
        if machine.holds != holds:
            failures.append(f"bus {machine.bus}: recorded holds = {machine.holds} but the "
                            f"conditions give {holds}")
    regional = regional_section(certificate)
    if regional != certificate.regional:
        failures.append("regional: the self-consistency section differs from its recomputation")
    elif regional is not None and not regional.self_consistent:
        failures.append("regional: the certified angle bounds leave the region the bounds assume")
    rebuilt = certificate.model_copy(update={"regional": regional})
    lines = failure_lines(rebuilt)
    if certificate.failures != lines:
        failures.append("failures: the recorded failure list differs from the recomputed one")
    if certificate.holds != (not lines):
        failures.append(f"holds: recorded {certificate.holds} but the checks give {not lines}")
    if case is not None:
        failures.extend(compare_with_case(certificate, case))
    unique = tuple(dict.fromkeys(failures))
    return Verification(holds=not unique, failures=unique, checked=checked)


def compare_with_case(certificate: Certificate, case: Case) -> list[str]:
    """Differences between the certificate's data and a case's own data.

    Compared: the fingerprint, the reduced network and reference state, and each machine's M, D,
    H, base and desired mechanical power (relative 1e-7).
    """
    from toolkit.bounds.problem import bound_problem
    from toolkit.network.operating_point import operating_point

    out: list[str] = []
    if certificate.case.fingerprint != fingerprint(case):
        out.append(f"case: the fingerprint differs from case {case.name!r}'s data")
    try:
        op = operating_point(case)
        problem = bound_problem(op, scenario=certificate.network.scenario,
                                emf_band=float(certificate.network.emf_band))
    except InputError as error:
        return [*out, f"case: cannot rebuild the certificate's network: {error}"]
    network = certificate.network
    if list(problem.buses) != network.buses:
        return [*out, "case: the network's nodes differ"]
    arrays = {
        "G": (problem.G, network.G), "B": (problem.B, network.B),
        "E_ref": (problem.E_ref, network.E_ref),
        "delta_ref": (problem.delta_ref, network.delta_ref),
        "E_min": (problem.E_min, network.E_min), "E_max": (problem.E_max, network.E_max),
    }
    for name, (ours, theirs) in arrays.items():
        flat_ours = np.ravel(ours)
        flat_theirs = [v for row in theirs for v in (row if isinstance(row, list) else [row])]
        if len(flat_theirs) != flat_ours.size or not all(
            close(v, float(o), rtol=CASE_RTOL)
            for v, o in zip(flat_theirs, flat_ours, strict=True)
        ):
            out.append(f"case: network {name} differs from the case's own")
    for machine in certificate.machines:
        k = machine.index
        if not 0 <= k < len(case.machines):
            continue
        checks = {
            "M": (machine.M, case.M[k]), "D": (machine.D, case.D[k]),
            "H_s": (machine.H_s, case.H_system[k]),
            "mva_base": (machine.mva_base, case.machines[k].mva_base),
            "P_m^d": (machine.pm_d, op.Pm0[k]),
        }
        for name, (theirs, ours) in checks.items():
            if not close(theirs, float(ours), rtol=CASE_RTOL):
                out.append(f"case: bus {machine.bus}: {name} differs from the case's own")
    return out
