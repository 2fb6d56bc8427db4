"""The exact supremum of the interconnection term ``|f_i| = |P_ei^r - P_ei|``.

The electrical power of machine ``i`` (eqn 2, Kron-reduced network, row ``i`` of ``G`` and ``B``)
is

.. math::

    P_{ei} = E_i^2 G_{ii} + \\sum_{j \\ne i} E_i E_j |Y_{ij}| \\cos(\\delta_{ij} - \\varphi_{ij}),
    \\qquad |Y_{ij}| = \\sqrt{G_{ij}^2 + B_{ij}^2},\\
    \\varphi_{ij} = \\operatorname{atan2}(B_{ij}, G_{ij}).

Over all rotor angles and EMF magnitudes ``E_j`` in ``[E_min_j, E_max_j]`` its range is the
interval ``[P_min, P_max]`` with (``S = sum_{j != i} E_max_j |Y_ij|``)

.. math::

    P_{\\max} = \\max_{e \\in [E_{i,\\min}, E_{i,\\max}]} (G_{ii} e^2 + S e),\\qquad
    P_{\\min} = \\min_{e \\in [E_{i,\\min}, E_{i,\\max}]} (G_{ii} e^2 - S e),

each a one-dimensional quadratic whose extremum may be interior (at ``e = S / (2 G_ii)`` for the
minimum when ``G_ii > 0``). The supremum of ``|P_ref - P_ei|`` is then
``max(|P_ref - P_min|, |P_ref - P_max|)``, attained at the returned maximiser. The proof of these
statements is ``proofs/interconnection_bound.py``.

Units: EMFs in pu, powers in pu, admittances in pu, angles in rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolkit.errors import InputError

__all__ = [
    "ExactBound",
    "electrical_power",
    "quadratic_extremum",
    "power_range",
    "exact_interconnection_bound",
    "paper_bound",
]


@dataclass(frozen=True)
class ExactBound:
    """Supremum of ``|P_ref - P_ei|`` and a maximiser.

    Attributes
    ----------
    supremum : float
        ``sup |P_ref - P_ei|`` over the admissible EMFs and all angles (pu).
    E : numpy.ndarray
        Maximising EMF magnitudes (pu), one per machine.
    delta : numpy.ndarray
        Maximising rotor angles (rad), with ``delta[i] = 0``.
    P_ref : float
        The reference power ``P_ei^r`` (pu).
    P_min, P_max : float
        The range of ``P_ei`` (pu).
    side : str
        ``"min"`` when the maximiser drives ``P_ei`` to ``P_min``, ``"max"`` otherwise.
    """

    supremum: float
    E: NDArray[np.float64]
    delta: NDArray[np.float64]
    P_ref: float
    P_min: float
    P_max: float
    side: str


def electrical_power(i: int, E: ArrayLike, delta: ArrayLike, G_row: ArrayLike,
                     B_row: ArrayLike) -> float:
    """``P_ei`` of eqn 2 (pu) for EMFs ``E`` (pu) and angles ``delta`` (rad).

    Examples
    --------
    >>> round(electrical_power(0, [1.0, 1.0], [0.0, 0.0], [0.5, -0.2], [0.0, 1.0]), 6)
    0.3
    """
    from toolkit.network.electrical_power import electrical_power_of

    return electrical_power_of(i, G_row, B_row, E, delta)


def quadratic_extremum(a: float, b: float, lo: float, hi: float,
                       maximise: bool) -> tuple[float, float]:
    """Extremum of ``a e^2 + b e`` over ``e`` in ``[lo, hi]``: ``(value, argument)``.

    The candidates are the end points and, when it lies inside, the vertex ``-b / (2 a)``.
    The arithmetic is the inputs' own: exact for ``Fraction`` inputs (the certificates use it
    so), floating point for floats.
    """
    candidates = [lo, hi]
    if a != 0:
        v = -b / (2 * a)
        if lo < v < hi:
            candidates.append(v)
    values = [a * e * e + b * e for e in candidates]
    k = max(range(len(values)), key=values.__getitem__) if maximise else \
        min(range(len(values)), key=values.__getitem__)
    return values[k], candidates[k]


def _check(i: int, G_row: ArrayLike, B_row: ArrayLike, E_min: ArrayLike,
           E_max: ArrayLike) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    G_row, B_row = np.asarray(G_row, float), np.asarray(B_row, float)
    E_min, E_max = np.asarray(E_min, float), np.asarray(E_max, float)
    n = G_row.shape[0]
    if G_row.ndim != 1 or any(a.shape != (n,) for a in (B_row, E_min, E_max)):
        raise InputError("G_row, B_row, E_min and E_max must be vectors of the same length.")
    if not 0 <= i < n:
        raise InputError(f"machine index {i} is outside 0..{n - 1}.")
    if np.any(E_min < 0) or np.any(E_min > E_max):
        raise InputError("EMF intervals must satisfy 0 <= E_min <= E_max.")
    if not (np.all(np.isfinite(G_row)) and np.all(np.isfinite(B_row))):
        raise InputError("G_row and B_row must be finite.")
    return G_row, B_row, E_min, E_max


def power_range(i: int, G_row: ArrayLike, B_row: ArrayLike, E_min: ArrayLike,
                E_max: ArrayLike) -> tuple[tuple[float, NDArray, NDArray],
                                           tuple[float, NDArray, NDArray]]:
    """Range of ``P_ei`` over the EMF box and all angles, with the extremisers.

    Returns
    -------
    ((P_min, E_argmin, delta_argmin), (P_max, E_argmax, delta_argmax))
        Powers in pu, EMFs in pu, angles in rad (``delta[i] = 0``).
    """
    G_row, B_row, E_min, E_max = _check(i, G_row, B_row, E_min, E_max)
    others = np.arange(G_row.shape[0]) != i
    y = np.hypot(G_row, B_row)
    phi = np.arctan2(B_row, G_row)
    S = float(np.sum((E_max * y)[others]))
    out = []
    for sign, maximise in ((-1.0, False), (1.0, True)):
        value, e_i = quadratic_extremum(float(G_row[i]), sign * S, float(E_min[i]),
                                        float(E_max[i]), maximise)
        E = E_max.copy()
        E[i] = e_i
        # cos(delta_ij - phi_ij) = sign: delta_ij = phi_ij (+ pi), delta_j = delta_i - delta_ij
        delta = -(phi + (0.0 if sign > 0 else math.pi))
        delta[i] = 0.0
        delta = np.where(others & (y == 0), 0.0, delta)
        delta[i] = 0.0
        out.append((value, E, delta))
    return out[0], out[1]


def exact_interconnection_bound(i: int, G_row: ArrayLike, B_row: ArrayLike, E_min: ArrayLike,
                                E_max: ArrayLike, P_ref: float | None = None,
                                E_ref: ArrayLike | None = None,
                                delta_ref: ArrayLike | None = None) -> ExactBound:
    """``sup |P_ei^r - P_ei|`` over EMFs in the box and all angles, with a maximiser.

    Parameters
    ----------
    i : int
        Machine index (0-based) in the reduced network.
    G_row, B_row : array_like
        Row ``i`` of the reduced conductance and susceptance matrices (pu).
    E_min, E_max : array_like
        EMF magnitude intervals of every machine (pu), ``0 <= E_min <= E_max``.
    P_ref : float, optional
        The reference electrical power ``P_ei^r`` (pu). If omitted it is computed from
        ``E_ref`` and ``delta_ref`` (the fixed reference EMFs (pu) and angles (rad)).

    Returns
    -------
    ExactBound

    Examples
    --------
    >>> b = exact_interconnection_bound(0, [0.5, -0.2], [0.0, 1.0], [0.9, 0.9], [1.1, 1.1],
    ...                                 P_ref=0.3)
    >>> round(b.supremum, 4)
    1.539
    """
    (p_min, e_lo, d_lo), (p_max, e_hi, d_hi) = power_range(i, G_row, B_row, E_min, E_max)
    if P_ref is None:
        if E_ref is None or delta_ref is None:
            raise InputError("give P_ref, or both E_ref and delta_ref.")
        P_ref = electrical_power(i, E_ref, delta_ref, G_row, B_row)
    P_ref = float(P_ref)
    below, above = abs(P_ref - p_min), abs(P_ref - p_max)
    if below >= above:
        return ExactBound(below, e_lo, d_lo, P_ref, p_min, p_max, "min")
    return ExactBound(above, e_hi, d_hi, P_ref, p_min, p_max, "max")


def paper_bound(i: int, G_row: ArrayLike, B_row: ArrayLike, E_min: ArrayLike,
                E_max: ArrayLike) -> float:
    """The paper's ``C_i`` (below eqn 12), in pu.

    ``C_i = (E_imax^2 - E_imin^2) G_ii + s_i max_j 2 E_imax E_jmax (|G_ij| + |B_ij|)`` with
    ``s_i`` the number of machines ``j != i`` with a nonzero mutual admittance.
    """
    G_row, B_row, E_min, E_max = _check(i, G_row, B_row, E_min, E_max)
    others = [j for j in range(G_row.shape[0]) if j != i and (G_row[j] != 0 or B_row[j] != 0)]
    worst = max((2 * E_max[i] * E_max[j] * (abs(G_row[j]) + abs(B_row[j])) for j in others),
                default=0.0)
    return float((E_max[i] ** 2 - E_min[i] ** 2) * G_row[i] + len(others) * worst)
