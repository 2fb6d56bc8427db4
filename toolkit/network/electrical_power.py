"""Electrical power of the machines on a reduced network (eqn 2 of the paper), and its derivative.

``P_ei = E_i^2 G_ii + E_i sum_{j != i} E_j (G_ij cos(delta_ij) + B_ij sin(delta_ij))`` with
``delta_ij = delta_i - delta_j``, E in pu, delta in rad, G and B in pu of the system base. In phasor
form, with ``V = E e^{j delta}`` and ``I = Y V`` (``Y = G + jB``): ``P_e = Re(V conj(I))``.

This is the one numpy implementation of the formula: bounds, certificates, reports, metrics and
the linearisation call it (the trusted verifier keeps its own exact formulas, the casadi model its
symbolic ones).

Complexity: :func:`electrical_power` and :func:`power_angle_jacobian` are O(n^2) time (one dense
matrix-vector product, resp. one dense n x n array), :func:`electrical_power_of` O(n).

Examples
--------
>>> import numpy as np
>>> G = np.zeros((2, 2)); B = np.array([[-2.0, 2.0], [2.0, -2.0]])
>>> electrical_power(G, B, np.array([1.0, 1.0]), np.array([np.pi / 6, 0.0])).round(6)
array([ 1., -1.])
>>> power_angle_jacobian(G, B, np.array([1.0, 1.0]), np.array([0.0, 0.0])).round(6)
array([[ 2., -2.],
       [-2.,  2.]])
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["electrical_power", "electrical_power_of", "power_angle_jacobian"]


def _phasors(E: ArrayLike, delta: ArrayLike) -> np.ndarray:
    return np.asarray(E, dtype=float) * np.exp(1j * np.asarray(delta, dtype=float))


def electrical_power(
    G: np.ndarray, B: np.ndarray, E: np.ndarray, delta: np.ndarray
) -> np.ndarray:
    """Electrical output power P_e of every node of a reduced network, pu.

    Parameters
    ----------
    G, B : numpy.ndarray
        Conductance and susceptance matrices of the reduced network, pu (n x n); ``B`` may be a
        scalar 0 for a purely resistive network.
    E : numpy.ndarray
        EMF magnitudes, pu (n).
    delta : numpy.ndarray
        Rotor angles, rad (n).

    Returns
    -------
    numpy.ndarray
        P_e, pu (n). O(n^2).
    """
    phasor = _phasors(E, delta)
    current = (np.asarray(G) + 1j * np.asarray(B)) @ phasor
    return np.real(phasor * np.conj(current))


def electrical_power_of(
    i: int, G_row: ArrayLike, B_row: ArrayLike, E: ArrayLike, delta: ArrayLike
) -> float:
    """P_e of node ``i`` alone from its row of the reduced network, pu (O(n)).

    Parameters
    ----------
    i : int
        Index of the node.
    G_row, B_row : array_like
        Row ``i`` of G and B, pu (n).
    E, delta : array_like
        EMF magnitudes (pu) and angles (rad) of every node (n).
    """
    phasor = _phasors(E, delta)
    current = (np.asarray(G_row, dtype=float) + 1j * np.asarray(B_row, dtype=float)) @ phasor
    return float(np.real(phasor[i] * np.conj(current)))


def power_angle_jacobian(
    G: np.ndarray, B: np.ndarray, E: np.ndarray, delta: np.ndarray
) -> np.ndarray:
    """The synchronising-power matrix ``K_ij = d P_ei / d delta_j``, pu/rad (n x n, dense).

    ``K_ij = E_i E_j (G_ij sin(delta_ij) - B_ij cos(delta_ij))`` for ``j != i`` and ``K_ii =
    -sum_{j != i} K_ij`` (P_e depends on angle differences only, so the rows sum to zero). O(n^2)
    time and memory.

    Parameters
    ----------
    G, B : numpy.ndarray
        Conductance and susceptance matrices of the reduced network, pu (n x n).
    E, delta : numpy.ndarray
        EMF magnitudes (pu) and angles (rad), n each.
    """
    phasor = _phasors(E, delta)
    # d V_j / d delta_j = j V_j: dP_i/d delta_j = Re(V_i conj(Y_ij j V_j)) for j != i
    K = np.real(phasor[:, None] * np.conj((np.asarray(G) + 1j * np.asarray(B)) * (1j * phasor)))
    np.fill_diagonal(K, 0.0)
    np.fill_diagonal(K, -K.sum(axis=1))
    return K
