"""``verify``: the trusted base's check of a certificate, and with a case the data comparison.

Without a case this is exactly :func:`toolkit.verifier.core.verify` (standard library and the
schema only), or for a robust certificate :func:`toolkit.verifier.robust.verify_robust`, and the
result says that the data were not compared with any case. With a case,
:func:`toolkit.certificates.binding.compare_with_case` (which uses the toolkit's power flow,
reduction and simulator) recomputes every datum of the certificate from the case and compares
it exactly; for a robust certificate, every member's (one line per mismatch, prefixed by its
contingency).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from toolkit.verifier.core import Verification
from toolkit.verifier.core import verify as verify_file
from toolkit.verifier.reading import read_any_certificate, read_certificate
from toolkit.verifier.robust import verify_robust
from toolkit.verifier.schema import Certificate, RobustCertificate

if TYPE_CHECKING:
    from toolkit.cases.case import Case

__all__ = ["NOT_COMPARED", "Verification", "read_any_certificate", "read_certificate", "verify"]

#: what a verification without a case did not check
NOT_COMPARED = ("the data were not compared with any case: the checks show the claims follow "
                "from the numbers in the file, not that those numbers are a given case's")


def verify(certificate: Certificate | RobustCertificate,
           case: Case | None = None) -> Verification:
    """Re-check a parsed certificate or robust certificate; with a case, also compare its data.

    Parameters
    ----------
    certificate : Certificate or RobustCertificate
        The parsed certificate. A robust certificate certifies exactly the contingencies it
        lists (``Verification.members``).
    case : Case, optional
        Recompute the certificate's data (machines, M, D, H, bases, damping, the scenario's
        reduced network, the reference state, the EMF box, the simulated initial state) from
        this case and compare them exactly; one failure line per mismatching field (for a
        robust certificate, per member and field, prefixed by the contingency).
    """
    robust = isinstance(certificate, RobustCertificate)
    result = verify_robust(certificate) if robust else verify_file(certificate)
    if case is None:
        return result
    from toolkit.certificates.binding import compare_robust_with_case, compare_with_case

    mismatches = (compare_robust_with_case(certificate, case) if robust
                  else compare_with_case(certificate, case))
    failures = tuple(dict.fromkeys([*result.failures, *mismatches]))
    return Verification(holds=not failures, failures=failures,
                        checked=result.checked + (len(result.members) if robust else 1),
                        members=result.members)
