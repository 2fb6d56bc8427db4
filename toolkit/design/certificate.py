"""The certificate of a design: certified on the design scenarios, verified by the trusted base.

The designed values (per machine ``k1``, ``k2``, ``epsilon``, ``beta``, ``C_max``) are certified
by :func:`toolkit.certificates.robust.certify_robust` on every design scenario's post-fault
network (one member each, its initial state simulated through the scenario's fault-on period),
with the design's damping range and angle region. The verdict that counts is not the one the
certificate records but the one the trusted base recomputes from the file
(:func:`toolkit.certificates.verification.verify`, standard library and exact arithmetic) and,
with ``compare_case``, its data compared exactly with the case (every member's network and
state at clearing recomputed): what ``grac verify CERT.json --case CASE`` says. A certificate
that does not hold is reported as such, with its failures, never as a pass.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from toolkit.cases.case import Case

__all__ = ["DesignCertificate", "certify_design"]


@dataclass(frozen=True)
class DesignCertificate:
    """A design's robust certificate and its verification.

    Attributes
    ----------
    certificate : toolkit.verifier.schema.RobustCertificate
        The certificate (one member per design scenario).
    claimed : bool
        What the certificate itself says (``holds``).
    holds : bool
        What the trusted base (and the case comparison) say: the verdict.
    failures : tuple of str
        The verification's failed checks (empty when it holds).
    members : tuple of str
        The contingencies it certifies.
    compared_with_case : bool
        Whether the data were compared with the case.
    """

    certificate: object
    claimed: bool
    holds: bool
    failures: tuple[str, ...]
    members: tuple[str, ...]
    compared_with_case: bool


def certify_design(case: Case, values: Mapping[str, np.ndarray], scenarios: Sequence[str],
                   d_range_pu: tuple[float, float] = (0.0, 0.0),
                   theta_deg: float | None = None, emf_band: float | None = None,
                   compare_case: bool = True, obligations: list | None = None,
                   op: object | None = None) -> DesignCertificate:
    """Certify the designed values on the design scenarios and verify the certificate.

    Parameters
    ----------
    case : Case
        The case.
    values : mapping of str to numpy.ndarray
        Per controlled machine ``k1`` (pu/rad), ``k2`` (pu s/rad), ``epsilon`` (rad), ``beta``
        (1/s) and ``c_max`` (pu).
    scenarios : sequence of str
        The design scenarios (the members).
    d_range_pu, theta_deg, emf_band
        The damping range (pu on each machine's base), angle region (degrees) and EMF band
        of the certificate.
    compare_case : bool
        Also compare the certificate's data with the case (``verify --case``).
    obligations : list, optional
        Proof obligation statuses (from the proof cache when omitted).
    op : OperatingPoint, optional
        The case's operating point, if already computed.
    """
    from toolkit.certificates.build import CertifyOptions
    from toolkit.certificates.robust import certify_robust
    from toolkit.certificates.verification import verify

    def per_machine(name: str) -> tuple[float, ...]:
        return tuple(float(v) for v in np.asarray(values[name], dtype=float))

    options = CertifyOptions(
        gains=(per_machine("k1"), per_machine("k2")), d_range_pu=tuple(d_range_pu),
        theta_deg=theta_deg, emf_band=emf_band, c_max=per_machine("c_max"),
        epsilon=per_machine("epsilon"), beta=per_machine("beta"))
    certificate = certify_robust(case, options, list(scenarios), obligations=obligations, op=op)
    result = verify(certificate, case if compare_case else None)
    return DesignCertificate(certificate, bool(certificate.holds), bool(result.holds),
                             tuple(result.failures), tuple(result.members), compare_case)
