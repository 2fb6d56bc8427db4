"""Generic classical machine data for networks that come without dynamic data (MATPOWER cases).

Large public cases (PEGASE, RTE, Polish) carry a power flow only. To study them, every generator
bus gets one classical machine with *typical* data chosen by its rating, from the ranges of
Kundur, *Power System Stability and Control* (McGraw-Hill, 1994):

- inertia H: section 3.9 (typical values of H), thermal units 2.5 to 6 s (two-pole) and 4 to 10 s
  (four-pole), hydro units 2 to 4 s, on the machine's own rating;
- transient reactance x'_d: Table 4.2 (section 4.2), 0.15 to 0.4 pu for round-rotor units and
  0.2 to 0.5 pu for salient-pole units;
- armature resistance r_a: Table 4.2, 0.0015 to 0.005 pu (thermal), 0.002 to 0.02 pu (hydro).

The values used (:data:`GENERIC_CLASSES`) are mid-range and grow with the rating the way large
turbo-generators differ from small units: ``S < 100 MVA``: H = 3.0 s, x'_d = 0.25 pu,
r_a = 0.005 pu; ``100 <= S < 500 MVA``: H = 4.0 s, x'_d = 0.28 pu, r_a = 0.003 pu;
``S >= 500 MVA``: H = 5.0 s, x'_d = 0.32 pu, r_a = 0.002 pu (all on the machine base).

Machine base. ``S_m = max(P_max, |P_g|, |Q_max|, 1 MVA) / 0.9`` (MW, MVAr of the case, the
generators of one bus summed, a rated power factor of 0.9), the MATPOWER ``mbase`` being 100 MVA
for every unit of these cases and so no rating. A ``Q_max`` of 9999 MVAr or more (a MATPOWER
"unlimited") is ignored.

Damping: none is given (``D_pu`` left empty); :func:`generic_case` applies a uniform
``damping_pu`` (1 pu on the machine base by default, as grac assumes for ne39).

Static generators (pandapower ``sgen``) stay what every grac importer makes of them: negative
constant-admittance loads.

Examples
--------
>>> generic_class(50.0).H_s, generic_class(800.0).xdp_pu
(3.0, 0.32)
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace

from toolkit.cases.case import Case, bus_numbers
from toolkit.cases.records import MachineRecord

__all__ = ["GENERIC_CLASSES", "MACHINE_DEFAULTS", "GenericClass", "check_machine_defaults",
           "generic_case", "generic_class", "generic_machine_records", "load_pandapower_case"]

MACHINE_DEFAULTS = ("typical",)
"""The values of ``machine_defaults``: ``"typical"``, the classes of :data:`GENERIC_CLASSES`."""
TYPICAL_DAMPING_PU = 1.0
"""D of a machine given typical data by ``machine_defaults="typical"``, pu on its base (the value
:func:`generic_case` and ``grac machines-template`` use)."""


def check_machine_defaults(machine_defaults: str | None) -> None:
    """Raise :class:`~toolkit.errors.InputError` unless ``machine_defaults`` is None or known."""
    if machine_defaults is not None and machine_defaults not in MACHINE_DEFAULTS:
        from toolkit.errors import InputError

        raise InputError(f"machine_defaults must be 'typical' (got {machine_defaults!r})")

#: rated power factor used to turn an active-power rating into MVA
POWER_FACTOR = 0.9
#: smallest machine base, MVA
MIN_BASE_MVA = 1.0
#: reactive limits at or beyond this (MVAr) are MATPOWER's "unlimited"
UNLIMITED_MVAR = 9999.0


@dataclass(frozen=True)
class GenericClass:
    """Typical classical data of one rating class (module docstring for the sources).

    Attributes
    ----------
    min_mva : float
        Smallest machine base of the class, MVA.
    H_s : float
        Inertia constant, s on the machine base.
    xdp_pu, ra_pu : float
        Transient reactance and armature resistance, pu on the machine base.
    """

    min_mva: float
    H_s: float
    xdp_pu: float
    ra_pu: float


GENERIC_CLASSES: tuple[GenericClass, ...] = (
    GenericClass(0.0, 3.0, 0.25, 0.005),
    GenericClass(100.0, 4.0, 0.28, 0.003),
    GenericClass(500.0, 5.0, 0.32, 0.002),
)
"""The rating classes, ascending ``min_mva``."""


def generic_class(mva_base: float) -> GenericClass:
    """The class of a machine of base ``mva_base`` (MVA)."""
    chosen = GENERIC_CLASSES[0]
    for cls in GENERIC_CLASSES:
        if mva_base >= cls.min_mva:
            chosen = cls
    return chosen


def _finite(value: object) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return 0.0
    return number if math.isfinite(number) else 0.0


def generic_machine_records(
    net,  # noqa: ANN001 - pandapowerNet
    known: Sequence[MachineRecord] = (),
    warn: bool = True,
    note: list[str] | None = None,
    damping_pu: float | None = None,
) -> tuple[MachineRecord, ...]:
    """One classical machine per generator bus of a pandapower net, generic data where unknown.

    Parameters
    ----------
    net : pandapowerNet
        The network (in-service ``gen`` and ``ext_grid`` elements are the machines).
    known : sequence of MachineRecord
        Machines with real data, by bus (kept as given, renumbered in case order).
    warn : bool
        Emit one :class:`UserWarning` listing the buses given generic data.
    note : list of str, optional
        Receives the warning's sentence (for the case's notes), when some machine was defaulted.
    damping_pu : float, optional
        ``D_pu`` of the defaulted machines (pu on their base; left empty when None).

    Returns
    -------
    tuple of MachineRecord
        Ordered by case bus number, numbered 1, 2, ...; O(number of generators).
    """
    numbers = bus_numbers(net)
    rating: dict[int, float] = {}
    for table in ("ext_grid", "gen"):
        frame = getattr(net, table, None)
        if frame is None or not len(frame):
            continue
        for _, row in frame[frame["in_service"]].iterrows():
            bus = numbers[int(row["bus"])]
            q_max = abs(_finite(row.get("max_q_mvar", 0.0)))
            size = max(_finite(row.get("max_p_mw", 0.0)), abs(_finite(row.get("p_mw", 0.0))),
                       q_max if q_max < UNLIMITED_MVAR else 0.0)
            rating[bus] = rating.get(bus, 0.0) + size
    given: dict[int, list[MachineRecord]] = {}
    for m in known:
        given.setdefault(m.bus, []).append(m)
    records: list[MachineRecord] = []
    defaulted: list[int] = []
    for bus in sorted(rating):
        if bus in given:
            for m in sorted(given[bus], key=lambda r: r.unit):
                records.append(m.model_copy(update={"machine": len(records) + 1}))
            continue
        k = len(records)
        base = max(rating[bus], MIN_BASE_MVA) / POWER_FACTOR
        cls = generic_class(base)
        records.append(MachineRecord(machine=k + 1, bus=bus, mva_base=base, H_s=cls.H_s,
                                     xdp_pu=cls.xdp_pu, ra_pu=cls.ra_pu, D_pu=damping_pu))
        defaulted.append(bus)
    if defaulted:
        listed = ", ".join(map(str, defaulted))
        sentence = (f"{len(defaulted)} of {len(records)} machines got generic classical data "
                    "(Kundur's typical ranges by rating, toolkit.importers.generic_machines): "
                    f"buses {listed}")
        if note is not None:
            note.append(sentence)
        if warn:
            warnings.warn(sentence, UserWarning, stacklevel=2)
    return tuple(records)


def generic_case(
    net,  # noqa: ANN001 - pandapowerNet
    name: str,
    damping_pu: float = 1.0,
    known: Sequence[MachineRecord] = (),
    warn: bool = True,
) -> Case:
    """A case from a pandapower net with generic machine data (:func:`generic_machine_records`).

    Parameters
    ----------
    net : pandapowerNet
        The network with its dispatch.
    name : str
        Case name.
    damping_pu : float
        Uniform D, pu power per pu speed on each machine's base.
    known : sequence of MachineRecord
        Machines with real data.
    warn : bool
        Warn about the defaulted machines.
    """
    from toolkit.importers.pandapower_net import from_pandapower

    notes: list[str] = []
    records = generic_machine_records(net, known=known, warn=warn, note=notes)
    case = from_pandapower(net, records, name=name, damping_pu=damping_pu,
                           description=f"{name} with generic classical machine data "
                                       "(toolkit.importers.generic_machines)")
    return replace(case, net=case.__dict__["_net"], notes=case.notes + tuple(notes))


def load_pandapower_case(name: str, damping_pu: float = 1.0, warn: bool = True) -> Case:
    """A case of ``pandapower.networks`` by name (``case2869pegase``) with generic machines.

    Parameters
    ----------
    name : str
        A function of ``pandapower.networks`` returning a net.
    damping_pu : float
        Uniform D, pu on each machine's base.
    warn : bool
        Warn about the defaulted machines.

    Raises
    ------
    InputError
        For a name ``pandapower.networks`` does not have.
    """
    import pandapower.networks as networks

    from toolkit.errors import InputError

    builder = getattr(networks, name, None)
    if builder is None or not callable(builder):
        raise InputError(f"pandapower.networks has no case {name!r}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        net = builder()
    return generic_case(net, name, damping_pu=damping_pu, warn=warn)
