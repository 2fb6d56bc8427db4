"""Bind a certificate to its case: recompute every datum from the case and compare exactly.

The trusted base (:mod:`toolkit.verifier`) shows that a certificate's claims follow from the
numbers in the file. This module shows that those numbers are a given case's: it runs the
toolkit's own power flow, Kron reduction and (for a scenario) the fault-on simulation on the
case, converts every resulting float to its exact rational value, and compares with the file with
**no tolerance**: the claim must hold for the case's own numbers. Compared:

- the case section: name, data fingerprint, buses and units, base, frequency, damping;
- the network section: the scenario, the network state, nodes (buses and units), fixed flags,
  G, B, the reference state, the EMF box (from the certificate's band), the reference powers;
- the machines: exactly one entry per controlled machine of the case, in case order, with
  machine number, bus, unit, index, rating, H, M, D and P_m^d;
- the initial state: with a scenario, the fault-on period is simulated again with the
  certificate's own gains and constants and every state at clearing compared; without one, the
  equilibrium.

A robust certificate is compared member by member (:func:`compare_robust_with_case`): every
listed contingency's network and state at clearing are recomputed.

What this trusts: the toolkit's case data, power flow, reduction and simulator (a bug there
that also produced the certificate is not caught here); the comparison itself is exact.
"""

from __future__ import annotations

from fractions import Fraction
from typing import TYPE_CHECKING

import numpy as np

from toolkit.cases.case import Case
from toolkit.errors import InputError
from toolkit.verifier.schema import CaseInfo, Certificate, RobustCertificate, machine_label

if TYPE_CHECKING:
    from toolkit.network.operating_point import OperatingPoint

__all__ = ["compare_robust_with_case", "compare_with_case"]


def _flat(value: object, path: str = "") -> list[tuple[str, object]]:
    if isinstance(value, list):
        out: list[tuple[str, object]] = []
        for k, item in enumerate(value):
            out.extend(_flat(item, f"{path}[{k}]"))
        return out
    return [(path, value)]


def _label(key: tuple) -> str:
    """``"23"`` or ``"23#2"`` from a (machine, bus, unit, index) key."""
    return machine_label(key[1], key[2])


def _show(value: object) -> str:
    if isinstance(value, Fraction):
        return f"{float(value):.17g}"
    return repr(value)


def _compare(field: str, theirs: object, ours: object, case_name: str) -> list[str]:
    """One line if the two values (scalars or nested lists) differ anywhere."""
    flat_theirs, flat_ours = _flat(theirs), _flat(ours)
    if len(flat_theirs) != len(flat_ours) or [p for p, _ in flat_theirs] != \
            [p for p, _ in flat_ours]:
        return [f"case: {field} has a different shape from case {case_name!r}'s "
                f"({len(flat_theirs)} entries in the certificate, {len(flat_ours)} in the case)"]
    differing = [(p, a, b) for (p, a), (_, b) in zip(flat_theirs, flat_ours, strict=True)
                 if a != b or type(a) is not type(b)]
    if not differing:
        return []
    where, a, b = differing[0]
    many = f" ({len(differing)} of {len(flat_ours)} entries; first at {where})" \
        if len(flat_ours) > 1 else ""
    return [f"case: {field} differs from case {case_name!r}'s own{many}: {_show(a)} in the "
            f"certificate, {_show(b)} in the case"]


def compare_with_case(certificate: Certificate, case: Case, *,
                      op: OperatingPoint | None = None,
                      info: CaseInfo | None = None) -> list[str]:
    """Every difference between the certificate's data and the case's own, one line per field.

    ``op`` (the case's operating point) and ``info`` (its case section) may be given when
    already computed (:func:`toolkit.certificates.build.case_data`).

    Returns
    -------
    list of str
        Empty when every datum equals the case's exactly.
    """
    from toolkit.certificates.build import case_data

    network = certificate.network
    name = case.name
    try:
        data = case_data(case, network.scenario, network.emf_band, network.theta_deg, op=op,
                         info=info)
    except InputError as error:
        return [f"case: cannot rebuild the certificate's network from case {name!r}: {error}"]
    out: list[str] = []
    theirs_case, ours_case = certificate.case, data.case
    for field in ("name", "fingerprint", "buses", "units", "base_mva", "f_hz", "damping_pu"):
        out += _compare(f"case.{field}", getattr(theirs_case, field), getattr(ours_case, field),
                        name)
    ours_net = data.network
    for field in ("state", "scenario", "buses", "units", "fixed", "G", "B", "E_ref", "delta_ref",
                  "E_min", "E_max", "P_ref", "Q_ref", "P_ref_error"):
        out += _compare(f"network.{field}", getattr(network, field), getattr(ours_net, field),
                        name)
    keys = ("machine", "bus", "unit", "index")
    listed = [tuple(getattr(m, k) for k in keys) for m in certificate.machines]
    expected = [tuple(m[k] for k in keys) for m in data.machines]
    if listed != expected:
        missing = [e for e in expected if e not in listed]
        extra = [e for e in listed if e not in expected]
        detail = "; ".join(
            part for part in (
                f"missing {', '.join(f'machine {e[0]} (bus {_label(e)})' for e in missing)}"
                if missing else "",
                f"not in the case {', '.join(f'machine {e[0]} (bus {_label(e)})' for e in extra)}"
                if extra else "",
            ) if part) or "a different order"
        out.append(f"case: the certificate's machines are not the controlled machines of case "
                   f"{name!r} ({detail})")
    by_index = {m["index"]: m for m in data.machines}
    for machine in certificate.machines:
        ours = by_index.get(machine.index)
        if ours is None:
            continue
        for field in ("mva_base", "H_s", "M", "D", "pm_d"):
            out += _compare(f"bus {machine.label}: {field}", getattr(machine, field), ours[field],
                            name)
    if listed == expected and not out:
        out += _compare_initial_state(certificate, data)
    return out


def compare_robust_with_case(robust: RobustCertificate, case: Case) -> list[str]:
    """Every member's differences from the case (:func:`compare_with_case`), prefixed.

    Each listed contingency's network, machines and simulated state at clearing are recomputed
    from the case and compared exactly; one line per mismatching field,
    ``"<contingency>: case: ..."``.
    """
    from toolkit.certificates.build import case_info
    from toolkit.network.operating_point import operating_point

    try:  # one power flow and one fingerprint for every member
        op, info = operating_point(case), case_info(case)
    except InputError as error:
        return [f"case: cannot compute the operating point of case {case.name!r}: {error}"]
    out: list[str] = []
    for member in robust.members:
        out += [f"{member.contingency}: {line}"
                for line in compare_with_case(member.certificate, case, op=op, info=info)]
    return out


def _compare_initial_state(certificate: Certificate, data) -> list[str]:  # noqa: ANN001
    """Re-run the fault-on simulation with the certificate's constants and compare exactly."""
    from toolkit.certificates.build import initial_state

    machines = certificate.machines
    epsilon = np.array([float(m.epsilon) for m in machines])  # one per machine (may differ)
    beta = np.array([float(m.beta) for m in machines])
    k1 = np.array([float(m.k1) for m in machines])
    k2 = np.array([float(m.k2) for m in machines])
    c_max = np.array([float(m.C_max) for m in machines])
    c_start = np.array([float(m.transient.C_hat_start) for m in machines])
    dp_start = np.array([float(m.transient.dP_hat_start) for m in machines])
    for name, values, stored in (("C_hat_start", c_start, [m.transient.C_hat_start
                                                            for m in machines]),
                                 ("dP_hat_start", dp_start, [m.transient.dP_hat_start
                                                             for m in machines])):
        if [Fraction(v) for v in values] != list(stored):
            return [f"case: the certificate's {name} is not a float; its fault-on simulation "
                    "cannot be reproduced"]
    try:
        t0, x1, x2, c_hat, dp_hat, _ = initial_state(
            data.op, certificate.network.scenario, k1, k2, c_max, epsilon, beta, c_start,
            dp_start, None if certificate.region is None else
            (float(certificate.region.pm_min), float(certificate.region.pm_max_ratio)))
    except InputError as error:
        return [f"case: cannot simulate the certificate's fault-on period: {error}"]
    out: list[str] = []
    exact = lambda values: [Fraction(float(v)) for v in values]  # noqa: E731
    recorded = {
        "t0": [m.transient.t0 for m in machines],
        "x1_0": [m.transient.x1_0 for m in machines],
        "x2_0": [m.transient.x2_0 for m in machines],
        "C_hat0": [m.transient.C_hat0 for m in machines],
        "dP_hat0": [m.transient.dP_hat0 for m in machines],
    }
    recomputed = {
        "t0": [Fraction(float(t0))] * len(machines), "x1_0": exact(x1), "x2_0": exact(x2),
        "C_hat0": exact(c_hat), "dP_hat0": exact(dp_hat),
    }
    for field, values in recorded.items():
        out += _compare(f"initial state {field}", values, recomputed[field],
                        data.case.name)
    return out
