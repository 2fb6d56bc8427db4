"""Robust certificates: one controller on every post-contingency network of a study (trusted base).

A robust certificate (:class:`toolkit.verifier.schema.RobustCertificate`) lists *members*, each a
complete version-3 certificate of one contingency's post-fault network, and a summary per
machine. :func:`verify_robust` re-checks, from the file alone:

- every member, with :func:`toolkit.verifier.core.verify` (its failures prefixed by its
  contingency);
- that the members are one study of one controller: at least one member, distinct non-empty
  contingency names, each member's ``network.scenario`` equal to its ``contingency``, every
  member with the robust file's case section and toolkit version, the same EMF band and region,
  and the same machines with the same controller (:data:`CONTROLLER_FIELDS`: gains, damping
  range, epsilon, beta, C_max, the adaptive states before the disturbance, and the
  network-independent data and matrices), so that only network-dependent fields differ;
- the summary: ``C_robust`` = the largest member ``C_i`` per machine and the first member
  attaining it, ``C_max > C_robust``, each machine's verdict;
- ``holds`` and ``failures``, recomputed like a certificate's (:func:`robust_failure_lines`).

What it cannot check: that the listed contingencies are all those of a study. The file certifies
exactly the contingencies it lists (``Verification.members``); a member left out of a file is
not detected by the file. That each member's data are its case's is what ``verify --case``
adds (:mod:`toolkit.certificates.binding`, member by member).
"""

from __future__ import annotations

from collections import Counter

from toolkit.verifier.core import Verification, verdict, verify
from toolkit.verifier.schema import (
    MachineCertificate,
    RobustCertificate,
    RobustMachine,
)

__all__ = ["CONTROLLER_FIELDS", "TRANSIENT_CONTROLLER_FIELDS", "consistency_lines",
           "finalise_robust", "robust_failure_lines", "robust_machines", "verify_robust"]

#: fields of a member's machine entry that every member must state identically: the machine's
#: data, the controller's constants and everything computed from them alone
CONTROLLER_FIELDS = (
    "machine", "bus", "unit", "index", "mva_base", "H_s", "M", "D", "M_over_D", "k1", "k2",
    "d_range_pu", "d_lo", "d_hi", "epsilon", "beta", "pm_d", "C_max", "P", "Q_lo", "Q_hi",
    "v1_dissipation_rate", "paper_rate",
)
#: fields of a member's transient section that every member must state identically: the
#: controller's adaptive states before the disturbance
TRANSIENT_CONTROLLER_FIELDS = ("C_hat_start", "dP_hat_start")


def _f(value: object) -> str:
    return f"{float(value):.6g}"  # type: ignore[arg-type]


def _controller_differences(ours: MachineCertificate, first: MachineCertificate) -> list[str]:
    fields = [name for name in CONTROLLER_FIELDS if getattr(ours, name) != getattr(first, name)]
    fields += [name for name in TRANSIENT_CONTROLLER_FIELDS
               if getattr(ours.transient, name) != getattr(first.transient, name)]
    return fields


def consistency_lines(robust: RobustCertificate) -> list[str]:
    """One line per way in which the members are not one study of one controller."""
    members = robust.members
    if not members:
        return ["members: a robust certificate lists at least one contingency"]
    lines: list[str] = []
    counts = Counter(member.contingency for member in members)
    lines += [f"members: contingency {name!r} is listed {count} times"
              for name, count in counts.items() if count > 1]
    if "" in counts:
        lines.append("members: a contingency has an empty name")
    first = members[0]
    reference = first.certificate
    for member in members:
        c, cert = member.contingency, member.certificate
        if cert.network.scenario != c:
            lines.append(f"{c}: the member's network is of scenario {cert.network.scenario!r}, "
                         "not of its contingency")
        if cert.case != robust.case:
            lines.append(f"{c}: the member's case section differs from the robust "
                         "certificate's")
        if cert.toolkit_version != robust.toolkit_version:
            lines.append(f"{c}: the member was made by grac {cert.toolkit_version}, the robust "
                         f"certificate by {robust.toolkit_version}")
        if member is first:
            continue
        if (cert.network.emf_band, cert.network.theta_deg) != \
                (reference.network.emf_band, reference.network.theta_deg):
            lines.append(f"{c}: the EMF band or the angle region differs from member "
                         f"{first.contingency!r}'s")
        ours = [(m.machine, m.bus, m.unit) for m in cert.machines]
        theirs = [(m.machine, m.bus, m.unit) for m in reference.machines]
        if ours != theirs:
            lines.append(f"{c}: the machines are not member {first.contingency!r}'s")
            continue
        for mine, base in zip(cert.machines, reference.machines, strict=True):
            fields = _controller_differences(mine, base)
            if fields:
                lines.append(f"{c}: bus {mine.label}: the controller differs from member "
                             f"{first.contingency!r}'s ({', '.join(fields)})")
    return lines


def robust_machines(robust: RobustCertificate) -> list[RobustMachine]:
    """The per-machine summary recomputed from the members (the first member's machines).

    ``C_robust`` is the largest ``C_i`` over the members that list the machine at the same
    position, ``worst`` the first of them attaining it; ``holds`` that the machine holds in every
    member and ``C_max > C_robust``.
    """
    if not robust.members:
        return []
    out: list[RobustMachine] = []
    for slot, base in enumerate(robust.members[0].certificate.machines):
        entries = [(member.contingency, member.certificate.machines[slot])
                   for member in robust.members
                   if len(member.certificate.machines) > slot
                   and (member.certificate.machines[slot].bus,
                        member.certificate.machines[slot].unit) == (base.bus, base.unit)]
        worst, top = entries[0][0], entries[0][1].bound.C
        for contingency, machine in entries[1:]:
            if machine.bound.C > top:
                worst, top = contingency, machine.bound.C
        holds = all(machine.holds for _, machine in entries) and base.C_max > top
        out.append(RobustMachine(machine=base.machine, bus=base.bus, unit=base.unit, k1=base.k1,
                                 k2=base.k2, C_max=base.C_max, C_robust=top, worst=worst,
                                 holds=holds))
    return out


def _summary_lines(machines: list[RobustMachine]) -> list[str]:
    return [f"bus {m.label}: C_max = {_f(m.C_max)} pu is not above C_robust = {_f(m.C_robust)} "
            f"pu (contingency {m.worst})" for m in machines if not m.C_max > m.C_robust]


def robust_failure_lines(robust: RobustCertificate) -> list[str]:
    """The study's consistency lines, each member's failures (prefixed), the summary's."""
    lines = consistency_lines(robust)
    for member in robust.members:
        lines += [f"{member.contingency}: {line}" for line in member.certificate.failures]
    return lines + _summary_lines(robust.machines)


def finalise_robust(draft: RobustCertificate) -> RobustCertificate:
    """Recompute the summary, ``holds`` and ``failures`` (the members are finalised already)."""
    draft = draft.model_copy(update={"machines": robust_machines(draft)})
    failures = robust_failure_lines(draft)
    return draft.model_copy(update={"holds": not failures, "failures": failures})


def verify_robust(robust: RobustCertificate) -> Verification:
    """Re-check a parsed robust certificate from its own numbers (every member, the study).

    ``Verification.members`` lists the contingencies the file certifies. A check that cannot be
    evaluated on the numbers fails the certificate with one line, as in
    :func:`toolkit.verifier.core.verify`.
    """
    members = tuple(member.contingency for member in robust.members)
    try:
        result = _verify_robust(robust)
    except (OverflowError, ZeroDivisionError, ValueError, ArithmeticError, IndexError,
            TypeError, KeyError) as error:
        line = f"a check could not be evaluated on these numbers ({type(error).__name__}: {error})"
        return Verification(holds=False, failures=(line,), checked=0, members=members)
    return Verification(holds=result.holds, failures=result.failures, checked=result.checked,
                        members=members)


def _verify_robust(robust: RobustCertificate) -> Verification:
    failures: list[str] = []
    checked = 0
    for member in robust.members:
        result = verify(member.certificate)
        checked += result.checked
        failures += [f"{member.contingency}: {line}" for line in result.failures]
    study = consistency_lines(robust)
    checked += 1
    failures += study
    machines = robust_machines(robust)
    checked += len(machines)
    if machines != robust.machines:
        recorded = {(m.bus, m.unit): m for m in robust.machines}
        differing = [(m.bus, m.unit) for m in machines
                     if recorded.get((m.bus, m.unit)) != m]
        if len(robust.machines) != len(machines) or not differing:
            failures.append("machines: the summary does not list the members' machines")
        for m in machines:
            if (m.bus, m.unit) in differing:
                failures.append(f"bus {m.label}: the summary differs from its recomputation "
                                f"(C_robust = {_f(m.C_robust)} pu, contingency {m.worst}, "
                                f"C_max = {_f(m.C_max)} pu, holds = {m.holds})")
    failures += _summary_lines(machines)
    rebuilt = robust.model_copy(update={"machines": machines})
    return verdict(failures, robust.failures, robust.holds, robust_failure_lines(rebuilt),
                   checked)
