"""The data types of the network layer, apart from the code that computes them.

:class:`PowerFlow` (a solved power flow) and :class:`ReducedNetwork` (a Kron-reduced network) need
only numpy; pandapower and scipy, which compute them (:mod:`toolkit.network.powerflow`,
:mod:`toolkit.network.reduction`), are imported only when something is computed. Both have a
plain-JSON form, exact to the bit, in which the built-in cases' results are cached
(:mod:`toolkit.cases.cache`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from toolkit.cache import decode_array, encode_array
from toolkit.cases.scenario import NetworkState
from toolkit.errors import InputError
from toolkit.network.electrical_power import electrical_power

__all__ = [
    "PowerFlow",
    "ReducedNetwork",
    "power_flow_record",
    "power_flow_from_record",
]

_ARRAYS = ("bus_number", "in_service", "voltage", "generation", "load", "bus_table",
           "branch_table")


@dataclass(frozen=True)
class PowerFlow:
    """A solved power flow, in pu of the system base.

    Attributes
    ----------
    base_mva : float
        System base, MVA.
    bus_number : numpy.ndarray of int
        Case bus number of each internal bus (-1 for auxiliary buses pandapower adds).
    in_service : numpy.ndarray of bool
        Internal buses that are energised.
    voltage : numpy.ndarray of complex
        Bus voltage phasors, pu, by internal bus.
    generation : numpy.ndarray of complex
        Complex power of the generators (gen and ext_grid) at each internal bus, pu.
    load : numpy.ndarray of complex
        Complex power drawn by loads (and minus static generators) at each internal bus, pu.
    bus_table, branch_table : numpy.ndarray
        pandapower's internal MATPOWER-format bus and branch matrices (internal bus indices).
    branch_names : tuple of str
        ``F-T`` (case bus numbers) for every branch row.
    iterations : int
        Newton-Raphson iterations.
    mismatch_tolerance_mva : float
        The power-flow tolerance on the bus power mismatch, MVA.
    """

    base_mva: float
    bus_number: np.ndarray
    in_service: np.ndarray
    voltage: np.ndarray
    generation: np.ndarray
    load: np.ndarray
    bus_table: np.ndarray
    branch_table: np.ndarray
    branch_names: tuple[str, ...]
    iterations: int
    mismatch_tolerance_mva: float

    def index_of(self, bus: int) -> int:
        """Internal index of a case bus number; unknown buses raise :class:`InputError`."""
        hits = np.flatnonzero(self.bus_number == bus)
        if hits.size == 0:
            raise InputError(f"the network has no bus {bus}")
        return int(hits[0])


@dataclass(frozen=True)
class ReducedNetwork:
    """The network reduced to the machines' internal nodes, Y = G + jB in pu of the system base.

    Attributes
    ----------
    Y : numpy.ndarray of complex
        Reduced admittance matrix (machines in case order), pu.
    buses : tuple of int
        Case bus numbers of the machines, indexing the rows and columns of Y.
    state : NetworkState
        The faults and trips this network represents.
    """

    Y: np.ndarray
    buses: tuple[int, ...]
    state: NetworkState = field(default_factory=NetworkState)

    @property
    def G(self) -> np.ndarray:
        """Conductances G_ij, pu."""
        return self.Y.real

    @property
    def B(self) -> np.ndarray:
        """Susceptances B_ij, pu."""
        return self.Y.imag

    def electrical_power(self, E: np.ndarray, delta: np.ndarray) -> np.ndarray:
        """P_e of every machine for EMF magnitudes E (pu) and angles delta (rad), pu."""
        return electrical_power(self.G, self.B, E, delta)


def power_flow_record(power_flow: PowerFlow) -> dict[str, Any]:
    """The plain-JSON form of a power flow: every array bit for bit (:func:`encode_array`)."""
    return {
        "base_mva": float(power_flow.base_mva),
        **{name: encode_array(getattr(power_flow, name)) for name in _ARRAYS},
        "branch_names": list(power_flow.branch_names),
        "iterations": int(power_flow.iterations),
        "mismatch_tolerance_mva": float(power_flow.mismatch_tolerance_mva),
    }


def power_flow_from_record(record: Mapping[str, Any]) -> PowerFlow:
    """The :class:`PowerFlow` of a :func:`power_flow_record`.

    Raises
    ------
    KeyError, TypeError, ValueError
        For a record that is not one.
    """
    return PowerFlow(
        base_mva=float(record["base_mva"]),
        **{name: decode_array(record[name]) for name in _ARRAYS},
        branch_names=tuple(str(name) for name in record["branch_names"]),
        iterations=int(record["iterations"]),
        mismatch_tolerance_mva=float(record["mismatch_tolerance_mva"]),
    )
