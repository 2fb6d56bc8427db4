"""Gain certificates: ``certify`` computes one, ``verify`` re-checks it with no solver.

A certificate states, for one network, one set of gains and stated assumptions, that the paper's
theorem (as ``grac proofs`` corrected it) holds machine by machine, and carries every number a
third party needs to check that in exact rational arithmetic.
"""

from toolkit.certificates.build import CertifyOptions, certify
from toolkit.certificates.schema import Certificate, dump_certificate, parse_certificate
from toolkit.certificates.verify import Verification, read_certificate, verify

__all__ = [
    "Certificate",
    "CertifyOptions",
    "Verification",
    "certify",
    "dump_certificate",
    "parse_certificate",
    "read_certificate",
    "verify",
]
