"""``verify``: re-check a certificate from the file alone, in exact arithmetic (trusted base).

Every condition is recomputed from its formula (:mod:`toolkit.verifier.conditions`) and compared
with what the file records; the regional section, ``holds`` and ``failures`` are recomputed too.
Nothing here compares the data with a case: that is :mod:`toolkit.certificates.binding`, which
uses the toolkit's own power flow, reduction and simulator and then compares exactly.

Result: ``holds`` (exit 0) or a list of failed checks, one line each (exit 1); a malformed file
raises :class:`toolkit.errors.InputError` (exit 2) when it is read.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from toolkit.verifier.claims import ASSUMPTIONS
from toolkit.verifier.conditions import (
    Context,
    machine_conditions,
    network_conditions,
    obligations_condition,
)
from toolkit.verifier.exact import PI_LOW
from toolkit.verifier.region import region_conditions
from toolkit.verifier.schema import Certificate, Regional

__all__ = ["Verification", "regional_section", "failure_lines", "finalise", "verify"]


@dataclass(frozen=True)
class Verification:
    """Outcome of a verification.

    Attributes
    ----------
    holds : bool
        The certificate is internally consistent and every condition passes.
    failures : tuple of str
        One line per failed check.
    checked : int
        Number of conditions recomputed.
    members : tuple of str
        For a robust certificate, the contingencies it certifies (in file order); empty for a
        certificate.
    """

    holds: bool
    failures: tuple[str, ...]
    checked: int
    members: tuple[str, ...] = ()


def regional_section(certificate: Certificate) -> Regional | None:
    """The regional self-consistency section, or None for a global certificate.

    A regional bound holds while ``|delta_ij - delta_ij^r| <= Theta`` for every pair. With the
    desired point at the reference state, ``delta_ij - delta_ij^r = x1_j - x1_i``, so the certified
    ``|x1_i| <= r_i`` give ``|delta_ij - delta_ij^r| <= r_i + r_j`` (``r = 0`` for an infinite
    bus). If that is below Theta for every pair and the initial state is inside the region, the
    trajectory cannot reach the region's boundary, so the bound holds for all ``t >= t0``.
    """
    network = certificate.network
    if network.theta_deg is None:
        return None
    n = len(network.buses)
    radius = [Fraction(0)] * n
    start = [Fraction(0)] * n
    for machine in certificate.machines:
        if 0 <= machine.index < n:
            radius[machine.index] = machine.transient.x1_max
            start[machine.index] = machine.transient.x1_0
    # the largest pair sum is the sum of the two largest radii (one of them a fixed node's 0)
    top = sorted(radius, reverse=True)[:2] + [Fraction(0), Fraction(0)]
    excursion = top[0] + top[1] if n > 1 else Fraction(0)
    initial = max(start) - min(start) if n > 1 else Fraction(0)
    theta_low = network.theta_deg * PI_LOW / 180  # below Theta in rad
    return Regional(
        theta_deg=network.theta_deg,
        max_pair_excursion=excursion,
        initial_pair_excursion=initial,
        self_consistent=bool(excursion < theta_low and initial < theta_low),
    )


def failure_lines(certificate: Certificate, context: Context | None = None) -> list[str]:
    """One line per failed condition (network, obligations, machines by bus, regional)."""
    context = context or Context(certificate)
    lines = [f"network: {c.name}: {c.detail}" for c in network_conditions(context)
             if not c.passed]
    obligations = obligations_condition(certificate)
    if not obligations.passed:
        lines.append(f"obligations: {obligations.name} differ from {obligations.detail}")
    if certificate.assumptions != list(ASSUMPTIONS):
        lines.append("assumptions: the stated assumptions are not the ones this certificate "
                     "format certifies under")
    for machine in certificate.machines:
        lines.extend(f"bus {machine.label}: {c.name}: {c.detail}"
                     for c in machine.conditions if not c.passed)
    if certificate.region is not None:
        # with a region the certificate claims the region; the transient section's bounds are
        # claimed only where the trajectory is self-consistent (then they are implied)
        lines.extend(f"{c.name}: {c.detail}" for c in certificate.region.conditions
                     if not c.passed)
    elif certificate.regional is not None and not certificate.regional.self_consistent:
        lines.append(
            "regional: the certified angle excursions leave the region the bounds assume "
            f"(max |x1_i| + |x1_j| = {float(certificate.regional.max_pair_excursion):.4g} rad, "
            f"Theta = {float(certificate.regional.theta_deg):g} deg)"
        )
    return lines


def finalise(draft: Certificate) -> Certificate:
    """Recompute every condition, the regional section, ``holds`` and ``failures``."""
    context = Context(draft)
    machines = []
    for machine in draft.machines:
        conditions = machine_conditions(context, machine)
        machines.append(machine.model_copy(update={
            "conditions": conditions, "holds": all(c.passed for c in conditions)}))
    draft = draft.model_copy(update={"machines": machines})
    regional = regional_section(draft)
    draft = draft.model_copy(update={"regional": regional})
    if draft.region is not None:
        conditions = region_conditions(draft, draft.region)
        draft = draft.model_copy(update={"region": draft.region.model_copy(update={
            "conditions": conditions, "holds": all(c.passed for c in conditions)})})
    failures = failure_lines(draft, Context(draft))
    return draft.model_copy(update={"holds": not failures, "failures": failures})


def verify(certificate: Certificate) -> Verification:
    """Re-check a parsed certificate from its own numbers.

    A number so large or so degenerate that a check cannot be evaluated (an overflow, a division
    by zero) fails that certificate with one line; it never escapes as an exception.
    """
    try:
        return _verify(certificate)
    except (OverflowError, ZeroDivisionError, ValueError, ArithmeticError, IndexError,
            TypeError, KeyError) as error:  # a malformed shape the conditions did not catch
        line = f"a check could not be evaluated on these numbers ({type(error).__name__}: {error})"
        return Verification(holds=False, failures=(line,), checked=0)


def _verify(certificate: Certificate) -> Verification:
    context = Context(certificate)
    failures: list[str] = []
    checked = 0
    for condition in network_conditions(context):
        checked += 1
        if not condition.passed:
            failures.append(f"network: {condition.name} fails ({condition.detail})")
    checked += 1
    if not obligations_condition(certificate).passed:
        failures.append("obligations: the listed proof obligations or statuses are not the ones "
                        "this toolkit proves")
    if certificate.assumptions != list(ASSUMPTIONS):
        failures.append("assumptions: the stated assumptions are not the ones this certificate "
                        "format certifies under")
    network = certificate.network
    named = [(m.bus, m.unit) for m in certificate.machines]  # a machine is its bus and unit
    indices = [m.index for m in certificate.machines]
    expected = [k for k in range(len(network.buses)) if not network.fixed[k]] \
        if len(network.fixed) == len(network.buses) else []
    if len(set(named)) != len(named) or indices != expected or not expected:
        failures.append("machines: not exactly one entry per controlled node of the network")
    for machine in certificate.machines:
        recomputed = machine_conditions(context, machine)
        checked += len(recomputed)
        stored = {c.name: c for c in machine.conditions}
        if [c.name for c in machine.conditions] != [c.name for c in recomputed]:
            failures.append(f"bus {machine.label}: the recorded conditions are not the ones "
                            "checked")
        for condition in recomputed:
            record = stored.get(condition.name)
            if not condition.passed:
                failures.append(f"bus {machine.label}: {condition.name} fails ({condition.detail})")
            elif record is None or record != condition:
                failures.append(f"bus {machine.label}: {condition.name}: the record differs from "
                                "the recomputed check")
        holds = all(c.passed for c in recomputed)
        if machine.holds != holds:
            failures.append(f"bus {machine.label}: recorded holds = {machine.holds} but the "
                            f"conditions give {holds}")
    regional = regional_section(certificate)
    if regional != certificate.regional:
        failures.append("regional: the self-consistency section differs from its recomputation")
    elif regional is not None and not regional.self_consistent and certificate.region is None:
        failures.append("regional: the certified angle bounds leave the region the bounds assume")
    if certificate.region is not None:
        region = certificate.region
        recomputed = region_conditions(certificate, region)
        checked += len(recomputed)
        stored = {c.name: c for c in region.conditions}
        if [c.name for c in region.conditions] != [c.name for c in recomputed]:
            failures.append("region: the recorded conditions are not the ones checked")
        for condition in recomputed:
            if not condition.passed:
                failures.append(f"{condition.name} fails ({condition.detail})")
            elif stored.get(condition.name) != condition:
                failures.append(f"{condition.name}: the record differs from the recomputed "
                                "check")
        if region.holds != all(c.passed for c in recomputed):
            failures.append(f"region: recorded holds = {region.holds} but the conditions give "
                            f"{not region.holds}")
    rebuilt = certificate.model_copy(update={"regional": regional})
    if certificate.region is not None:
        rebuilt = rebuilt.model_copy(update={"region": certificate.region.model_copy(
            update={"conditions": region_conditions(certificate, certificate.region)})})
    return verdict(failures, certificate.failures, certificate.holds,
                   failure_lines(rebuilt, context), checked)


def verdict(failures: list[str], recorded_failures: list[str], recorded_holds: bool,
            lines: list[str], checked: int) -> Verification:
    """The verification: the checks' ``failures``, plus a line each where the file's recorded
    failure list or verdict differs from the recomputed ``lines`` (duplicates dropped)."""
    failures = list(failures)
    if recorded_failures != lines:
        failures.append("failures: the recorded failure list differs from the recomputed one")
    if recorded_holds != (not lines):
        failures.append(f"holds: recorded {recorded_holds} but the checks give {not lines}")
    unique = tuple(dict.fromkeys(failures))
    return Verification(holds=not unique, failures=unique, checked=checked)
