"""The data of a bound problem, independent of how the network was obtained.

A :class:`BoundProblem` is a reduced admittance matrix, the EMF intervals, the reference state
and which nodes are fixed (infinite buses: fixed EMF and fixed angle). Everything in
:mod:`toolkit.bounds` works on this data only; :func:`bound_problem` builds it from an operating
point (intact network or a scenario's post-fault network), but any other reduction would do.

Units: admittances in pu of the system base, EMFs in pu, angles in rad, powers in pu.

Examples
--------
>>> from toolkit.cases import load_case
>>> from toolkit.network import operating_point
>>> p = bound_problem(operating_point(load_case("wscc9")), emf_band=0.1)
>>> bool(abs(p.E_max[0] / p.E_ref[0] - 1.1) < 1e-12)
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from toolkit.errors import InputError
from toolkit.network.electrical_power import electrical_power

__all__ = ["BoundProblem", "bound_problem", "check_emf_band", "check_theta"]


@dataclass(frozen=True)
class BoundProblem:
    """Reduced network, EMF box and reference state of an interconnection-bound problem.

    Attributes
    ----------
    Y : numpy.ndarray of complex
        Reduced admittance matrix, nodes in case order (pu, system base).
    buses : tuple of int
        Case bus number of every node.
    E_min, E_max : numpy.ndarray
        EMF magnitude interval of every node (pu); equal for fixed EMFs.
    E_ref : numpy.ndarray
        Reference EMF magnitudes ``E^r`` (pu): the nominal EMFs of the operating point.
    delta_ref : numpy.ndarray
        Reference rotor angles ``delta^r`` (rad): the operating point's ``delta_0``.
    fixed : numpy.ndarray of bool
        Nodes with fixed EMF and fixed angle (infinite buses). They have no controller.
    label : str
        What network this is (for reports).
    """

    Y: np.ndarray
    buses: tuple[int, ...]
    E_min: np.ndarray
    E_max: np.ndarray
    E_ref: np.ndarray
    delta_ref: np.ndarray
    fixed: np.ndarray
    label: str = ""

    def __post_init__(self) -> None:
        n = len(self.buses)
        if self.Y.shape != (n, n):
            raise InputError("the admittance matrix must be square with one row per node.")
        for name in ("E_min", "E_max", "E_ref", "delta_ref", "fixed"):
            if np.shape(getattr(self, name)) != (n,):
                raise InputError(f"{name} must have one entry per node.")
        if not (np.all(np.isfinite(self.E_min)) and np.all(np.isfinite(self.E_max))):
            raise InputError("EMF intervals must be finite.")
        if np.any(self.E_min <= 0) or np.any(self.E_min > self.E_max):
            raise InputError("every EMF interval must satisfy 0 < E_min <= E_max.")

    @property
    def n(self) -> int:
        """Number of nodes."""
        return len(self.buses)

    @property
    def G(self) -> np.ndarray:
        """Conductances (pu)."""
        return self.Y.real

    @property
    def B(self) -> np.ndarray:
        """Susceptances (pu)."""
        return self.Y.imag

    @property
    def controlled(self) -> np.ndarray:
        """Indices of the nodes with a controller (every node that is not fixed)."""
        return np.flatnonzero(~self.fixed)

    def electrical_power(self, E: np.ndarray, delta: np.ndarray) -> np.ndarray:
        """``P_e`` of every node (pu) through the network equations (eqn 2)."""
        return electrical_power(self.G, self.B, E, delta)

    @property
    def P_ref(self) -> np.ndarray:
        """``P_ei^r``: the electrical powers at the reference state on this network (pu)."""
        return self.electrical_power(self.E_ref, self.delta_ref)

    def coupled(self, i: int) -> np.ndarray:
        """Indices ``j != i`` with a nonzero mutual admittance ``Y_ij`` (``s_i`` is their count)."""
        row = self.Y[i]
        return np.array([j for j in range(self.n) if j != i and row[j] != 0], dtype=int)


def check_emf_band(emf_band: float | None) -> float:
    """Validate ``--emf-band F`` (``0 <= F < 1``) and return it (0 when omitted)."""
    if emf_band is None:
        return 0.0
    if not math.isfinite(emf_band) or emf_band < 0 or emf_band >= 1:
        raise InputError(
            f"--emf-band must satisfy 0 <= F < 1 so that 0 < E_min <= E_max (got {emf_band})."
        )
    return float(emf_band)


def check_theta(theta_deg: float) -> float:
    """Validate the regional angle bound ``0 < Theta < 180`` degrees; returns it in rad."""
    if not (math.isfinite(theta_deg) and 0 < theta_deg < 180):
        raise InputError(f"--theta must satisfy 0 < Theta < 180 degrees (got {theta_deg}).")
    return math.radians(theta_deg)


def bound_problem(op, scenario: str | None = None,  # noqa: ANN001 - OperatingPoint
                  emf_band: float | None = None) -> BoundProblem:
    """The bound problem of an operating point.

    Parameters
    ----------
    op : toolkit.network.OperatingPoint
        The operating point (its EMFs and angles are the reference state).
    scenario : str, optional
        Use this scenario's post-fault network instead of the intact one. The reference state
        stays the operating point (``E^r = E``, ``delta^r = delta_0``): the point the controller
        drives to, so ``P_ei^r`` is the power of the post-fault network at that state.
    emf_band : float, optional
        Widen each machine's EMF to ``[(1 - F) E_i, (1 + F) E_i]`` (``0 <= F < 1``); the
        default 0 keeps the fixed EMFs of the classical model. Infinite buses stay fixed.
    """
    band = check_emf_band(emf_band)
    # only the post-fault network (a branch outage without a fault has no fault-on network)
    network = op.reduced if scenario is None else op.reduce(op.case.scenario(scenario).post_fault)
    fixed = ~np.asarray(op.case.dynamic, dtype=bool)
    E = np.asarray(op.E, dtype=float)
    scale_lo = np.where(fixed, 1.0, 1.0 - band)
    scale_hi = np.where(fixed, 1.0, 1.0 + band)
    label = f"{op.case.name}" + (f", scenario {scenario} (post-fault)" if scenario else ", intact")
    return BoundProblem(
        Y=np.asarray(network.Y, dtype=complex),
        buses=tuple(int(b) for b in op.case.buses),
        E_min=E * scale_lo,
        E_max=E * scale_hi,
        E_ref=E.copy(),
        delta_ref=np.asarray(op.delta0, dtype=float).copy(),
        fixed=fixed,
        label=label,
    )
