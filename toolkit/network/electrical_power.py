"""Electrical power of the machines on a reduced network (eqn 2 of the paper).

``P_ei = E_i^2 G_ii + E_i sum_{j != i} E_j (G_ij cos(delta_ij) + B_ij sin(delta_ij))`` with
``delta_ij = delta_i - delta_j``, E in pu, delta in rad, G and B in pu of the system base.

Examples
--------
>>> import numpy as np
>>> G = np.zeros((2, 2)); B = np.array([[-2.0, 2.0], [2.0, -2.0]])
>>> electrical_power(G, B, np.array([1.0, 1.0]), np.array([np.pi / 6, 0.0])).round(6)
array([ 1., -1.])
"""

from __future__ import annotations

import numpy as np


def electrical_power(
    G: np.ndarray, B: np.ndarray, E: np.ndarray, delta: np.ndarray
) -> np.ndarray:
    """Electrical output power P_e of every node of a reduced network, pu.

    Parameters
    ----------
    G, B : numpy.ndarray
        Conductance and susceptance matrices of the reduced network, pu (n x n).
    E : numpy.ndarray
        EMF magnitudes, pu (n).
    delta : numpy.ndarray
        Rotor angles, rad (n).
    """
    phasor = np.asarray(E) * np.exp(1j * np.asarray(delta, dtype=float))
    current = (np.asarray(G) + 1j * np.asarray(B)) @ phasor
    return np.real(phasor * np.conj(current))
