"""The controller a certificate certifies, as simulation parameters, and the bounds a run reached.

A certificate (version 3) states per controlled machine the constants of the adaptive controller
it certifies: ``k1``, ``k2``, ``epsilon``, ``beta``, ``C_max`` and the adaptive states when the
run starts (``transient.C_hat_start``, ``transient.dP_hat_start``, at t = 0). A robust
certificate holds one member certificate per contingency, all with one common controller.
:func:`certified_controller` turns either into the parameters of
:func:`toolkit.simulation.simulate` (``k1``, ``k2``, ``epsilon``, ``beta``, ``c_max``,
``c_hat0``, ``dp_hat0``: one float per controlled machine in case order, each the float whose
exact value the certificate holds), :meth:`CertifiedController.check_case` refuses a case that is
not the certificate's (name, controlled machine buses, data fingerprint), and
:func:`bound_report` measures how close a simulated trajectory came to each certified bound for
``t >= t0`` (the certificate's clearing time):

- ``x1``: ``|delta_i^d - delta_i| / x1_max_i`` (rad);
- ``x2``: ``|omega_i| / x2_max_i`` (rad/s; ``x2 = -omega``);
- ``pm_deviation``: ``|P_mi - P_mi^d| / pm_deviation_max_i`` (pu);
- ``pair_excursion`` (regional certificates): ``max_ij |delta_ij - delta_ij^r| / Theta`` over
  the network's nodes (an infinite bus does not move).

A ratio above 1 means that the trajectory left a certified bound. That contradicts the
certificate only when the run is the certified one (:attr:`BoundReport.covered`): the certified
scenario, the adaptive control on the classical model, the certificate's constants and no P_m
limits (the certificate does not model them; the simulation has them on by default).

Nothing heavy is imported with the module (numpy and the case tools are imported by the
functions that need them).

Examples
--------
>>> from fractions import Fraction
>>> _ratio(0.5, Fraction(2))
0.25
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING

from toolkit.errors import InputError
from toolkit.verifier.schema import CaseInfo, Certificate, RobustCertificate

if TYPE_CHECKING:
    from toolkit.cases.case import Case
    from toolkit.simulation.trajectory import Trajectory

__all__ = ["CERTIFIED_PARAMETERS", "BoundRatio", "BoundReport", "CertifiedController",
           "bound_report", "certified_controller", "load_certified_controller"]

CERTIFIED_PARAMETERS = ("k1", "k2", "epsilon", "beta", "c_max", "c_hat0", "dp_hat0")
"""The controller parameters (:data:`toolkit.model.parameters.CONTROLLER_PARAMETERS`) a
certificate fixes; the others (``pm_min``, ``pm_max_ratio``, ``k_stab``) keep their defaults."""

#: where each certified parameter is in a machine's section of a certificate
_FIELDS = {"k1": ("k1",), "k2": ("k2",), "epsilon": ("epsilon",), "beta": ("beta",),
           "c_max": ("C_max",), "c_hat0": ("transient", "C_hat_start"),
           "dp_hat0": ("transient", "dP_hat_start")}


def _field(machine: object, path: tuple[str, ...]) -> Fraction:
    value = machine
    for name in path:
        value = getattr(value, name)
    return value  # type: ignore[return-value]


@dataclass(frozen=True)
class CertifiedController:
    """The controller of a certificate or a robust certificate.

    Attributes
    ----------
    source : str
        Where it was read from (a file name), for messages.
    robust : bool
        Whether it is a robust certificate.
    case : CaseInfo
        The certificate's case section (name, fingerprint, machine buses, ...).
    buses : tuple of int
        Buses of the controlled machines, case order.
    parameters : dict of str to tuple of float
        :data:`CERTIFIED_PARAMETERS`, one float per controlled machine.
    members : tuple of (str or None, Certificate)
        The certified scenario and its certificate: one pair for a certificate, one per member
        (contingency) for a robust certificate.
    holds : bool
        The file's own ``holds`` flag (not re-verified here: ``grac verify`` does that).
    """

    source: str
    robust: bool
    case: CaseInfo
    buses: tuple[int, ...]
    parameters: Mapping[str, tuple[float, ...]]
    members: tuple[tuple[str | None, Certificate], ...]
    holds: bool

    @property
    def scenarios(self) -> tuple[str | None, ...]:
        """The certified scenarios (None: the undisturbed network)."""
        return tuple(name for name, _ in self.members)

    def default_scenario(self) -> str | None:
        """The scenario to simulate when none is given: the certificate's (None when it has none,
        and for a robust certificate of more than one contingency)."""
        return self.members[0][0] if len(self.members) == 1 else None

    def with_overrides(self, overrides: Mapping[str, object]
                       ) -> tuple[dict[str, object], tuple[str, ...]]:
        """The parameters with explicit values put over the certificate's, and which changed.

        Explicit values take precedence; a parameter counts as overridden when its value differs
        from the certificate's (the same value given again does not).
        """
        import numpy as np

        merged: dict[str, object] = {name: np.array(values)
                                     for name, values in self.parameters.items()}
        changed = []
        for name, value in overrides.items():
            if name in self.parameters:
                given = np.broadcast_to(np.asarray(value, dtype=float), (len(self.buses),)) \
                    if np.ndim(value) == 0 else np.asarray(value, dtype=float)
                if given.shape != merged[name].shape or not np.array_equal(given, merged[name]):
                    changed.append(name)
            merged[name] = value
        return merged, tuple(changed)

    def check_case(self, case: Case) -> None:
        """Raise :class:`InputError` (one sentence) unless ``case`` is the certificate's case.

        Compared: the name, the buses of all machines and of the controlled ones (case order),
        and the data fingerprint (:func:`toolkit.cases.fingerprint.fingerprint`: machine data,
        damping and network tables), in that order.
        """
        from toolkit.cases.fingerprint import fingerprint

        name = self.case.name
        if case.name != name:
            raise InputError(f"{self.source} certifies case {name!r}, not case {case.name!r}")
        controlled = tuple(m.bus for m, dynamic in zip(case.machines, case.dynamic, strict=True)
                           if dynamic)
        if tuple(self.case.buses) != tuple(case.buses) or self.buses != controlled:
            raise InputError(
                f"{self.source} certifies controlled machines at buses "
                f"{', '.join(map(str, self.buses))}, but case {case.name!r} controls the "
                f"machines at buses {', '.join(map(str, controlled))}")
        ours = fingerprint(case)
        if ours != self.case.fingerprint:
            raise InputError(
                f"{self.source} was made from other data of case {name!r} (fingerprint "
                f"{self.case.fingerprint[:19]}... against the case's {ours[:19]}...: other "
                "machine data, damping or network)")

    def member_for(self, events: Sequence[object], case: Case) -> Certificate | None:
        """The member certificate whose scenario has exactly these events, if any.

        A certificate with no scenario matches a run with no events. For a (non-robust)
        certificate of another disturbance, None.
        """
        for name, certificate in self.members:
            expected = () if name is None else tuple(case.scenario(name).events)
            if tuple(events) == expected:
                return certificate
        return None


def _machine_values(certificate: Certificate) -> dict[str, list[Fraction]]:
    return {name: [_field(m, path) for m in certificate.machines]
            for name, path in _FIELDS.items()}


def certified_controller(certificate: Certificate | RobustCertificate,
                         source: str = "the certificate") -> CertifiedController:
    """The controller parameters of a certificate or of a robust certificate.

    Raises
    ------
    InputError
        For a certificate without machines, a robust certificate without members, or one
        whose members do not share one controller.
    """
    if isinstance(certificate, RobustCertificate):
        members = tuple((m.certificate.network.scenario, m.certificate)
                        for m in certificate.members)
        if not members:
            raise InputError(f"{source} is a robust certificate without members")
    else:
        members = ((certificate.network.scenario, certificate),)
    first = members[0][1]
    if not first.machines:
        raise InputError(f"{source} certifies no machine")
    values = _machine_values(first)
    buses = tuple(m.bus for m in first.machines)
    for name, member in members[1:]:
        other = _machine_values(member)
        if [(m.bus, m.unit) for m in member.machines] != [(m.bus, m.unit)
                                                           for m in first.machines]:
            raise InputError(f"{source}: member {name!r} certifies other machines than the "
                             "first member")
        for key, exact in values.items():
            if other[key] != exact:
                raise InputError(f"{source}: member {name!r} has another {key} than the first "
                                 "member (a robust certificate has one common controller)")
    parameters = {key: tuple(float(v) for v in exact) for key, exact in values.items()}
    return CertifiedController(
        source=source, robust=isinstance(certificate, RobustCertificate),
        case=certificate.case, buses=buses, parameters=parameters, members=members,
        holds=bool(certificate.holds),
    )


def load_certified_controller(path: str | Path) -> CertifiedController:
    """Read a certificate or a robust certificate with the trusted reader and take its controller.

    Raises
    ------
    InputError
        For a file the reader refuses (:func:`toolkit.verifier.reading.read_any_certificate`) and
        as :func:`certified_controller`.
    """
    from toolkit.verifier.reading import read_any_certificate

    return certified_controller(read_any_certificate(path), source=str(path))


@dataclass(frozen=True)
class BoundRatio:
    """The largest ratio of one certified bound reached by a run, and where.

    Attributes
    ----------
    name : str
        ``x1``, ``x2``, ``pm_deviation`` or ``pair_excursion``.
    unit : str
        Unit of ``value`` and ``bound``.
    ratio : float or None
        ``value / bound`` (None when the bound is 0 or the run has no sample after t0).
    bus : int or None
        The machine attaining it (``x1``, ``x2``, ``pm_deviation``).
    machine : int or None
        Its machine number.
    pair : tuple of int or None
        The two buses (``pair_excursion``).
    t : float or None
        Time of the sample, s.
    value : float or None
        The quantity there (absolute value).
    bound : float
        The certified bound of that machine (or Theta, rad).
    """

    name: str
    unit: str
    ratio: float | None
    bus: int | None = None
    machine: int | None = None
    pair: tuple[int, int] | None = None
    t: float | None = None
    value: float | None = None
    bound: float = math.nan

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {"ratio": self.ratio, "bus": self.bus, "machine": self.machine,
                "pair": list(self.pair) if self.pair else None, "t": self.t,
                "value": self.value, "bound": self.bound, "unit": self.unit}


#: what each bound is, for tables
BOUND_QUANTITIES = {
    "x1": "|x1| angle error",
    "x2": "|x2| speed",
    "pm_deviation": "|Pm - Pm^d|",
    "pair_excursion": "pair excursion",
}


@dataclass(frozen=True)
class BoundReport:
    """How close a run came to each certified bound for t >= t0.

    Attributes
    ----------
    source : str
        The certificate file.
    member : str or None
        For a robust certificate, the contingency whose member certificate was used.
    scenario : str or None
        The certified scenario of the certificate used (None: the undisturbed network, or no
        member of a robust certificate matches the run).
    t0 : float or None
        The certificate's clearing time, s (bounds hold for t >= t0).
    limits : bool
        Whether the run had the P_m limits on.
    holds : bool
        The certificate's own ``holds`` flag.
    covered : bool
        Whether the run is the certified one (see :attr:`reasons`).
    reasons : tuple of str
        Why it is not (empty when covered).
    bounds : dict of str to BoundRatio
        ``x1``, ``x2``, ``pm_deviation`` and, for a regional certificate, ``pair_excursion``.
    machines : list of dict
        Per controlled machine: ``bus``, ``machine`` and the largest ratio of each bound.
    """

    source: str
    member: str | None
    scenario: str | None
    t0: float | None
    limits: bool
    holds: bool
    covered: bool
    reasons: tuple[str, ...]
    bounds: Mapping[str, BoundRatio] = field(default_factory=dict)
    machines: tuple[dict, ...] = ()

    @property
    def exceeded(self) -> tuple[str, ...]:
        """Names of the bounds whose largest ratio is above 1."""
        return tuple(name for name, b in self.bounds.items()
                     if b.ratio is not None and b.ratio > 1)

    @property
    def within(self) -> bool | None:
        """Every ratio at most 1 (None when nothing was measured)."""
        measured = [b.ratio for b in self.bounds.values() if b.ratio is not None]
        return None if not measured else all(r <= 1 for r in measured)

    def as_dict(self) -> dict:
        """JSON-ready (the ``certified_bounds`` field of ``grac simulate --json``)."""
        return {
            "certificate": self.source, "member": self.member, "scenario": self.scenario,
            "t0": self.t0, "limits": self.limits, "holds": self.holds,
            "covered": self.covered, "reasons": list(self.reasons),
            "within": self.within, "exceeded": list(self.exceeded),
            "bounds": {name: b.as_dict() for name, b in self.bounds.items()},
            "machines": list(self.machines),
        }


def _ratio(value: float, bound: Fraction | float) -> float | None:
    bound = float(bound)
    return value / bound if bound > 0 else None


def bound_report(controller: CertifiedController, trajectory: Trajectory, case: Case, *,
                 limits: bool, overridden: Sequence[str] = ()) -> BoundReport:
    """The largest ratio of each certified bound reached by a trajectory for t >= t0.

    Parameters
    ----------
    controller : CertifiedController
        The certificate (:func:`load_certified_controller`).
    trajectory : Trajectory
        A run on ``case`` (its events, control and model are read).
    case : Case
        The case (the certificate's, :meth:`CertifiedController.check_case`).
    limits : bool
        Whether the run had the P_m limits on.
    overridden : sequence of str
        Controller parameters the run took from elsewhere than the certificate.

    Returns
    -------
    BoundReport
        For a certificate, against its bounds (whatever the run's disturbance; ``covered`` says
        whether it is the certified one); for a robust certificate, against the member whose
        scenario is the run's disturbance (no bounds when none is).
    """
    import numpy as np

    certificate = controller.member_for(trajectory.events, case)
    disturbance_matches = certificate is not None
    if certificate is None and not controller.robust:
        certificate = controller.members[0][1]
    reasons = []
    if not controller.holds:
        reasons.append("the certificate's own holds flag is false")
    if not disturbance_matches:
        certified = ", ".join("no disturbance" if s is None else s
                              for s in controller.scenarios[:3])
        more = f" and {len(controller.scenarios) - 3} more" if len(controller.scenarios) > 3 \
            else ""
        reasons.append(f"the run's disturbance is not the certified one ({certified}{more})")
    if trajectory.control != "adaptive":
        reasons.append(f"the run's control is {trajectory.control}, the certificate's the "
                       "adaptive control")
    if trajectory.model != "classical":
        reasons.append(f"the run's model is {trajectory.model}, the certificate's the classical "
                       "model")
    if limits:
        reasons.append("the P_m limits are on; the certificate does not model them")
    if overridden:
        reasons.append("controller options replace the certificate's "
                       + ", ".join(overridden))
    if certificate is None:
        return BoundReport(controller.source, None, None, None, limits, controller.holds,
                           False, tuple(reasons))
    member = certificate.network.scenario if controller.robust else None
    machines = certificate.machines
    t0 = float(machines[0].transient.t0)
    after = trajectory.t >= t0 - 1e-9 * max(1.0, t0)
    times = trajectory.t[after]
    if not times.size:
        reasons.append(f"the run ends before the certificate's t0 = {t0:g} s")
    network = certificate.network
    per_machine: list[dict] = []
    best: dict[str, BoundRatio] = {}
    quantities = (("x1", "rad", "x1_max"), ("x2", "rad/s", "x2_max"),
                  ("pm_deviation", "pu", "pm_deviation_max"))
    # several units on one bus share a bus number: the node (case order) names the machine
    several = bool(network.units) and tuple(trajectory.buses) == tuple(network.buses)
    for m in machines:
        column = m.index if several else trajectory.column(m.bus)
        node = m.index if several else network.buses.index(m.bus)
        series = {
            "x1": np.abs(float(network.delta_ref[node]) - trajectory.delta[after, column]),
            "x2": np.abs(trajectory.omega[after, column]),
            "pm_deviation": np.abs(trajectory.pm[after, column] - float(m.pm_d)),
        }
        row: dict = {"bus": m.bus, "machine": m.machine}
        for name, unit, bound_field in quantities:
            bound = getattr(m.transient, bound_field)
            values = series[name]
            if not values.size:
                row[name] = None
                continue
            k = int(np.argmax(values))
            ratio = _ratio(float(values[k]), bound)
            row[name] = ratio
            current = best.get(name)
            if current is None or (ratio is not None and (current.ratio is None
                                                          or ratio > current.ratio)):
                best[name] = BoundRatio(name, unit, ratio, bus=m.bus, machine=m.machine,
                                        t=float(times[k]), value=float(values[k]),
                                        bound=float(bound))
        per_machine.append(row)
    for name, unit, _ in quantities:
        best.setdefault(name, BoundRatio(name, unit, None))
    if network.theta_deg is not None:
        theta = float(network.theta_deg) * math.pi / 180.0
        columns = (list(range(len(network.buses))) if several
                   else [trajectory.column(b) for b in network.buses])
        reference = np.array([float(v) for v in network.delta_ref])
        excursion = trajectory.delta[np.ix_(after, columns)] - reference
        if excursion.size:
            hi, lo = np.argmax(excursion, axis=1), np.argmin(excursion, axis=1)
            spread = excursion[np.arange(len(hi)), hi] - excursion[np.arange(len(lo)), lo]
            k = int(np.argmax(spread))
            pair = (int(network.buses[hi[k]]), int(network.buses[lo[k]]))
            best["pair_excursion"] = BoundRatio(
                "pair_excursion", "rad", _ratio(float(spread[k]), theta), pair=pair,
                t=float(times[k]), value=float(spread[k]), bound=theta)
        else:
            best["pair_excursion"] = BoundRatio("pair_excursion", "rad", None, bound=theta)
    return BoundReport(
        source=controller.source, member=member, scenario=network.scenario, t0=t0,
        limits=limits, holds=controller.holds, covered=not reasons, reasons=tuple(reasons),
        bounds=best, machines=tuple(per_machine),
    )
