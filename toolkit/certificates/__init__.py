"""Gain certificates: ``certify`` computes one, ``verify`` re-checks it with no solver.

A certificate states, for one network, one set of gains and stated assumptions, that the paper's
theorem (as ``grac proofs`` corrected it) holds machine by machine, and carries every number a
third party needs to check that in exact rational arithmetic. The checking is done by the trusted
base :mod:`toolkit.verifier`, which imports nothing of this package; :func:`verify` with a case
also compares the certificate's data with the case's own (:mod:`toolkit.certificates.binding`).
:func:`certify_robust` certifies one controller on every post-contingency network of a study
(a robust certificate, :mod:`toolkit.certificates.robust`). :func:`load_certified_controller`
gives a certificate's controller as simulation parameters and :func:`bound_report` compares a run
with its bounds (:mod:`toolkit.certificates.controller`).

The names below are loaded on first use, so that ``import toolkit.certificates`` (and ``verify``)
does not pull in the solvers.
"""

from toolkit.lazy import lazy_exports

__all__ = [
    "Certificate",
    "CertifiedController",
    "CertifyOptions",
    "RobustCertificate",
    "Verification",
    "bound_report",
    "certify",
    "certify_robust",
    "dump_certificate",
    "load_certified_controller",
    "parse_any_certificate",
    "parse_certificate",
    "read_any_certificate",
    "read_certificate",
    "verify",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "Certificate": "toolkit.verifier.schema",
    "RobustCertificate": "toolkit.verifier.schema",
    "dump_certificate": "toolkit.verifier.schema",
    "parse_certificate": "toolkit.verifier.reading",
    "parse_any_certificate": "toolkit.verifier.reading",
    "read_certificate": "toolkit.verifier.reading",
    "read_any_certificate": "toolkit.verifier.reading",
    "Verification": "toolkit.verifier.core",
    "verify": "toolkit.certificates.verification",
    "CertifyOptions": "toolkit.certificates.build",
    "certify": "toolkit.certificates.build",
    "certify_robust": "toolkit.certificates.robust",
    "CertifiedController": "toolkit.certificates.controller",
    "bound_report": "toolkit.certificates.controller",
    "load_certified_controller": "toolkit.certificates.controller",
})
