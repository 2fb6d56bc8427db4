"""The certificate file formats (version 4, robust version 2): strict pydantic models, no code run.

Part of the trusted base (:mod:`toolkit.verifier`). Every field is required (a missing field makes
the file malformed) except a certificate's informational ``warnings`` (implausible data, one
sentence each; empty when absent, so that files written before it still read) and the unit
numbers of machines sharing a bus (a machine's ``unit``, the ``units`` of the case and network
sections: 1 when absent and left out of the JSON when 1, so single-unit files are unchanged), no
unknown field is allowed and nothing is coerced (strict mode: ``"30"`` is not a bus number,
``0.0`` not an index, ``true`` not a version). Numbers are exact rationals
(:data:`toolkit.verifier.numbers.Exact`). Matrices are lists of rows. Units: rad, s and pu of the
system base unless a field name says ``_pu`` (machine base) or ``_deg``.

Reading a file (size, depth, digits and duplicate keys limited before validation) is
:func:`toolkit.verifier.reading.parse_certificate`. The JSON schema itself is generated from this
model (:func:`json_schema`) and documented in the docs.

Version 2 (grac 0.2): case data at their floats' exact binary values, the reference powers'
error bounds (``P_ref_error``), the adaptive states before the disturbance (``C_hat_start``,
``dP_hat_start``).

Version 3 (grac 0.3): a certificate cites only proof obligations that are proved or corrected
(statuses computed from checked counterexamples, :mod:`toolkit.symbolic.obligation`), and the
condition on the damping range no longer requires ``D + d_lo > 0`` (the proof does not need it).

Version 4 (grac 0.4): an optional certified region for the loop with its P_m limits
(:class:`SaturatedRegion`, ``region``; ``null`` without): level sets of the Lyapunov functions
on which the demanded P_m stays strictly inside the limits and every angle difference inside the
regional bound's Theta. Older files are refused with a sentence: make them again.

A *robust* certificate (:class:`RobustCertificate`, ``grac-robust-certificate`` version 2) holds
one version-4 certificate per contingency of a study, all with the same controller (gains,
damping range, epsilon, beta, C_max, adaptive states before the disturbance), and a per-machine
summary: ``C_robust``, the largest C_i over the members, and the contingency attaining it.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from toolkit.verifier.numbers import Exact

SCHEMA_NAME = "grac-certificate"
SCHEMA_VERSION = 4
ROBUST_SCHEMA_NAME = "grac-robust-certificate"
ROBUST_SCHEMA_VERSION = 2


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


def _first_unit(unit: int) -> bool:
    return unit == 1


def _no_units(units: list[int]) -> bool:
    return not units


#: a machine's unit number at its bus (1, 2, ...): optional, 1 when absent and left out of the
#: JSON when 1, so single-unit certificates read and write as before
Unit = Annotated[int, Field(default=1, ge=1, exclude_if=_first_unit)]
#: every node's unit number, parallel to ``buses``; empty (absent from the JSON) when every unit
#: is 1
Units = Annotated[list[Annotated[int, Field(ge=1)]],
                  Field(default_factory=list, exclude_if=_no_units)]


def node_units(buses: list[int], units: list[int]) -> list[int]:
    """Each node's unit number: ``units``, or 1 for every node when it is empty."""
    return list(units) if units else [1] * len(buses)


def machine_label(bus: int, unit: int) -> str:
    """A machine's name in messages: ``"23"``, or ``"23#2"`` for unit 2 of bus 23."""
    return str(bus) if unit == 1 else f"{bus}#{unit}"


class Condition(_Strict):
    """One checked condition: its name, whether it passed, and the numbers behind it."""

    name: str
    passed: bool
    detail: str


class ObligationStatus(_Strict):
    """A proof obligation the certificate relies on and its status in ``grac proofs``."""

    id: str
    status: Literal["proved", "corrected"]  # claims.CITABLE_STATUSES: nothing else is citable


class CaseInfo(_Strict):
    """The case: name, data fingerprint, machine buses (case order), bases and damping.

    ``units`` (optional) numbers the machines of a bus with several (1, 2, ...), parallel to
    ``buses``; absent when every machine is unit 1.
    """

    name: str
    fingerprint: str
    buses: list[int]
    units: Units
    base_mva: Exact
    f_hz: Exact
    damping_pu: list[Exact]


class NetworkData(_Strict):
    """The reduced network the bounds are about, and the reference state.

    ``G``, ``B`` (pu) index the nodes like ``buses`` (with ``units``, optional, the unit number
    of each node's machine at its bus, absent when every unit is 1); ``E_ref`` (pu) and
    ``delta_ref`` (rad) are the reference (desired) state; EMFs range over ``[E_min, E_max]``
    (pu); ``fixed`` nodes are infinite buses. ``P_ref`` and ``Q_ref`` (pu) are every node's
    active and reactive power at the reference state, recomputed by the verifier with rational
    cosines and sines (they tie every entry of G and B to a check); the true values are within
    ``P_ref_error`` (pu) of them.
    """

    state: str
    scenario: str | None
    buses: list[int]
    units: Units
    G: list[list[Exact]]
    B: list[list[Exact]]
    E_ref: list[Exact]
    delta_ref: list[Exact]
    E_min: list[Exact]
    E_max: list[Exact]
    fixed: list[bool]
    emf_band: Exact
    theta_deg: Exact | None
    P_ref: list[Exact]
    Q_ref: list[Exact]
    P_ref_error: list[Exact]


class ExactEvidence(_Strict):
    """Evidence of the closed-form global bound: the range of P_ei bounded outward exactly.

    ``P_max_upper`` and ``P_min_lower`` (pu) bound the range of P_ei over all angles and the EMF
    box, computed with square roots rounded outward; ``C = max(P_max_upper - P_ref,
    P_ref - P_min_lower)``.
    """

    method: Literal["exact"]
    P_min_lower: Exact
    P_max_upper: Exact


class SideEvidence(_Strict):
    """One side of a regional SDP bound: dual multipliers and a feasible state.

    ``bound`` (pu) is ``sum_k lambda_k c_k`` for the upper side (``max P_ei <= bound``) and minus
    that for the lower side (``min P_ei >= bound``). ``feasible_E`` (pu) and ``feasible_delta``
    (rad) satisfy the region's constraints; ``feasible_value`` is P_ei there (pu).
    """

    multipliers: list[Exact]
    bound: Exact
    feasible_E: list[Exact]
    feasible_delta: list[Exact]
    feasible_value: Exact


class RegionalEvidence(_Strict):
    """Evidence of a regional bound (|delta_ij - delta_ij^r| <= Theta): two dual certificates."""

    method: Literal["sdp"]
    upper: SideEvidence
    lower: SideEvidence
    C_lower: Exact


class WindowSide(_Strict):
    """One side of a window bound: the bound and a feasible state that comes close to it.

    ``bound`` (pu) is the largest of ``interval_bounds`` for the upper side (``max P_ei <=
    bound``) and the smallest for the lower side; ``interval_bounds[k]`` bounds ``P_ei`` over the
    states whose window lies in interval ``k`` of the partition. ``feasible_E`` (pu) and
    ``feasible_delta`` (rad) satisfy the region's constraints; ``feasible_value`` is P_ei there.
    """

    interval_bounds: list[Exact]
    bound: Exact
    feasible_E: list[Exact]
    feasible_delta: list[Exact]
    feasible_value: Exact


class WindowEvidence(_Strict):
    """Evidence of a regional bound by the window partition (:mod:`toolkit.verifier.window`).

    ``breakpoints`` (rad) are the interior points of the partition of ``[-Theta, 0]`` of the
    window position.
    """

    method: Literal["window"]
    breakpoints: list[Exact]
    upper: WindowSide
    lower: WindowSide
    C_lower: Exact


class Bound(_Strict):
    """The bound C_i >= |f_i| with its method and evidence."""

    C: Exact
    evidence: ExactEvidence | RegionalEvidence | WindowEvidence = Field(discriminator="method")


class Transient(_Strict):
    """The certified transient bound from the post-fault initial state.

    ``V0 >= 1/2 x0^T P x0 + 1/2 (C_hat0 - C)^2 + 1/2 (dP_hat0 - dP_m)^2`` (the last term with
    ``dP_m``'s error bound) and ``V_bound = V0 + epsilon C_max / beta``; then |x1| <= x1_max (rad),
    |x2| <= x2_max (rad/s) and |P_m - P_m^d| <= pm_deviation_max (pu) for all t >= t0.
    ``C_hat_start`` and ``dP_hat_start`` are the adaptive states when the simulation of the
    fault-on period starts (t = 0; equal to ``C_hat0``, ``dP_hat0`` without a scenario).
    """

    source: str
    C_hat_start: Exact
    dP_hat_start: Exact
    t0: Exact
    x1_0: Exact
    x2_0: Exact
    C_hat0: Exact
    dP_hat0: Exact
    V0: Exact
    V_bound: Exact
    x1_max: Exact
    x2_max: Exact
    pm_deviation_max: Exact


class MachineCertificate(_Strict):
    """Everything certified for one machine (``unit``: its unit number at its bus, 1 if absent)."""

    machine: int
    bus: int
    unit: Unit
    index: int
    mva_base: Exact
    H_s: Exact
    M: Exact
    D: Exact
    M_over_D: Exact
    k1: Exact
    k2: Exact
    d_range_pu: list[Exact]
    d_lo: Exact
    d_hi: Exact
    epsilon: Exact
    beta: Exact
    pm_d: Exact
    P_ref: Exact
    dP_m: Exact
    bound: Bound
    C_max: Exact
    P: list[list[Exact]]
    Q_lo: list[list[Exact]]
    Q_hi: list[list[Exact]]
    v1_dissipation_rate: Exact
    paper_rate: Exact
    transient: Transient
    conditions: list[Condition]
    holds: bool

    @property
    def label(self) -> str:
        """The machine's name in messages: ``"23"``, or ``"23#2"`` for unit 2 of bus 23."""
        return machine_label(self.bus, self.unit)


class Regional(_Strict):
    """Self-consistency of a regional certificate: the certified angle bounds stay in the region.

    ``max_pair_excursion`` (rad) is the largest x1_max_i + x1_max_j over the pairs of controlled
    machines (plus the excursion of a fixed node, 0); the certificate is self-consistent when it is
    below Theta and the initial state is inside the region.
    """

    theta_deg: Exact
    max_pair_excursion: Exact
    initial_pair_excursion: Exact
    self_consistent: bool


class Options(_Strict):
    """How the certificate was made, in words (the numbers themselves are in the sections)."""

    gains: str
    k_max_pu: str
    scenario: str
    c_max: str


class RegionMachine(_Strict):
    """One machine's part of the certified region (:class:`SaturatedRegion`).

    With ``V_i = x^T P_i x / 2 + (C_hat - C_i)^2 / 2 + (dP_hat - dP_m)^2 / 2``: ``level`` is
    ``c_i`` of ``Omega = {V_j <= c_j for every j}``, ``entry_level = c_i - epsilon C_max / beta``
    the level a state at t0 must have; on Omega ``|x1| <= x1_radius`` (rad),
    ``|x2| <= x2_radius`` (rad/s), ``|C_hat - C_i|`` and ``|dP_hat - dP_m|`` at most
    ``adaptive_radius`` (pu), and the demanded P_m lies in ``[demand_low, demand_high]`` (pu),
    strictly inside ``[pm_min, pm_max]``. ``initial_inside``: the certificate's own initial
    state (section transient) has ``V_i(t0) <= entry_level``.
    """

    machine: int
    bus: int
    unit: Unit
    pm_min: Exact
    pm_max: Exact
    level: Exact
    entry_level: Exact
    x1_radius: Exact
    x2_radius: Exact
    adaptive_radius: Exact
    demand_low: Exact
    demand_high: Exact
    initial_inside: bool

    @property
    def label(self) -> str:
        """The machine's name in messages: ``"23"``, or ``"23#2"`` for unit 2 of bus 23."""
        return machine_label(self.bus, self.unit)


class SaturatedRegion(_Strict):
    """A certified region for the loop with its P_m limits ``pm_min <= P_m <= pm_max_ratio P_m^d``.

    ``max_pair_radius`` (rad) is the largest ``x1_radius_i + x1_radius_j`` over the pairs of
    controlled machines (a fixed node's radius is 0); ``conditions`` are its checks,
    recomputed by ``verify``; ``obligation`` the proof it relies on (``saturation-inside``).
    """

    claim: str
    pm_min: Exact
    pm_max_ratio: Exact
    obligation: ObligationStatus
    machines: list[RegionMachine]
    max_pair_radius: Exact
    conditions: list[Condition]
    holds: bool


class Certificate(_Strict):
    """A grac gain certificate, version 4."""

    schema_name: Literal["grac-certificate"]
    version: Literal[4]
    toolkit_version: str
    case: CaseInfo
    network: NetworkData
    options: Options
    assumptions: list[str]
    obligations: list[ObligationStatus]
    machines: list[MachineCertificate]
    regional: Regional | None
    region: SaturatedRegion | None
    holds: bool
    failures: list[str]
    #: implausible data found when the certificate was made (one sentence each, from
    #: toolkit.network.plausibility): informational, not a claim; the verifier checks nothing
    #: about them. Optional, so that version-4 files written before it still read.
    warnings: list[str] = Field(default_factory=list)

    def _repr_html_(self) -> str:
        """Every machine as an HTML table in a notebook (presentation only:
        :func:`toolkit.verifier.view.certificate_html`)."""
        from toolkit.verifier.view import certificate_html

        return certificate_html(self)


class RobustMachine(_Strict):
    """One controlled machine of a robust certificate: its controller and its worst member.

    ``k1``, ``k2`` and ``C_max`` (pu) are every member's; ``C_robust`` (pu) is the largest
    ``C_i`` of this machine over the members, attained first (in member order) by the member
    ``worst``; ``holds`` says that this machine's conditions pass in every member and
    ``C_max > C_robust``.
    """

    machine: int
    bus: int
    unit: Unit
    k1: Exact
    k2: Exact
    C_max: Exact
    C_robust: Exact
    worst: str
    holds: bool

    @property
    def label(self) -> str:
        """The machine's name in messages: ``"23"``, or ``"23#2"`` for unit 2 of bus 23."""
        return machine_label(self.bus, self.unit)


class RobustMember(_Strict):
    """One contingency of the study and the full certificate of its post-contingency network."""

    contingency: str
    certificate: Certificate


class RobustCertificate(_Strict):
    """One controller certified on every post-contingency network of a study, version 2.

    Each member is a complete version-4 certificate (``certificate.network.scenario`` is the
    member's ``contingency``); the file certifies exactly the contingencies it lists.
    """

    schema_name: Literal["grac-robust-certificate"]
    version: Literal[2]
    toolkit_version: str
    case: CaseInfo
    machines: list[RobustMachine]
    members: list[RobustMember]
    holds: bool
    failures: list[str]


def dump_certificate(certificate: Certificate | RobustCertificate) -> str:
    """The certificate as JSON text (exact numbers as decimals or ``p/q`` strings)."""
    return certificate.model_dump_json(indent=1) + "\n"


def json_schema(robust: bool = False) -> dict:
    """The JSON schema of the certificate format (or of the robust certificate's)."""
    return (RobustCertificate if robust else Certificate).model_json_schema()
