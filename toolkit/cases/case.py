"""The :class:`Case`: a network (pandapower), its machines, damping, exciters and scenarios.

A case is data. Everything computed from it (operating point, reduced networks, bounds) lives in
other modules and takes the case as input.

A case's net may be a :class:`LazyNet`, built on first use of :attr:`Case.net`: a built-in case
loads without pandapower when its network data are cached (:mod:`toolkit.cases.cache`).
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


class LazyNet:
    """A pandapower net built on first use, and the :class:`NetworkSummary` a case checks.

    Subclasses implement :meth:`build`, and may answer :meth:`summary` without building. A
    :class:`Case` given a LazyNet builds it when :attr:`Case.net` is first read, and marks it
    :attr:`handed_out`: from then on, code that caches results computed from the net's data must
    assume the net may have been modified.
    """

    def __init__(self) -> None:
        self._net: object | None = None
        #: whether :attr:`Case.net` has given the net out
        self.handed_out = False

    def build(self) -> object:
        """Build the pandapower net (called once)."""
        raise NotImplementedError

    def load(self) -> object:
        """The net, built on first call; unlike :attr:`Case.net` it does not mark it handed out."""
        if self._net is None:
            self._net = self.build()
        return self._net

    @property
    def built(self) -> bool:
        """Whether the net has been built."""
        return self._net is not None

    def summary(self) -> NetworkSummary:
        """What a case checks about its network (here: from the built net)."""
        return summarise(self.load())

    def network_tables(self) -> dict | None:
        """The net's canonical input tables (:func:`toolkit.cases.fingerprint.network_tables`)
        when known without building it, else None (here: never)."""
        return None

    def cached(self, section: str) -> object | None:
        """A result computed earlier from this net's data and kept under ``section``, or None.

        The caller checks first that the net was not :attr:`handed_out`.
        """
        return None

    def store(self, section: str, value: object) -> None:
        """Keep a plain-JSON result computed from this net's data (here: nowhere)."""


class _NetField:
    """The ``net`` field of :class:`Case`: kept as given; a :class:`LazyNet` is built when read."""

    def __get__(self, case: Case | None, owner: type | None = None) -> object:
        if case is None:
            raise AttributeError("net")  # a required field: no class-level default
        value = case.__dict__["_net"]
        if isinstance(value, LazyNet):
            value.handed_out = True
            return value.load()
        return value

    def __set__(self, case: Case, value: object) -> None:
        case.__dict__["_net"] = value


@dataclass(frozen=True)
class NetworkSummary:
    """What a :class:`Case` checks about its net before any power flow.

    Attributes
    ----------
    base_mva : float
        System base, MVA.
    bus_numbers : tuple of int
        Case bus numbers of the net's buses (see :func:`bus_numbers`).
    generator_buses : tuple of int
        Case bus numbers of the buses with an in-service generator (gen or ext_grid), sorted.
    generator_count : tuple of (int, int)
        ``(bus, number of in-service generators)`` of the buses with more than one, sorted
        (empty when unknown).
    """

    base_mva: float
    bus_numbers: tuple[int, ...]
    generator_buses: tuple[int, ...]
    generator_count: tuple[tuple[int, int], ...] = ()


def summarise(net) -> NetworkSummary:  # noqa: ANN001 - pandapowerNet
    """The :class:`NetworkSummary` of a pandapower net."""
    numbers = bus_numbers(net)
    count: dict[int, int] = {}
    for element in generator_elements(net):
        count[element.bus] = count.get(element.bus, 0) + 1
    return NetworkSummary(base_mva=float(net.sn_mva), bus_numbers=tuple(numbers.values()),
                          generator_buses=tuple(sorted(count)),
                          generator_count=tuple(sorted((b, n) for b, n in count.items() if n > 1)))


@dataclass(frozen=True)
class GeneratorElement:
    """An in-service generator of a pandapower net (a ``gen`` or ``ext_grid`` row).

    Attributes
    ----------
    table : str
        ``"ext_grid"`` or ``"gen"``.
    index : int
        Row index in that table.
    bus : int
        Case bus number.
    p_mw : float or None
        Active-power dispatch, MW (None for an ext_grid, which takes the balance).
    """

    table: str
    index: int
    bus: int
    p_mw: float | None


def generator_elements(net) -> list[GeneratorElement]:  # noqa: ANN001 - pandapowerNet
    """The in-service generators of a net, ext_grid rows first, then gen rows, each by index.

    The units of one bus (``MachineRecord.unit`` 1, 2, ...) are these elements at that bus, in
    this order. O(number of generators).
    """
    numbers = bus_numbers(net)
    out: list[GeneratorElement] = []
    for table in ("ext_grid", "gen"):
        frame = getattr(net, table, None)
        if frame is None or not len(frame):
            continue
        for index in frame.index[frame["in_service"].astype(bool)]:
            p = None if table == "ext_grid" else float(frame.at[index, "p_mw"])
            out.append(GeneratorElement(table, int(index), numbers[int(frame.at[index, "bus"])], p))
    return out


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
        The network with its dispatch; it is never modified in place. Given a
        :class:`LazyNet`, the case builds it on first use of this attribute.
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
    notes : tuple of str
        What the importer decided on the user's behalf (units made loads, defaulted machine
        data), one sentence each; reports show them.
    dynamics : CaseDynamics or None
        The file's detailed dynamic models (GENROU, exciters, governors;
        :mod:`toolkit.model.dynamics`), for the ``genrou`` and ``detailed`` models.
    """

    name: str
    description: str
    net: object = _NetField()
    machines: tuple[MachineRecord, ...]
    damping_pu: tuple[float, ...]
    damping_note: str
    f_hz: float = 60.0
    exciters: tuple[ExciterRecord, ...] = ()
    scenarios: Mapping[str, Scenario] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    dynamics: object = None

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
                    f"case {self.name!r}: damping of the machine at bus {machine.label} must be "
                    f"a finite number >= 0 (got {d})"
                )
        raw = self.__dict__["_net"]
        summary = raw.summary() if isinstance(raw, LazyNet) else summarise(raw)
        object.__setattr__(self, "_summary", summary)
        base = summary.base_mva
        if not (math.isfinite(base) and base > 0):
            raise InputError(f"case {self.name!r}: system base must be > 0 MVA (got {base})")
        self._check_machines_against_network(summary)

    def _check_machines_against_network(self, summary: NetworkSummary) -> None:
        known = set(summary.bus_numbers)
        order = [m.machine for m in self.machines]
        if order != list(range(1, len(self.machines) + 1)):
            raise InputError(
                f"case {self.name!r}: machines must be numbered 1, 2, ... in case order "
                f"(got {order[:12]})"
            )
        seen: set[int] = set()
        units: dict[int, list[int]] = {}
        for machine in self.machines:
            if machine.bus not in known:
                raise InputError(
                    f"case {self.name!r}: machine {machine.machine} is at bus {machine.bus}, "
                    "which the network does not have"
                )
            units.setdefault(machine.bus, []).append(machine.unit)
            seen.add(machine.bus)
        count = dict(summary.generator_count)
        for bus, numbers in units.items():
            if sorted(numbers) != list(range(1, len(numbers) + 1)):
                raise InputError(
                    f"case {self.name!r}: the machines at bus {bus} must be units 1, 2, ... "
                    f"(got units {sorted(numbers)})"
                )
            if len(numbers) > 1 and len(numbers) != count.get(bus, 1):
                raise InputError(
                    f"case {self.name!r}: bus {bus} has {len(numbers)} machines but "
                    f"{count.get(bus, 1)} in-service generators in the power flow (one unit per "
                    "generator is needed, or a single machine for the whole bus)"
                )
        generator_buses = set(summary.generator_buses)
        for bus in sorted(generator_buses - seen):
            raise InputError(
                f"case {self.name!r}: the generator at bus {bus} has no machine data (give it "
                "machine data, or import with ibr_as='load' or ibr_as='skip')"
            )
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
        return self._summary.base_mva

    @property
    def lazy_net(self) -> LazyNet | None:
        """The :class:`LazyNet` the case was given, or None for a pandapower net."""
        raw = self.__dict__["_net"]
        return raw if isinstance(raw, LazyNet) else None

    @property
    def buses(self) -> tuple[int, ...]:
        """Case bus numbers of the machines' terminals, in case order (repeated for several
        units on one bus)."""
        return tuple(m.bus for m in self.machines)

    @property
    def labels(self) -> tuple[str, ...]:
        """Machine names in case order: the bus number, ``"23#2"`` for unit 2 of bus 23."""
        return tuple(m.label for m in self.machines)

    @property
    def multi_unit(self) -> bool:
        """Whether some bus has several machines."""
        return len(set(self.buses)) != len(self.machines)

    def unit_generation(self, bus_generation: np.ndarray) -> np.ndarray:
        """Each machine's complex power output from its terminal bus's total (pu, case order).

        A single machine on a bus takes the bus's whole generation (returned unchanged). The
        units of a bus with several share it this way: the active power as dispatched (the
        ``gen`` rows' ``p_mw``, the ``ext_grid`` taking the balance; without an ext_grid the bus
        total is shared in proportion to the dispatch), the reactive power in proportion to the
        machine bases ``mva_base`` (the power flow, having one voltage equation per bus, does not
        decide how the units share it).

        Parameters
        ----------
        bus_generation : numpy.ndarray of complex
            Generation of each machine's terminal bus, pu of the system base, case order.

        Returns
        -------
        numpy.ndarray of complex
            Output of each machine, pu; O(machines + generators).
        """
        total = np.asarray(bus_generation, dtype=complex)
        if not self.multi_unit:
            return total
        out = total.copy()
        elements: dict[int, list[GeneratorElement]] = {}
        for element in generator_elements(self.net):
            elements.setdefault(element.bus, []).append(element)
        groups: dict[int, list[int]] = {}
        for k, machine in enumerate(self.machines):
            groups.setdefault(machine.bus, []).append(k)
        for bus, members in groups.items():
            if len(members) == 1:
                continue
            members = sorted(members, key=lambda k: self.machines[k].unit)
            units = elements[bus]
            s_bus = total[members[0]]
            dispatched = [e.p_mw / self.base_mva if e.p_mw is not None else None for e in units]
            fixed = sum(p for p in dispatched if p is not None)
            if any(p is None for p in dispatched):
                p_unit = [p if p is not None else s_bus.real - fixed for p in dispatched]
            elif fixed != 0:
                p_unit = [s_bus.real * p / fixed for p in dispatched]
            else:
                p_unit = [s_bus.real / len(units)] * len(units)
            bases = np.array([self.machines[k].mva_base for k in members])
            q_unit = s_bus.imag * bases / bases.sum()
            for k, p, q in zip(members, p_unit, q_unit, strict=True):
                out[k] = complex(p, q)
        return out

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
                    f"the controller needs D > 0 but the machine at bus {machine.label} has "
                    "D = 0: give the case a damping (Case.with_damping)"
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
        # the raw net, so that a LazyNet stays unbuilt
        return replace(self, net=self.__dict__["_net"], damping_pu=damping, damping_note=note)

    def scenario(self, name: str) -> Scenario:
        """The named scenario, or the contingency a canonical name describes.

        Besides the case's own scenarios, every name of :mod:`toolkit.cases.contingency`
        (``fault 16 at 1.0 s cleared at 1.1 s by tripping 16-17#1``, ``trip 16-17#1 at 1.0
        s``) is a scenario of every case; whether its buses and branches exist is checked when
        its network is built. An unknown name raises :class:`InputError` listing the known ones.
        """
        if name in self.scenarios:
            return self.scenarios[name]
        from toolkit.cases.contingency import parse_contingency

        contingency = parse_contingency(name)
        if contingency is not None:
            return contingency.scenario
        known = ", ".join(sorted(self.scenarios)) or "none"
        raise InputError(
            f"case {self.name!r} has no scenario {name!r} (known: {known}; or a contingency "
            "such as 'fault 16 at 1.0 s cleared at 1.1 s by tripping 16-17#1')"
        )

    def exciter(self, machine_number: int) -> ExciterRecord | None:
        """The exciter of a machine (by machine number), or None."""
        return next((e for e in self.exciters if e.machine == machine_number), None)

    def _repr_html_(self) -> str:
        """Every machine as an HTML table in a notebook (:func:`toolkit.display.case_html`)."""
        from toolkit.display import case_html

        return case_html(self)
