"""What a certificate of this format claims, and under which assumptions (trusted base).

The verifier accepts a certificate only if it states exactly these assumptions and relies on
exactly these proof obligations with these statuses (the ones ``grac proofs`` gives them: the
verifier does not run sympy, it checks the certificate claims no more than was proved), every one
of them proved or corrected.
"""

from __future__ import annotations

__all__ = ["ASSUMPTIONS", "CITABLE_STATUSES", "REQUIRED_OBLIGATIONS"]

ASSUMPTIONS = (
    "Classical machine model of the paper (eqn 1): constant EMF magnitude behind x'_d, or an EMF "
    "anywhere in the stated band; no governor, exciter, saturation or mechanical power limits "
    "(limits break the theorem's control law).",
    "Loads are constant admittances; the network is the reduced network stated here (intact, or "
    "the post-fault network of the scenario) and does not change after t0.",
    "The controller of Theorem 1 as corrected by grac proofs: dC_hat/dt = |s_i| projected at "
    "C_max, d(dP_hat)/dt = s_i, g_i = +s_i / (|s_i| + epsilon e^(-beta (t - t0))), "
    "s_i = x1 + (M_i/D_i) x2.",
    "The plant damping is D_i + d_i with d_i anywhere in [d_lo, d_hi]; M_i and the ratio M_i/D_i "
    "used by the controller are exact.",
    "The desired point is the reference state (E^r, delta^r) of the network section; the "
    "mismatch dP_m = P_ei^r - P_m^d is the constant the adaptive law estimates.",
    "A regional bound C_i holds only while |delta_ij - delta_ij^r| <= Theta for every pair; the "
    "certificate is then valid only if it is self-consistent (section regional).",
    "Numbers are exact rationals: the network and machine data are the exact binary values of "
    "the case's floats, and every statement is exact for those numbers.",
)

#: the statuses a certificate may cite: a refutation (or an open obligation) is nothing to rely on
CITABLE_STATUSES = ("proved", "corrected")

#: the proof obligations a certificate relies on, with the status grac proofs gives them (the
#: refuted ones, adaptive-laws-literal and adaptive-laws-no-abs, say what the controller must not
#: be; the corrected laws and g_i it uses are proved by smoothed-g-sign and smoothed-chain)
REQUIRED_OBLIGATIONS: dict[str, str] = {
    "error-dynamics": "corrected",
    "lyapunov-matrix": "proved",
    "smoothed-g-sign": "corrected",
    "smoothed-chain": "corrected",
    "paper-bound": "corrected",
    "exact-bound": "proved",
    "damping-error-system": "corrected",
    "damping-condition": "corrected",
    "decay-rate": "corrected",
    "integration-bound": "corrected",
    "limit-argument": "corrected",
}
