"""An independent linear model for the tests: the classical open-loop swing system written in numpy
and differentiated by central finite differences (no casadi, no toolkit model code).

States are ordered [delta_1, omega_1, delta_2, omega_2, ...] over the dynamic machines; infinite
buses stay at their operating point.
"""

from __future__ import annotations

import numpy as np


def classical_rhs(op, x: np.ndarray) -> np.ndarray:
    """dx/dt of the classical swing model, no control (P_m = P_m0), on the intact network."""
    case = op.case
    dynamic = np.flatnonzero(case.dynamic)
    delta = op.delta0.copy()
    delta[dynamic] = x[0::2]
    omega = x[1::2]
    phasor = op.E * np.exp(1j * delta)
    pe = np.real(phasor * np.conj(op.reduced.Y @ phasor))[dynamic]
    M, D = case.M[dynamic], case.D[dynamic]
    out = np.empty_like(x)
    out[0::2] = omega
    out[1::2] = (op.Pm0[dynamic] - pe - D * omega) / M
    return out


def finite_difference_state_matrix(op, step: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian of :func:`classical_rhs` at the operating point."""
    dynamic = np.flatnonzero(op.case.dynamic)
    x0 = np.zeros(2 * dynamic.size)
    x0[0::2] = op.delta0[dynamic]
    n = x0.size
    A = np.empty((n, n))
    for k in range(n):
        e = np.zeros(n)
        e[k] = step
        A[:, k] = (classical_rhs(op, x0 + e) - classical_rhs(op, x0 - e)) / (2 * step)
    return A
