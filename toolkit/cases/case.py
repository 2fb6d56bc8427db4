"""The :class:`Case`: a network (pandapower), its machines, damping, exciters and scenarios.

A case is data. Everything computed from it (operating point, reduced networks, bounds) lives in
other modules and takes the case as input.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np

from toolkit.cases.records import ExciterRecord, MachineRecord
from toolkit.cases.scenario import Scenario
from toolkit.errors import InputError
from toolkit.units import damping_coefficient, inertia_coefficient, inertia_on_system_base


def bus_numbers(net) -> dict[int, int]:  # noqa: ANN001 - pandapowerNet
    """Map pandapower bus index -> case bus number.

    The case bus number is the bus name when every name is a distinct integer (MATPOWER imports
    keep the original numbers there), else the pandapower index + 1.
    """
    names = list(net.bus["name"]) if "name" in net.bus else []
    try:
        numbers = [int(str(name)) for name in names]
    except (TypeError, ValueError):
        numbers = []
    if len(numbers) != len(net.bus) or len(set(numbers)) != len(numbers):
        numbers = [int(index) + 1 for index in net.bus.index]
    return dict(zip((int(i) for i in net.bus.index), numbers, strict=True))


@dataclass(frozen=True)
class Case:
    """A power system case: network, machines (case order), damping, exciters and scenarios.

    Attributes
    ----------
    name : str
        Case name (``ne39``, ``wscc9``, ``smib`` or an imported file's stem).
    description : str
        One line about the case and its sources.
    net : pandapowerNet
        The network with its dispatch; it is never modified in place.
    machines : tuple of MachineRecord
        The machines in case order, data on each machine's own base.
    damping_pu : tuple of float
        D of each machine in pu power per pu speed on the machine's own base (>= 0).
    damping_note : str
        Why this damping (the sources of most cases give none).
    f_hz : float
        System frequency, Hz.
    exciters : tuple of ExciterRecord
        IEEE DC1 exciters by machine number (machines without one are absent).
    scenarios : Mapping[str, Scenario]
        Named disturbances.
    """

    name: str
    description: str
    net: object
    machines: tuple[MachineRecord, ...]
    damping_pu: tuple[float, ...]
    damping_note: str
    f_hz: float = 60.0
    exciters: tuple[ExciterRecord, ...] = ()
    scenarios: Mapping[str, Scenario] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "scenarios", MappingProxyType(dict(self.scenarios)))
        if not (math.isfinite(self.f_hz) and self.f_hz > 0):
            raise InputError(f"case {self.name!r}: frequency must be > 0 Hz (got {self.f_hz})")
        if not self.machines:
            raise InputError(f"case {self.name!r} has no machines")
        if len(self.damping_pu) != len(self.machines):
            raise InputError(f"case {self.name!r}: one damping value per machine is needed")
        for machine, d in zip(self.machines, self.damping_pu, strict=True):
            if not (math.isfinite(d) and d >= 0):
                raise InputError(
                    f"case {self.name!r}: damping of the machine at bus {machine.bus} must be a "
                    f"finite number >= 0 (got {d})"
                )
        base = float(self.net.sn_mva)
        if not (math.isfinite(base) and base > 0):
            raise InputError(f"case {self.name!r}: system base must be > 0 MVA (got {base})")
        self._check_machines_against_network()

    def _check_machines_against_network(self) -> None:
        numbers = bus_numbers(self.net)
        known = set(numbers.values())
        order = [m.machine for m in self.machines]
        if order != list(range(1, len(self.machines) + 1)):
            raise InputError(
                f"case {self.name!r}: machines must be numbered 1, 2, ... in case order "
                f"(got {order[:12]})"
            )
        seen: set[int] = set()
        for machine in self.machines:
            if machine.bus not in known:
                raise InputError(
                    f"case {self.name!r}: machine {machine.machine} is at bus {machine.bus}, "
                    "which the network does not have"
                )
            if machine.bus in seen:
                raise InputError(f"case {self.name!r}: two machines at bus {machine.bus}")
            seen.add(machine.bus)
        generator_buses: set[int] = set()
        for table in ("gen", "ext_grid"):
            frame = getattr(self.net, table, None)
            if frame is not None and len(frame):
                generator_buses |= {numbers[int(b)] for b in frame[frame["in_service"]]["bus"]}
        for bus in sorted(generator_buses - seen):
            raise InputError(f"case {self.name!r}: the generator at bus {bus} has no machine data")
        for machine in self.machines:
            if machine.bus not in generator_buses:
                raise InputError(
                    f"case {self.name!r}: machine {machine.machine} at bus {machine.bus} has no "
                    "in-service generator in the power flow"
                )

    # --- derived views -------------------------------------------------------------------------
    @property
    def base_mva(self) -> float:
        """System base, MVA."""
        return float(self.net.sn_mva)

    @property
    def buses(self) -> tuple[int, ...]:
        """Case bus numbers of the machines, in case order."""
        return tuple(m.bus for m in self.machines)

    @property
    def dynamic(self) -> np.ndarray:
        """Boolean mask of machines with dynamics (False for infinite buses)."""
        return np.array([not m.infinite_bus for m in self.machines])

    @property
    def H_system(self) -> np.ndarray:
        """Inertia constants H on the system base, s (inf for an infinite bus)."""
        return np.array(
            [inertia_on_system_base(m.H_s, m.mva_base, self.base_mva) for m in self.machines]
        )

    @property
    def M(self) -> np.ndarray:
        """Inertia coefficients M = 2 H_sys / omega_s, pu s^2/rad (inf for an infinite bus)."""
        return np.array(
            [
                inertia_coefficient(m.H_s, m.mva_base, self.base_mva, self.f_hz)
                for m in self.machines
            ]
        )

    @property
    def D(self) -> np.ndarray:
        """Damping coefficients D, pu s/rad on the system base."""
        return np.array(
            [
                damping_coefficient(d, m.mva_base, self.base_mva, self.f_hz)
                for m, d in zip(self.machines, self.damping_pu, strict=True)
            ]
        )

    def M_over_D(self) -> np.ndarray:
        """The controller's ratio M_i / D_i, s; raises :class:`InputError` where D_i = 0."""
        damping = self.D
        for machine, d in zip(self.machines, damping, strict=True):
            if not machine.infinite_bus and d <= 0:
                raise InputError(
                    f"the controller needs D > 0 but the machine at bus {machine.bus} has D = 0: "
                    "set --damping"
                )
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.dynamic, self.M / np.where(damping > 0, damping, 1.0), np.nan)

    def with_damping(self, d_pu: float | None) -> Case:
        """The same case with damping ``d_pu`` (pu on each machine's own base) on every machine.

        An infinite bus has no dynamics and keeps D = 0.
        """
        if d_pu is None:
            return self
        if not (math.isfinite(d_pu) and d_pu >= 0):
            raise InputError(f"damping must be a finite number >= 0 pu (got {d_pu})")
        note = f"D = {d_pu:g} pu on each machine's own base, set by the user"
        damping = tuple(0.0 if m.infinite_bus else float(d_pu) for m in self.machines)
        return replace(self, damping_pu=damping, damping_note=note)

    def scenario(self, name: str) -> Scenario:
        """The named scenario; an unknown name raises :class:`InputError` listing the known ones."""
        try:
            return self.scenarios[name]
        except KeyError:
            known = ", ".join(sorted(self.scenarios)) or "none"
            raise InputError(
                f"case {self.name!r} has no scenario {name!r} (known: {known})"
            ) from None

    def exciter(self, machine_number: int) -> ExciterRecord | None:
        """The exciter of a machine (by machine number), or None."""
        return next((e for e in self.exciters if e.machine == machine_number), None)
