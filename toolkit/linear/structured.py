"""The classical closed loop's state matrix in its analytic, network-coupled form (large N).

For the classical machine model every state belongs to one machine and the machines interact only
through the electrical powers, whose angle derivative is the dense synchronising-power matrix
``K = dP_e/d delta`` of the reduced network (:func:`toolkit.network.electrical_power.
power_angle_jacobian`). The state matrix is therefore

``A = S + P C Q^T``,

with ``S`` block diagonal (one ``L x L`` block per machine: its swing equation and controller),
``C = -M^{-1} K`` (N x N, dense) entering each machine's speed equation from every machine's angle,
``P`` and ``Q`` the selectors of the speed and angle states. Nothing of size ``(L N)^2`` is
formed: a product ``A x`` costs O(N^2), and a shift-invert solve ``(A - sigma I)^{-1} x`` costs
one O(N^3 / 3) LU factorisation of the N x N matrix ``I + Lambda(sigma) C`` per shift (Woodbury
identity, ``Lambda = Q^T (S - sigma I)^{-1} P`` diagonal) and O(N^2) per solve. This is what
:mod:`toolkit.modal.sparse` iterates on.

States, in the order of :func:`toolkit.linear.linearise` (whose dense Jacobian this reproduces to
rounding; a test checks it): ``delta_<bus>`` (rad) and ``omega_<bus>`` (rad/s) of every dynamic
machine, then ``dp_hat_<bus>`` (pu) for the ``linear`` and ``adaptive`` controls (C_hat frozen,
as in :func:`toolkit.linear.linearise`).

Per machine, with ``x1 = -d delta``, ``x2 = -omega``, ``s = x1 + tau x2`` and the mechanical power
``P_m = P_m^d + k1 x1 + k2 x2 + gamma s + dP_hat`` (``gamma = C_hat / eta`` for ``adaptive``, 0 for
``linear``): ``d delta/dt = omega``, ``M d omega/dt = P_m - P_e - D omega``, ``d dP_hat/dt = s``;
the ``stabiliser`` adds ``-K_stab omega`` to P_m and ``none`` keeps P_m constant.

Examples
--------
>>> from toolkit.cases import load_case
>>> from toolkit.network import operating_point
>>> system = structured_state_matrix(operating_point(load_case("smib")))
>>> system.n_states, system.blocks.shape
(2, (1, 2, 2))
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from toolkit.errors import InputError
from toolkit.linear.controls import CONTROLS
from toolkit.network.electrical_power import electrical_power, power_angle_jacobian
from toolkit.network.operating_point import OperatingPoint

__all__ = ["ShiftFactor", "ShiftInvert", "StructuredStateMatrix", "structured_state_matrix"]

#: largest |dx/dt| accepted at the point of linearisation (as :mod:`toolkit.linear.linearise`)
EQUILIBRIUM_TOL = 1e-7


def _real_times(matrix: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``matrix @ x`` for a real matrix and a real or complex x, without a complex copy of the
    matrix (numpy would cast it: an N^2 allocation per product)."""
    if np.iscomplexobj(x):
        return matrix @ x.real + 1j * (matrix @ x.imag)
    return matrix @ x


@dataclass(frozen=True)
class StructuredStateMatrix:
    """``A = S + P C Q^T``: per-machine blocks plus one dense coupling (module docstring).

    Attributes
    ----------
    blocks : numpy.ndarray
        ``S``: the local state matrix of each machine, 1/s (N x L x L).
    coupling : numpy.ndarray
        ``C``: derivative of machine i's local state ``row`` with respect to machine j's local
        state ``column``, 1/s (N x N, dense).
    row, column : int
        Local indices where the coupling enters (speed) and which state it reads (angle).
    state_names : tuple of str
        Names of the L N states (local state k of machine i at index ``k N + i``).
    state_machine : tuple of int
        Bus of the machine of each state.
    control : str
        The control linearised.
    residual : float
        max |dx/dt| at the point of linearisation, 1/s-scaled units of each state.
    """

    blocks: np.ndarray
    coupling: np.ndarray
    row: int
    column: int
    state_names: tuple[str, ...]
    state_machine: tuple[int, ...]
    control: str
    residual: float

    @property
    def n_machines(self) -> int:
        """N, the number of dynamic machines."""
        return self.blocks.shape[0]

    @property
    def n_local(self) -> int:
        """L, the number of states per machine."""
        return self.blocks.shape[1]

    @property
    def n_states(self) -> int:
        """L N."""
        return self.n_machines * self.n_local

    @property
    def mechanical(self) -> np.ndarray:
        """Which states are rotor angles or speeds (bool, L N)."""
        return np.array([name.startswith(("delta_", "omega_")) for name in self.state_names])

    def transpose(self) -> StructuredStateMatrix:
        """``A^T`` in the same form (blocks transposed, ``C^T``, row and column swapped)."""
        return StructuredStateMatrix(
            blocks=np.ascontiguousarray(np.swapaxes(self.blocks, 1, 2)),
            coupling=np.ascontiguousarray(self.coupling.T), row=self.column, column=self.row,
            state_names=self.state_names, state_machine=self.state_machine,
            control=self.control, residual=self.residual,
        )

    def matvec(self, x: np.ndarray) -> np.ndarray:
        """``A x`` for one vector or the columns of a (L N x m) array, O(L^2 N + N^2) each."""
        x = np.asarray(x)
        single = x.ndim == 1
        X = x.reshape(self.n_local, self.n_machines, -1)
        out = np.einsum("ikl,lim->kim", self.blocks, X)
        out[self.row] += _real_times(self.coupling, X[self.column])
        out = out.reshape(self.n_states, -1)
        return out[:, 0] if single else out

    def dense(self) -> np.ndarray:
        """The full L N x L N state matrix, 1/s (for small N and tests: O(L^2 N^2) memory)."""
        n, L = self.n_machines, self.n_local
        A = np.zeros((L, n, L, n))
        index = np.arange(n)
        for k in range(L):
            for j in range(L):
                A[k, index, j, index] = self.blocks[:, k, j]
        A[self.row, :, self.column, :] += self.coupling
        return A.reshape(L * n, L * n)

    def norm_1(self) -> float:
        """``||A||_1`` (largest column sum of |A|), 1/s; O(N^2)."""
        local = np.abs(self.blocks).sum(axis=1)  # N x L: column sums within each block
        local[:, self.column] += np.abs(self.coupling).sum(axis=0)
        return float(local.max())

    def shift_invert(self, sigma: complex) -> ShiftInvert:
        """The solver of ``(A - sigma I) y = b`` at one shift (one O(N^3 / 3) factorisation)."""
        return ShiftInvert(self, complex(sigma))

    def factor(self, sigma: complex) -> ShiftFactor:
        """Solves with ``A - sigma I`` and its transpose from one LU of an N x N matrix."""
        return ShiftFactor(self, complex(sigma))


def _woodbury(system: StructuredStateMatrix, sigma: complex) -> tuple[np.ndarray, np.ndarray]:
    """``(S_s^{-1}, W)``: the blocks' inverses and ``W = I + Lambda C`` of the Woodbury identity.

    O(L^3 N) for the blocks, O(N^2) for ``W``.
    """
    L = system.n_local
    local_inverse = np.linalg.inv(system.blocks - sigma * np.eye(L)[None, :, :])
    lam = local_inverse[:, system.column, system.row]
    W = lam[:, None] * system.coupling
    W[np.diag_indices_from(W)] += 1.0
    return local_inverse, W


class ShiftInvert:
    """``y = (A - sigma I)^{-1} b`` through the Woodbury identity (module docstring).

    ``(S_s + P C Q^T)^{-1} = S_s^{-1} - S_s^{-1} P C W^{-1} Q^T S_s^{-1}`` with ``S_s = S - sigma
    I`` (block diagonal) and ``W = I + Lambda C``, ``Lambda = Q^T S_s^{-1} P`` diagonal. The
    N x N product ``C W^{-1}`` is formed once, O(N^3) (one LU and one inverse); each
    :meth:`solve` is then one complex matrix-vector product, O(N^2 + L^2 N).

    Parameters
    ----------
    system : StructuredStateMatrix
        The state matrix.
    sigma : complex
        The shift, 1/s (not an eigenvalue of any machine's block ``S_i``).
    """

    def __init__(self, system: StructuredStateMatrix, sigma: complex) -> None:
        import scipy.linalg

        self.system, self.sigma = system, sigma
        self.local_inverse, W = _woodbury(system, sigma)
        self.gain = system.coupling @ scipy.linalg.inv(W, check_finite=False)

    def _local_solve(self, X: np.ndarray) -> np.ndarray:
        return np.einsum("ikl,lim->kim", self.local_inverse, X)

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``(A - sigma I)^{-1} b`` for a vector or the columns of an array (complex)."""
        system = self.system
        b = np.asarray(b)
        single = b.ndim == 1
        Y = self._local_solve(b.reshape(system.n_local, system.n_machines, -1).astype(complex))
        # S_s^{-1} P t: only local column ``row`` of each block's inverse
        t = self.gain @ Y[system.column]
        Y -= self.local_inverse[:, :, system.row].T[:, :, None] * t[None, :, :]
        out = Y.reshape(system.n_states, -1)
        return out[:, 0] if single else out


class ShiftFactor:
    """``(A - sigma I)^{-1} b`` and ``(A - sigma I)^{-T} b`` from one LU of ``W = I + Lambda C``.

    The Woodbury identity of :class:`ShiftInvert`, with ``W`` factorised (one O(N^3 / 3) LU, a
    third of the cost of forming ``C W^{-1}``) instead of inverted. The transpose uses the same
    factors: ``A^T - sigma I = S_s^T + Q C^T P^T`` and the push-through identity
    ``C^T (I + Lambda C^T)^{-1} = W^{-T} C^T`` give
    ``(A - sigma I)^{-T} = S_s^{-T} - S_s^{-T} Q W^{-T} C^T P^T S_s^{-T}``. Each solve costs
    O(N^2 + L^2 N). Used for inverse iteration (:mod:`toolkit.modal.sparse`), where ``sigma`` is
    next to an eigenvalue and ``W`` nearly singular by design.

    Parameters
    ----------
    system : StructuredStateMatrix
        The state matrix.
    sigma : complex
        The shift, 1/s (not an eigenvalue of any machine's block ``S_i``).
    """

    def __init__(self, system: StructuredStateMatrix, sigma: complex) -> None:
        import scipy.linalg

        self.system, self.sigma = system, sigma
        self.local_inverse, W = _woodbury(system, sigma)
        self.lu = scipy.linalg.lu_factor(W, check_finite=False)

    def solve(self, b: np.ndarray, transpose: bool = False) -> np.ndarray:
        """``(A - sigma I)^{-1} b`` (``^{-T}`` with ``transpose``) for a vector (complex)."""
        import scipy.linalg

        system = self.system
        L, n = system.n_local, system.n_machines
        inverse = np.swapaxes(self.local_inverse, 1, 2) if transpose else self.local_inverse
        read, write = (system.row, system.column) if transpose else (system.column, system.row)
        Y = np.einsum("ikl,li->ki", inverse, np.asarray(b, dtype=complex).reshape(L, n))
        if transpose:
            g = scipy.linalg.lu_solve(self.lu, _real_times(system.coupling.T, Y[read]), trans=1,
                                      check_finite=False)
        else:
            g = _real_times(system.coupling,
                            scipy.linalg.lu_solve(self.lu, Y[read], check_finite=False))
        Y -= inverse[:, :, write].T * g[None, :]
        return Y.reshape(L * n)


def _gamma(control: str, values: dict, c_hat: float | np.ndarray | None, eta: float | None,
           n: int) -> np.ndarray:
    if control != "adaptive":
        return np.zeros(n)
    chat = np.broadcast_to(np.asarray(values["c_max"] if c_hat is None else c_hat,
                                      dtype=float), (n,)).copy()
    if not (np.all(np.isfinite(chat)) and np.all(chat >= 0)):
        raise InputError(f"the frozen adaptive gain C_hat must be a finite number >= 0 pu "
                         f"(got {c_hat})")
    level = float(np.max(values["epsilon"])) if eta is None else float(eta)
    if not (math.isfinite(level) and level > 0):
        raise InputError(f"the smoothing level eta must be a finite number > 0 rad "
                         f"(got {level})")
    return chat / level


def structured_state_matrix(
    op: OperatingPoint,
    control: str = "none",
    c_hat: float | np.ndarray | None = None,
    eta: float | None = None,
    **parameters: float | np.ndarray,
) -> StructuredStateMatrix:
    """The classical closed loop's state matrix at the intact operating point, analytically.

    The same linearisation as ``toolkit.linear.linearise(op, control, model="classical")`` (same
    states, same frozen C_hat and smoothing level), built in O(N^2) time and memory without the
    casadi model.

    Parameters
    ----------
    op : OperatingPoint
        The operating point (an equilibrium: x1 = x2 = 0).
    control : str
        ``none``, ``linear``, ``adaptive`` or ``stabiliser``.
    c_hat : float or array, optional
        Frozen C_hat (pu) for ``adaptive``; the controller's ``c_max`` by default.
    eta : float, optional
        Smoothing level (rad) for ``adaptive``; the controller's ``epsilon`` by default.
    **parameters
        Controller parameters (k1 in pu/rad, k2 in pu s/rad, epsilon, c_max, k_stab, ...).

    Returns
    -------
    StructuredStateMatrix

    Raises
    ------
    InputError
        For an unknown control or parameter, or a point that is not an equilibrium.
    """
    from toolkit.model.parameters import controller_values

    if control not in CONTROLS:
        raise InputError(f"unknown control {control!r} (known: {', '.join(CONTROLS)})")
    case = op.case
    dyn = case.dynamic
    n = int(dyn.sum())
    values = controller_values(n, **parameters)
    Y = op.reduced.Y
    pe = electrical_power(Y.real, Y.imag, op.E, op.delta0)[dyn]
    residual = float(np.max(np.abs(op.Pm0[dyn] - pe) / case.M[dyn]))
    if residual > EQUILIBRIUM_TOL:
        raise InputError(f"the operating point is not an equilibrium of the classical model "
                         f"(max |dx/dt| = {residual:.2e})")
    K = power_angle_jacobian(Y.real, Y.imag, op.E, op.delta0)[np.ix_(dyn, dyn)]
    M, D = case.M[dyn], case.D[dyn]
    buses = tuple(b for b, d in zip(case.buses, dyn, strict=True) if d)
    if control in ("none", "stabiliser"):
        damping = D.copy()
        if control == "stabiliser":
            scale = np.array([m.mva_base / case.base_mva for m in case.machines])[dyn]
            damping += values["k_stab"] * scale / (2 * np.pi * case.f_hz)
        blocks = np.zeros((n, 2, 2))
        blocks[:, 0, 1] = 1.0
        blocks[:, 1, 1] = -damping / M
        names = ("delta", "omega")
    else:
        tau = case.M_over_D()[dyn]
        gamma = _gamma(control, values, c_hat, eta, n)
        k1, k2 = values["k1"], values["k2"]
        blocks = np.zeros((n, 3, 3))
        blocks[:, 0, 1] = 1.0
        blocks[:, 1, 0] = -(k1 + gamma) / M
        blocks[:, 1, 1] = -(k2 + gamma * tau + D) / M
        blocks[:, 1, 2] = 1.0 / M
        blocks[:, 2, 0] = -1.0
        blocks[:, 2, 1] = -tau
        names = ("delta", "omega", "dp_hat")
    return StructuredStateMatrix(
        blocks=blocks,
        coupling=-K / M[:, None],
        row=1,
        column=0,
        state_names=tuple(f"{name}_{b}" for name in names for b in buses),
        state_machine=tuple(b for _ in names for b in buses),
        control=control,
        residual=residual,
    )
