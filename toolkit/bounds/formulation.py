"""The regional bound as a quadratically constrained quadratic programme (QCQP) in real form.

With ``u_k = E_k e^{j(delta_k - delta_k^r)} = a_k + j b_k`` (the EMF phasor rotated by the
reference angle), the electrical power of node ``i`` is exactly a quadratic form:

.. math::

    P_{ei} = \\operatorname{Re} \\sum_j u_i \\bar u_j \\overline{Y_{ij}}
             e^{j(\\delta_i^r - \\delta_j^r)} = x^T Q_i x,
    \\qquad x = (a_1, b_1, \\dots, a_n, b_n),

where, without a fixed node, ``b_1`` is dropped (the first phasor is taken real: every quantity
depends on angle differences only).

A fixed node ``k`` (infinite bus: fixed EMF, fixed angle) has ``u_k = E_k t`` with a
homogenising coordinate ``t``, ``t^2 = 1``, placed first in ``x``. The feasible set
``{E_k in [E_kmin, E_kmax], |delta_ij - delta_ij^r| <= Theta for every pair}`` is contained in
the set described by the quadratic constraints ``x^T A_k x <= c_k``:

- ``|u_k|^2 <= E_kmax^2`` and ``-|u_k|^2 <= -E_kmin^2`` (free nodes), ``t^2 <= 1``, ``-t^2 <= -1``;
- for every pair of nodes (not both fixed), with ``w = u_i conj(u_j)
  = E_i E_j e^{j(delta_ij - delta_ij^r)}``:
  ``-Re w <= -cos(Theta) m`` (``m = E_imin E_jmin`` if ``cos Theta >= 0`` else
  ``E_imax E_jmax``), ``Re w <= E_imax E_jmax``, and ``+-Im w <= s E_imax E_jmax`` with
  ``s = sin Theta`` for ``Theta <= 90`` degrees and ``s = 1`` above (``|sin| <= 1``);
- when an EMF of the pair varies and ``Theta <= 90`` degrees, the angle cone
  ``+-cos(Theta) Im w <= sin(Theta) Re w`` (valid whatever the magnitudes; for
  ``Theta > 90`` degrees the cone is not convex and is left out).

With fixed EMFs the first two kinds are exact. Every ``(A_k, c_k)`` is float data; the
certificates of :mod:`toolkit.bounds.regional` are exact statements about these floats.

This module only builds matrices; it does not know how the network was reduced.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from toolkit.bounds.problem import BoundProblem

__all__ = ["QuadraticModel", "quadratic_model"]


@dataclass(frozen=True)
class QuadraticModel:
    """Real quadratic forms of one bound problem and one angle bound.

    Attributes
    ----------
    problem : BoundProblem
        The data.
    theta : float
        The angle bound ``Theta`` (rad).
    L : numpy.ndarray of complex, shape (n, N)
        ``u = L x``: the rotated phasors as a linear map of the real coordinates.
    A : numpy.ndarray, shape (m, N, N)
        Symmetric constraint matrices.
    c : numpy.ndarray, shape (m,)
        Right-hand sides (``x^T A_k x <= c_k``).
    labels : tuple of str
        What each constraint says.
    pad : numpy.ndarray of bool, shape (m,)
        Constraints whose matrices sum to the identity (the upper magnitude constraints and
        ``t^2 <= 1``): raising their multipliers by ``eta`` adds ``eta I`` to the certificate.
    homogenised : bool
        Whether ``x[0] = t`` is a homogenising coordinate (cases with a fixed node); otherwise
        the first free node's phasor is real (``x`` has ``2 n - 1`` entries).
    """

    problem: BoundProblem
    theta: float
    L: np.ndarray
    A: np.ndarray
    c: np.ndarray
    labels: tuple[str, ...]
    pad: np.ndarray
    homogenised: bool

    @property
    def size(self) -> int:
        """Dimension ``N`` of ``x``."""
        return self.L.shape[1]

    def power_form(self, i: int) -> np.ndarray:
        """``Q_i`` with ``P_ei = x^T Q_i x`` (symmetric, pu)."""
        p = self.problem
        W = np.conj(p.Y[i]) * np.exp(1j * (p.delta_ref[i] - p.delta_ref))
        # P_i = Re(conj(u)^T (w e_i^T) u), u = L x
        K = np.outer(W, np.eye(p.n)[i])
        H = self.L.conj().T @ K @ self.L
        return _sym(H.real)

    def to_state(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """EMFs (pu) and absolute angles (rad) of a coordinate vector (fixed nodes exact)."""
        p = self.problem
        x = np.asarray(x, dtype=float)
        if self.homogenised and x[0] < 0:
            x = -x
        if self.homogenised:
            x = x.copy()
            x[1:] /= x[0] if x[0] != 0 else 1.0
            x[0] = 1.0
        u = self.L @ x
        E = np.abs(u)
        delta = p.delta_ref + np.angle(u)
        E[p.fixed] = p.E_ref[p.fixed]
        delta[p.fixed] = p.delta_ref[p.fixed]
        return E, delta

    def to_coordinates(self, E: np.ndarray, delta: np.ndarray) -> np.ndarray:
        """The coordinate vector ``x`` of a state (EMFs in pu, absolute angles in rad)."""
        p = self.problem
        u = np.asarray(E) * np.exp(1j * (np.asarray(delta) - p.delta_ref))
        free = np.flatnonzero(~p.fixed)
        if not self.homogenised:
            u = u * np.exp(-1j * np.angle(u[free[0]]))  # the gauge: u of the first free node real
        x = np.linalg.lstsq(np.vstack([self.L.real, self.L.imag]),
                            np.concatenate([u.real, u.imag]), rcond=None)[0]
        return x


def _sym(a: np.ndarray) -> np.ndarray:
    return (a + a.T) / 2.0


def _coordinate_map(problem: BoundProblem, homogenised: bool) -> np.ndarray:
    """``L`` with ``u = L x``. Without a fixed node the first free node's phasor is taken real
    (``b = 0``): every quantity depends on angle differences only, so this loses nothing and
    removes the rotational symmetry that would make the relaxation's optimum non-unique."""
    free = np.flatnonzero(~problem.fixed)
    columns: list[np.ndarray] = []
    if homogenised:
        col = np.zeros(problem.n, dtype=complex)
        col[problem.fixed] = problem.E_ref[problem.fixed]
        columns.append(col)
    for pos, k in enumerate(free):
        col = np.zeros(problem.n, dtype=complex)
        col[k] = 1.0
        columns.append(col)
        if homogenised or pos > 0:
            col = np.zeros(problem.n, dtype=complex)
            col[k] = 1.0j
            columns.append(col)
    return np.array(columns).T


def quadratic_model(problem: BoundProblem, theta: float) -> QuadraticModel:
    """Build the constraint matrices of the regional bound for an angle bound ``theta`` (rad).

    Parameters
    ----------
    problem : BoundProblem
        Network, EMF box and reference state.
    theta : float
        ``Theta`` in rad, ``0 < Theta < pi``.
    """
    n = problem.n
    free = np.flatnonzero(~problem.fixed)
    homogenised = bool(problem.fixed.any())
    L = _coordinate_map(problem, homogenised)
    N = L.shape[1]
    for k in np.flatnonzero(problem.fixed):
        L[k, 0] = problem.E_ref[k]

    A: list[np.ndarray] = []
    c: list[float] = []
    labels: list[str] = []
    pad: list[bool] = []

    def add(matrix: np.ndarray, rhs: float, label: str, is_pad: bool = False) -> None:
        A.append(_sym(matrix))
        c.append(float(rhs))
        labels.append(label)
        pad.append(is_pad)

    if homogenised:
        T = np.zeros((N, N))
        T[0, 0] = 1.0
        add(T, 1.0, "t^2 <= 1", True)
        add(-T, -1.0, "-t^2 <= -1")
    for k in free:
        mag = (L[k].conj()[:, None] * L[k][None, :]).real  # |u_k|^2
        bus = problem.buses[k]
        add(mag, problem.E_max[k] ** 2, f"E[{bus}]^2 <= E_max^2", True)
        add(-mag, -problem.E_min[k] ** 2, f"-E[{bus}]^2 <= -E_min^2")
    cos_t, sin_t = math.cos(theta), (math.sin(theta) if theta <= math.pi / 2 else 1.0)
    cone = theta <= math.pi / 2
    for i in range(n):
        for j in range(i + 1, n):
            if problem.fixed[i] and problem.fixed[j]:
                continue
            # w = u_i conj(u_j) = conj(u)^T (e_j e_i^T) u ... as x^T R x (real) and x^T I x (imag)
            outer = np.outer(L[j].conj(), L[i])
            re, im = outer.real, outer.imag
            lo = problem.E_min[i] * problem.E_min[j] if cos_t >= 0 else (
                problem.E_max[i] * problem.E_max[j])
            hi = problem.E_max[i] * problem.E_max[j]
            pair = f"({problem.buses[i]},{problem.buses[j]})"
            add(-re, -cos_t * lo, f"-Re w{pair} <= -cos(Theta) E E")
            add(re, hi, f"Re w{pair} <= E_max E_max")
            add(im, sin_t * hi, f"Im w{pair} <= sin(Theta) E_max E_max")
            add(-im, sin_t * hi, f"-Im w{pair} <= sin(Theta) E_max E_max")
            varies = problem.E_max[i] > problem.E_min[i] or problem.E_max[j] > problem.E_min[j]
            if cone and varies:
                # the angle cone |arg w| <= Theta (convex for Theta <= 90 degrees), magnitude-free
                add(math.cos(theta) * im - math.sin(theta) * re, 0.0,
                    f"cos(Theta) Im w{pair} <= sin(Theta) Re w")
                add(-math.cos(theta) * im - math.sin(theta) * re, 0.0,
                    f"-cos(Theta) Im w{pair} <= sin(Theta) Re w")
    return QuadraticModel(problem, float(theta), L, np.array(A), np.array(c), tuple(labels),
                          np.array(pad), homogenised)
