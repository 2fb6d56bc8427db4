"""The certificate's conditions as smooth constraints and bounds of a design.

A design must be certifiable: the final point is certified by :func:`toolkit.certificates.robust
.certify_robust` on the design scenarios' networks and verified by the trusted base, and that
decides; during the optimisation the conditions it will check are imposed in closed form:

- **the admissible region** (``toolkit.gains.region``; the unknown damping ``d`` in
  ``[d_lo, d_hi]``, both end points): ``4 M k1 (k2 + d) > D d^2``, written as the smooth margin
  ``m(d) = k2 + d - D d^2 / (4 M k1) >= MARGIN`` (pu s/rad; ``k1 > 0`` is the log-variable's).
  ``P`` positive definite (``M k1 + D k2 > 0``) follows from it;
- **the interconnection bound**: ``C_max > C_i`` with ``C_i`` the certificate's own bound (exact
  global supremum, or regional for an angle region Theta) of each machine, the largest over the
  design scenarios' post-fault networks (one ``C_max`` serves them all): a lower bound of
  ``c_max``;
- **the authority** (with a fraction ``F``): ``C_max <= F x rating`` (``S_m / S_b``): an upper
  bound of ``c_max``. When ``F x rating`` is below the bound the certificate cannot hold: the
  design keeps ``C_max = F x rating`` and reports the certificate as failing.

Nothing else of the certificate depends on the design variables except the transient bounds,
which a certificate reports but which do not decide whether it holds (without an angle region;
with one, the regional self-consistency does, and the certificate decides it).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from toolkit.cases.case import Case
from toolkit.errors import InputError

__all__ = ["ADMISSIBLE_MARGIN", "BOUND_MARGIN", "CertificateNeeds", "admissible_margins",
           "certificate_needs"]

ADMISSIBLE_MARGIN = 1e-6
"""Smallest margin ``k2 + d - D d^2 / (4 M k1)`` of a design, pu s/rad (the exact check needs
it > 0)."""
BOUND_MARGIN = 1e-4
"""``C_max`` at least ``(1 + BOUND_MARGIN) C_i``: the exact check needs ``C_max > C_i`` for
``C_max`` rounded to four digits."""


@dataclass(frozen=True)
class CertificateNeeds:
    """What the certificate needs of the designed values, per controlled machine.

    Attributes
    ----------
    buses : numpy.ndarray of int
        The controlled machines.
    M, D : numpy.ndarray
        Inertia (pu s^2/rad) and nominal damping (pu s/rad), system base.
    d_lo, d_hi : numpy.ndarray
        The unknown damping deviation's range, pu s/rad (system base).
    d_range_pu : tuple of float
        The same range as given, pu on each machine's own base.
    C : numpy.ndarray
        The largest bound ``C_i`` over the design scenarios (pu): ``C_max`` must exceed it.
    C_by_scenario : numpy.ndarray
        The bound of every machine on every design scenario's network (scenarios x machines).
    rating : numpy.ndarray
        ``S_m / S_b``, pu.
    theta_deg : float or None
        The angle region of a regional bound, or None for the global one.
    """

    buses: np.ndarray
    M: np.ndarray
    D: np.ndarray
    d_lo: np.ndarray
    d_hi: np.ndarray
    d_range_pu: tuple[float, float]
    C: np.ndarray
    C_by_scenario: np.ndarray
    rating: np.ndarray
    theta_deg: float | None

    def c_max_bounds(self, fraction: float | None, upper: float | None = None
                     ) -> tuple[np.ndarray, np.ndarray, bool]:
        """``(lower, upper, certifiable)`` bounds of ``c_max`` per machine (pu).

        The lower bound is ``(1 + BOUND_MARGIN) C_i``, the upper ``F x rating`` with a fraction
        ``F``, else ``upper`` (pu) or ten times the lower bound. Where ``F x rating`` is below
        the lower bound both bounds are ``F x rating`` and ``certifiable`` is False.
        """
        lower = self.C * (1 + BOUND_MARGIN)
        if fraction is not None:
            cap = fraction * self.rating
        else:
            cap = np.full_like(lower, upper) if upper is not None else 10 * lower
        certifiable = bool(np.all(cap >= lower))
        return np.minimum(lower, cap), np.maximum(cap, np.minimum(lower, cap)), certifiable


def certificate_needs(case: Case, scenarios: Sequence[str], d_range_pu: tuple[float, float],
                      theta_deg: float | None = None, emf_band: float | None = None
                      ) -> CertificateNeeds:
    """The certificate's bounds ``C_i`` on the design scenarios' networks and the region data.

    The bounds are the certificate's own computation (:func:`toolkit.certificates.robust
    .robust_bounds`: the closed-form global supremum, or the window partition for ``theta_deg``).

    Raises
    ------
    InputError
        For a bad damping range, angle region or EMF band, or a scenario whose network cannot
        be built.
    """
    from toolkit.certificates.build import CertifyOptions
    from toolkit.certificates.robust import robust_bounds
    from toolkit.gains.region import gain_problem

    gp = gain_problem(case, d_range_pu)
    options = CertifyOptions(d_range_pu=tuple(d_range_pu), theta_deg=theta_deg,
                             emf_band=emf_band)
    C = robust_bounds(case, options, list(scenarios))
    dynamic = np.flatnonzero(case.dynamic)
    rating = np.array([case.machines[k].mva_base / case.base_mva for k in dynamic])
    if not np.all(np.isfinite(C)):
        raise InputError("an interconnection bound of the design scenarios is not finite")
    return CertificateNeeds(np.asarray(gp.bus), gp.M, gp.D, gp.d_lo, gp.d_hi,
                            (float(d_range_pu[0]), float(d_range_pu[1])), C.max(axis=0), C,
                            rating, theta_deg)


def admissible_margins(values: Mapping[str, np.ndarray], needs: CertificateNeeds
                       ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The admissible-region margins and their derivatives.

    Returns
    -------
    margins : numpy.ndarray
        ``k2 + d - D d^2 / (4 M k1) - ADMISSIBLE_MARGIN`` for every machine at ``d_lo``, then at
        ``d_hi`` (2n entries, pu s/rad; >= 0 inside the region).
    jacobian : dict of str to numpy.ndarray
        Per variable, ``d margins / d value`` (2n x n).
    """
    k1, k2 = np.asarray(values["k1"], dtype=float), np.asarray(values["k2"], dtype=float)
    n = k1.size
    margins, d_k1, d_k2 = [], np.zeros((2 * n, n)), np.zeros((2 * n, n))
    for j, d in enumerate((needs.d_lo, needs.d_hi)):
        c = needs.D * d * d / (4 * needs.M)
        margins.append(k2 + d - c / k1 - ADMISSIBLE_MARGIN)
        rows = np.arange(n) + j * n
        d_k1[rows, np.arange(n)] = c / k1**2
        d_k2[rows, np.arange(n)] = 1.0
    zeros = np.zeros((2 * n, n))
    jac = {"k1": d_k1, "k2": d_k2, "epsilon": zeros, "beta": zeros, "c_max": zeros}
    return np.concatenate(margins), jac
