"""The operating point of a case: internal EMFs, rotor angles, mechanical powers, reduced networks.

From the power flow, each machine's internal EMF is ``E_i e^{j delta_i} = V_i + (r_a + j x'_d) I_i``
with ``I_i = conj(S_i / V_i)``, its mechanical power is the equilibrium electrical power
``P_mi = Re(E_i conj(I_i))`` and the loads become constant admittances ``conj(S_L) / |V|^2``.

The operating point of a built-in case is cached with its intact reduced network
(:mod:`toolkit.cases.cache`): the power flow (pandapower) runs once per version of the data and
code, and a later call returns bit for bit the same arrays without importing pandapower or scipy.

Examples
--------
>>> from toolkit.cases import load_case
>>> op = operating_point(load_case("smib"))
>>> bool(abs(op.reduced.electrical_power(op.E, op.delta0)[0] - op.Pm0[0]) < 1e-8)
True
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from toolkit.cache import decode_array, encode_array
from toolkit.cases.case import Case
from toolkit.cases.scenario import NetworkState
from toolkit.network.data import (
    PowerFlow,
    ReducedNetwork,
    power_flow_from_record,
    power_flow_record,
)
from toolkit.units import impedance_on_system_base


@dataclass(frozen=True)
class OperatingPoint:
    """The equilibrium of a case on its intact network, all in pu of the system base.

    Attributes
    ----------
    case : Case
        The case.
    power_flow : PowerFlow
        The solved power flow.
    E : numpy.ndarray
        Internal EMF magnitudes |E_i|, pu.
    delta0 : numpy.ndarray
        Rotor angles delta_i^r (angle of E_i in the power flow's frame), rad.
    Pm0 : numpy.ndarray
        Mechanical powers P_mi^r (= equilibrium electrical powers), pu.
    Qg : numpy.ndarray
        Reactive power output at the terminals, pu.
    terminal_voltage : numpy.ndarray of complex
        Terminal voltage phasors, pu.
    current : numpy.ndarray of complex
        Armature current phasors (out of the machine), pu.
    machine_impedance : numpy.ndarray of complex
        r_a + j x'_d of each machine on the system base, pu.
    load_admittance : numpy.ndarray of complex
        Constant load admittance by internal bus, pu.
    """

    case: Case
    power_flow: PowerFlow
    E: np.ndarray
    delta0: np.ndarray
    Pm0: np.ndarray
    Qg: np.ndarray
    terminal_voltage: np.ndarray
    current: np.ndarray
    machine_impedance: np.ndarray
    load_admittance: np.ndarray

    @property
    def machine_bus_index(self) -> np.ndarray:
        """Internal bus index of each machine's terminal."""
        return np.array([self.power_flow.index_of(b) for b in self.case.buses], dtype=int)

    def reduce(self, state: NetworkState | None = None) -> ReducedNetwork:
        """The network reduced to the internal nodes in a given state (intact when omitted)."""
        from toolkit.network.reduction import kron_reduce

        return kron_reduce(
            self.power_flow,
            self.machine_bus_index,
            self.machine_impedance,
            self.load_admittance,
            state or NetworkState(),
            self.case.buses,
        )

    @cached_property
    def reduced(self) -> ReducedNetwork:
        """The intact reduced network."""
        return self.reduce()

    def scenario_networks(self, scenario_name: str) -> dict[str, ReducedNetwork]:
        """The pre-fault, fault-on and post-fault reduced networks of a named scenario."""
        scenario = self.case.scenario(scenario_name)
        return {
            "pre": self.reduced,
            "fault_on": self.reduce(scenario.fault_on),
            "post": self.reduce(scenario.post_fault),
        }

    def _repr_html_(self) -> str:
        """Every machine as an HTML table (:func:`toolkit.display.operating_point_html`)."""
        from toolkit.display import operating_point_html

        return operating_point_html(self)


def operating_point(case: Case, tolerance_mva: float = 1e-8) -> OperatingPoint:
    """Solve the power flow of a case and compute its operating point.

    Parameters
    ----------
    case : Case
        The case.
    tolerance_mva : float
        Power-flow tolerance on the bus power mismatch, MVA.
    """
    lazy = case.lazy_net
    if lazy is not None and lazy.handed_out:
        lazy = None  # its net was given out and may have been changed: no cache
    section = f"operating point, tolerance {float(tolerance_mva)!r} MVA"
    record = lazy.cached(section) if lazy is not None else None
    if record is not None:
        try:
            pf = power_flow_from_record(record["power_flow"])
            reduced = decode_array(record["reduced_Y"])
        except (KeyError, TypeError, ValueError):
            record = None
    if record is None:
        from toolkit.network.powerflow import solve_power_flow

        pf = solve_power_flow(case, tolerance_mva=tolerance_mva)
    op = _operating_point(case, pf)
    if record is not None:
        # the intact reduction of the run that filled the cache (``reduced`` is a cached_property)
        op.__dict__["reduced"] = ReducedNetwork(Y=reduced, buses=case.buses)
    elif lazy is not None:
        lazy.store(section, {"power_flow": power_flow_record(pf),
                             "reduced_Y": encode_array(op.reduced.Y)})
    return op


def _operating_point(case: Case, pf: PowerFlow) -> OperatingPoint:
    base = pf.base_mva
    index = np.array([pf.index_of(b) for b in case.buses], dtype=int)
    z = np.array(
        [
            impedance_on_system_base(complex(m.ra_pu, m.xdp_pu), m.mva_base, base)
            for m in case.machines
        ]
    )
    v = pf.voltage[index]
    s = case.unit_generation(pf.generation[index])
    current = np.conj(s / v)
    emf = v + z * current
    vm = np.abs(pf.voltage)
    load_y = np.where(vm > 0, np.conj(pf.load) / np.where(vm > 0, vm, 1.0) ** 2, 0.0)
    return OperatingPoint(
        case=case,
        power_flow=pf,
        E=np.abs(emf),
        delta0=np.angle(emf),
        Pm0=np.real(emf * np.conj(current)),
        Qg=np.imag(s),
        terminal_voltage=v,
        current=current,
        machine_impedance=z,
        load_admittance=load_y,
    )
