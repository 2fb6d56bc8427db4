"""Simulated and certified critical clearing times of one scenario, side by side.

- **Simulated** (:class:`~toolkit.simulation.clearing.ClearingTimeSearch`): bisection on the
  fault duration up to ``max_duration`` (2 s), multi-swing criterion; a fault still stable at
  ``max_duration`` reports ``max_duration`` and says so (``simulated_capped``).
- **Certified, adaptive** (``method = "region"``): the largest duration whose rigorous
  fault-on enclosure lies in the entry set of a region certificate of the post-fault network
  (:mod:`toolkit.certified_clearing.adaptive`), with the P_m limits; the region is certified
  for each Theta of a short list (or the one given) and the best is kept.
- **Certified, none** (``method = "closest-UEP TEF"``): the classical transient energy function
  with the closest unstable equilibrium point's energy as the critical level
  (:mod:`toolkit.certified_clearing.energy`), the enclosure's energy bound below it. With
  transfer conductances the TEF is the field's standard approximation, not a Lyapunov proof.

The certified duration is never above the simulated one for a sound method: the result says
when it is (``note``), which for the TEF baseline would show the approximation failing.
Cost: one CCT search (about 11 runs), plus per Theta one certificate (regional bounds,
O(K N²)) and a bisection of O(N²) enclosures; for the TEF one UEP search (O(N⁴)).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from toolkit.cases.case import Case
from toolkit.errors import InputError

__all__ = ["CCT_CONTROLS", "DEFAULT_THETAS_DEG", "CctResult", "certified_clearing",
           "certified_fault_duration"]

#: the controls the certified clearing time is defined for
CCT_CONTROLS = ("none", "adaptive")
#: the regions tried for the adaptive loop when none is given, degrees
DEFAULT_THETAS_DEG = (0.1, 0.25, 0.5, 1.0, 2.0)
#: bisection tolerance of the certified duration, s (each step costs one enclosure, O(N^2))
CERTIFIED_TOL = 1e-5


@dataclass(frozen=True)
class CctResult:
    """The simulated and the certified critical clearing time of one scenario.

    Attributes
    ----------
    case, scenario, control : str
        What was computed.
    cct_simulated_s : float
        Simulated critical fault duration, s (``max_duration`` when capped).
    cct_certified_s : float
        Certified fault duration, s (0 when nothing is certified).
    method : str
        ``region`` (adaptive) or ``closest-UEP TEF`` (none).
    machines_limiting : list of int
        Buses of the machines that limit the certified duration (the entry set's binding
        machines, or the advanced group of the closest UEP).
    simulated_capped : bool
        Still stable at ``max_duration``: the simulated CCT is at least that.
    simulated_limiting_machine : int or None
        Bus of the machine losing synchronism first just above the simulated CCT.
    theta_deg : float or None
        The region of the adaptive certificate used.
    note : str
        Why the certified duration is what it is.
    seconds : float
        Wall time, s.
    """

    case: str
    scenario: str
    control: str
    cct_simulated_s: float
    cct_certified_s: float
    method: str
    machines_limiting: list[int]
    simulated_capped: bool
    simulated_limiting_machine: int | None
    theta_deg: float | None
    note: str
    seconds: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def ratio(self) -> float | None:
        """``cct_certified_s / cct_simulated_s`` (None when the simulated CCT is 0)."""
        return None if self.cct_simulated_s <= 0 else self.cct_certified_s / self.cct_simulated_s

    def record(self) -> dict:
        """The JSON record: the contract fields first, then the ratio and the details."""
        return {
            "case": self.case, "scenario": self.scenario, "control": self.control,
            "cct_simulated_s": self.cct_simulated_s, "cct_certified_s": self.cct_certified_s,
            "method": self.method, "machines_limiting": list(self.machines_limiting),
            "ratio": self.ratio, "simulated_capped": self.simulated_capped,
            "simulated_limiting_machine": self.simulated_limiting_machine,
            "theta_deg": self.theta_deg, "note": self.note, "seconds": self.seconds,
        }


def _simulated(op, scenario, control: str, max_duration: float, tol: float,  # noqa: ANN001
               parameters: dict) -> tuple[float, bool, int | None]:
    from toolkit.simulation.clearing import ClearingTimeSearch

    engine = ClearingTimeSearch(op, control=control, max_duration=max_duration, tol=tol,
                                **parameters)
    result = engine.search(scenario)
    return float(result.cct_s), bool(result.stable_at_longest), result.limiting_bus


def _fault_on(op, scenario):  # noqa: ANN001, ANN202
    from toolkit.simulation.clearing import disturbance_of

    disturbance = disturbance_of(scenario)
    return op.reduce(disturbance.fault_on)


def certified_fault_duration(case: Case, op, scenario_name: str, control: str, *,  # noqa: ANN001
                             options=None, theta_deg: float | Sequence[float] | None = None,  # noqa: ANN001
                             max_duration: float = 2.0, tol: float = 1e-3,
                             pm_limits: tuple[float, float] = (0.0, 1.05),
                             obligations: list | None = None,
                             ) -> tuple[float, list[int], str, float | None, dict]:
    """The certified fault duration of one scenario and how it was obtained.

    ``op`` is the case's operating point; ``theta_deg`` one region, several (the best is
    kept) or None for :data:`DEFAULT_THETAS_DEG`; ``obligations`` the proof statuses (read
    from the proof cache when omitted). Returns ``(duration_s, limiting_buses, note,
    theta_deg, simulation_parameters)``: the last are the closed-loop parameters of the
    certified controller (empty for ``none``).
    """
    if control not in CCT_CONTROLS:
        raise InputError(f"the certified clearing time is defined for the controls "
                         f"{', '.join(CCT_CONTROLS)} (got {control!r})")
    fault_on = _fault_on(op, case.scenario(scenario_name))
    dynamic = np.asarray(case.dynamic, dtype=bool)
    M = np.asarray(case.M, dtype=float)
    if control == "none":
        return _tef(op, scenario_name, fault_on, dynamic, M, max_duration, tol)
    thetas = DEFAULT_THETAS_DEG if theta_deg is None else (
        (float(theta_deg),) if np.isscalar(theta_deg) else tuple(float(t) for t in theta_deg))
    return _region(case, op, scenario_name, fault_on, dynamic, M, options, thetas,
                   max_duration, tol, pm_limits, obligations)


def certified_clearing(case: Case, scenario_name: str, control: str, *,
                       options=None, theta_deg: float | None = None,  # noqa: ANN001
                       max_duration: float = 2.0, tol: float = 1e-3,
                       pm_limits: tuple[float, float] = (0.0, 1.05),
                       simulate: bool = True) -> CctResult:
    """The simulated and certified critical clearing times of a scenario.

    Parameters
    ----------
    case : Case
        The case.
    scenario_name : str
        A scenario with one fault and its clearing (trips move with the clearing).
    control : str
        ``none`` or ``adaptive``.
    options : CertifyOptions, optional
        The adaptive controller (gains, epsilon, beta, C_max, C_hat(t0), dP_hat(t0)); the
        certificate's defaults when omitted. Its scenario and region are set here.
    theta_deg : float, optional
        The region of the adaptive certificate, degrees; the best of
        :data:`DEFAULT_THETAS_DEG` when omitted.
    max_duration : float
        Longest fault duration, s.
    tol : float
        Bisection tolerance of both searches, s.
    pm_limits : tuple of float
        ``(pm_min, pm_max_ratio)``: the P_m limits of the adaptive loop (simulated and
        certified).
    simulate : bool
        False skips the simulated search (``cct_simulated_s`` is then NaN).

    Returns
    -------
    CctResult
    """
    from toolkit.network.operating_point import operating_point

    if control not in CCT_CONTROLS:
        raise InputError(f"the certified clearing time is defined for the controls "
                         f"{', '.join(CCT_CONTROLS)} (got {control!r})")
    if not (np.isfinite(max_duration) and max_duration > 0):
        raise InputError(f"the longest fault duration must be positive (got {max_duration})")
    started = time.perf_counter()
    op = operating_point(case)
    scenario = case.scenario(scenario_name)
    certified, limiting, note, theta, parameters = certified_fault_duration(
        case, op, scenario_name, control, options=options, theta_deg=theta_deg,
        max_duration=max_duration, tol=tol, pm_limits=pm_limits)
    if simulate:
        simulated, capped, sim_bus = _simulated(op, scenario, control, max_duration, tol,
                                                parameters)
    else:
        simulated, capped, sim_bus = float("nan"), False, None
    if simulate and certified > simulated + tol:
        note += (f"; the certified duration exceeds the simulated one by "
                 f"{certified - simulated:.3g} s: the method's assumptions fail here")
    if capped:
        note += f"; still stable when cleared after {max_duration:g} s (simulated CCT >= that)"
    return CctResult(case.name, scenario_name, control, simulated, certified,
                     "closest-UEP TEF" if control == "none" else "region", limiting, capped,
                     sim_bus, theta, note, time.perf_counter() - started)


def _tube(op, fault_on, dynamic, M, pm_lo, pm_hi):  # noqa: ANN001, ANN202
    from toolkit.certified_clearing.enclosure import TubeSystem

    case = op.case
    return TubeSystem(fault_on.G, fault_on.B, np.asarray(op.E, dtype=float),
                      np.asarray(op.delta0, dtype=float), dynamic, M[dynamic],
                      np.asarray(case.D, dtype=float)[dynamic], pm_lo, pm_hi,
                      np.asarray(case.M_over_D(), dtype=float)[dynamic])


def _tef(op, scenario_name, fault_on, dynamic, M, max_duration, tol):  # noqa: ANN001, ANN202
    from toolkit.certified_clearing.enclosure import largest_certified
    from toolkit.certified_clearing.energy import energy_baseline_of

    baseline = energy_baseline_of(op, scenario_name)
    pm = np.asarray(op.Pm0, dtype=float)[dynamic]
    system = _tube(op, fault_on, dynamic, M, pm, pm)

    inertia = M[dynamic]

    def accept(box) -> bool:  # noqa: ANN001
        # the kinetic part 1/2 sum M (omega - omega_coi)^2 is bounded both by the speeds and by
        # the speeds relative to the centre of inertia (whose interval is the weighted mean's)
        speed = np.maximum(np.abs(box.omega_lo), np.abs(box.omega_hi))
        coi_lo = float(inertia @ box.omega_lo) / float(inertia.sum())
        coi_hi = float(inertia @ box.omega_hi) / float(inertia.sum())
        relative = np.maximum(np.abs(box.omega_lo - coi_hi), np.abs(box.omega_hi - coi_lo))
        relative = relative * (1 + 1e-9) + 1e-15
        bound = baseline.energy_upper_bound(box.delta_lo, box.delta_hi, speed)
        if not bool(np.all(dynamic)):  # fixed machines: no centre of inertia in W
            return bound < baseline.critical_energy
        bound = min(bound, baseline.energy_upper_bound(box.delta_lo, box.delta_hi, relative))
        return bound < baseline.critical_energy

    certified, _ = largest_certified(system, accept, max_duration, tol=min(tol, CERTIFIED_TOL))
    note = (f"critical energy {baseline.critical_energy:.6g} at the closest of "
            f"{baseline.candidates} type-1 UEPs found")
    return certified, list(baseline.advanced), note, None, {}


def _region(case, op, scenario_name, fault_on, dynamic, M, options, thetas,  # noqa: ANN001, ANN202, PLR0913
            max_duration, tol, pm_limits, obligations):
    from toolkit.certificates.build import CertifyOptions, certify, proof_obligations
    from toolkit.certified_clearing.adaptive import certified_duration

    options = options or CertifyOptions()
    obligations = proof_obligations() if obligations is None else list(obligations)
    best = None
    for theta in thetas:
        cert = certify(case, replace(options, scenario=scenario_name, theta_deg=theta,
                                     pm_limits=pm_limits), obligations=obligations)
        pm_d = np.array([float(m.pm_d) for m in cert.machines])
        system = _tube(op, fault_on, dynamic, M, np.full(pm_d.size, float(pm_limits[0])),
                       float(pm_limits[1]) * pm_d)
        tau, above = certified_duration(cert, system, max_duration,
                                        tol=min(tol, CERTIFIED_TOL))
        key = (cert.region.holds, tau)
        if best is None or key > best[0]:
            best = (key, tau, above, cert, theta)
    _, tau, above, cert, theta = best
    zero_outside = tau == 0 and cert.region.holds and above.ratio.max() > 1 and \
        bool(np.all(np.isfinite(above.ratio)))
    buses = [m.bus for m in cert.machines]
    if not cert.region.holds:
        failed = [c for c in cert.region.conditions if not c.passed]
        note = f"no region holds (Theta = {theta:g} deg): {failed[0].name}: {failed[0].detail}"
        limiting = sorted({int(c.name.split("bus ")[1].split(":")[0]) for c in failed
                           if "bus " in c.name})
    else:
        order = np.argsort(-above.ratio)
        limiting = [int(buses[k]) for k in order if above.ratio[k] > 1] or \
            [int(buses[order[0]])]
        note = (f"region Theta = {theta:g} deg, entry levels "
                f"{min(float(m.entry_level) for m in cert.region.machines):.3g} to "
                f"{max(float(m.entry_level) for m in cert.region.machines):.3g}")
        if zero_outside:
            note += ("; the state at clearing is outside the entry set even for an "
                     "instantaneous clearing (the post-fault mismatch and the adaptive "
                     "errors alone exceed it)")
    parameters = _simulation_parameters(cert, pm_limits)
    return tau, limiting, note, theta, parameters


def _simulation_parameters(cert, pm_limits) -> dict:  # noqa: ANN001
    """The closed-loop parameters of the certified controller, for the simulated search."""
    machines = cert.machines
    return {
        "k1": np.array([float(m.k1) for m in machines]),
        "k2": np.array([float(m.k2) for m in machines]),
        "epsilon": np.array([float(m.epsilon) for m in machines]),
        "beta": np.array([float(m.beta) for m in machines]),
        "c_max": np.array([float(m.C_max) for m in machines]),
        "c_hat0": np.array([float(m.transient.C_hat_start) for m in machines]),
        "dp_hat0": np.array([float(m.transient.dP_hat_start) for m in machines]),
        "limits": True, "pm_min": float(pm_limits[0]), "pm_max_ratio": float(pm_limits[1]),
    }
