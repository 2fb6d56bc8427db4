"""Plausibility checks of a case's machine data and operating point: one sentence per warning.

Data that pass every validity check (finite, positive, a converged power flow) can still be
implausible for a real machine, and the results computed from them quietly meaningless: an
internal EMF of 23 pu (an x'_d on the wrong base), a machine at its steady-state limit, an open
loop that is unstable before any controller acts. :func:`plausibility_warnings` lists each such
finding as one sentence naming the machine by its bus. They are warnings, not errors: every
command still runs, prints them (``grac network``, ``eig``, ``gains``, ``certify``) and a
certificate records them (its ``warnings`` field, informational: the verifier neither reads
nor checks them).

The checks and their ranges (machine base unless said; typical values from Kundur, *Power
System Stability and Control*, tables 3.2 and 4.2):

- EMF: ``|E_i|`` above :data:`EMF_MAX_PU` (2 pu of the system base: about 1.0 to 1.5 pu at
  rated load, 2 pu would need a field far beyond any rating) or below :data:`EMF_MIN_PU`;
- load angle: the angle of ``E_i`` relative to the machine's terminal voltage (across
  ``r_a + j x'_d``) at or above :data:`LOAD_ANGLE_WARN_DEG` (80 degrees): the classical machine's
  steady-state limit is 90 degrees, where ``dP/d delta`` across its reactance vanishes;
- rotor angles ``delta0``: two internal nodes of the reduced network that are strongly coupled
  (``|Y_ij|`` at least :data:`STRONG_COUPLING` of the largest coupling of either node) with
  ``|delta_i - delta_j|`` at or above :data:`LOAD_ANGLE_WARN_DEG`: near 90 degrees (or beyond)
  the synchronising power ``E_i E_j |Y_ij| cos(...)`` of the pair vanishes (or changes sign);
  the worst pair is named;
- open loop: an eigenvalue of the linearised classical model without control (the intact
  network, :func:`toolkit.linear.structured.structured_state_matrix`) with a real part above
  the zero-mode tolerance (:func:`toolkit.modal.modes.zero_mode_tolerance`): the equilibrium is
  unstable before the controller acts (checked up to :data:`OPEN_LOOP_MAX_MACHINES` machines,
  beyond which the dense eigenvalue computation is too slow for a warning);
- inertia: ``H`` outside :data:`H_RANGE_S` (1 to 15 s on the machine's own base; a larger
  value usually is an equivalent of a whole system, or H on the system base given as machine
  base);
- transient reactance: ``x'_d`` outside :data:`XDP_RANGE_PU` (0.05 to 1 pu on the machine's
  own base; typical 0.15 to 0.5 pu).

Infinite buses are checked for their EMF only.

Examples
--------
>>> from toolkit.cases import load_case
>>> from toolkit.network.operating_point import operating_point
>>> plausibility_warnings(operating_point(load_case("smib")))
[]
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from toolkit.network.operating_point import OperatingPoint

__all__ = ["EMF_MAX_PU", "EMF_MIN_PU", "H_RANGE_S", "LOAD_ANGLE_WARN_DEG",
           "OPEN_LOOP_MAX_MACHINES", "STRONG_COUPLING", "XDP_RANGE_PU", "open_loop_unstable",
           "plausibility_warnings", "widest_strong_pair"]

#: largest plausible internal EMF |E|, pu of the system base
EMF_MAX_PU = 2.0
#: smallest plausible internal EMF |E|, pu of the system base
EMF_MIN_PU = 0.5
#: load angle across r_a + j x'_d (degrees) from which a machine is near its 90-degree limit
LOAD_ANGLE_WARN_DEG = 80.0
#: a coupling |Y_ij| of at least this fraction of node i's or j's largest is strong
STRONG_COUPLING = 0.1
#: typical inertia constants, s on the machine's own base
H_RANGE_S = (1.0, 15.0)
#: typical transient reactances x'_d, pu on the machine's own base
XDP_RANGE_PU = (0.05, 1.0)
#: up to this many machines with dynamics the open loop's eigenvalues are computed
OPEN_LOOP_MAX_MACHINES = 300


def _load_angles_deg(op: OperatingPoint) -> np.ndarray:
    """Angle of E_i relative to the terminal voltage of machine i, degrees in (-180, 180]."""
    rotor = np.asarray(op.delta0, dtype=float)
    terminal = np.angle(np.asarray(op.terminal_voltage, dtype=complex))
    return np.rad2deg(np.angle(np.exp(1j * (rotor - terminal))))


def widest_strong_pair(op: OperatingPoint) -> tuple[int, int, float] | None:
    """The strongly coupled pair of internal nodes with the largest rotor-angle difference.

    Returns
    -------
    (i, j, degrees) or None
        Machine indices (case order) and ``|delta_i - delta_j|`` wrapped to [0, 180] degrees;
        None for fewer than two machines or no coupling.
    """
    Y = np.abs(np.asarray(op.reduced.Y))
    n = Y.shape[0]
    if n < 2:
        return None
    off = Y.copy()
    np.fill_diagonal(off, 0.0)
    largest = off.max(axis=1)
    strong = (off >= STRONG_COUPLING * largest[:, None]) | (off >= STRONG_COUPLING
                                                           * largest[None, :])
    strong &= off > 0
    delta = np.asarray(op.delta0, dtype=float)
    spread = np.abs(np.rad2deg(np.angle(np.exp(1j * (delta[:, None] - delta[None, :])))))
    spread = np.where(np.triu(strong, 1), spread, -1.0)
    i, j = np.unravel_index(int(np.argmax(spread)), spread.shape)
    return None if spread[i, j] < 0 else (int(i), int(j), float(spread[i, j]))


def open_loop_unstable(op: OperatingPoint) -> list[complex]:
    """The unstable eigenvalues (1/s) of the classical model without control, intact network.

    Zero modes (:func:`toolkit.modal.modes.zero_mode_tolerance`) are not unstable; each
    complex pair is listed once (imag >= 0), largest real part first. Empty above
    :data:`OPEN_LOOP_MAX_MACHINES` machines with dynamics (not computed).
    """
    from toolkit.errors import InputError
    from toolkit.linear.structured import structured_state_matrix
    from toolkit.modal.modes import zero_mode_tolerance

    if int(np.sum(op.case.dynamic)) > OPEN_LOOP_MAX_MACHINES or not np.any(op.case.dynamic):
        return []
    try:
        A = structured_state_matrix(op, "none").dense()
    except InputError:
        return []  # not an equilibrium: the linearisation's own error says so where it matters
    values = np.linalg.eigvals(A)
    tolerance = zero_mode_tolerance(values)
    unstable = values[(values.real > tolerance) & (values.imag >= 0)]
    return [complex(v) for v in sorted(unstable, key=lambda v: -v.real)]


def plausibility_warnings(op: OperatingPoint) -> list[str]:
    """Warnings about implausible machine data or operating point, one sentence each.

    Parameters
    ----------
    op : OperatingPoint
        The case's intact operating point.

    Returns
    -------
    list of str
        In case machine order for the per-machine checks (EMF, load angle, H, x'_d), then the
        rotor angles and the open loop; empty when nothing is implausible.
    """
    case = op.case
    warnings: list[str] = []
    angles = _load_angles_deg(op)
    for k, machine in enumerate(case.machines):
        where = f"the machine at bus {machine.bus}"
        emf = float(op.E[k])
        if emf > EMF_MAX_PU:
            warnings.append(
                f"{where} has an internal EMF |E| = {emf:.3g} pu, above the {EMF_MAX_PU:g} pu "
                "of any real machine: check x'_d and the base it is given on."
            )
        elif emf < EMF_MIN_PU:
            warnings.append(
                f"{where} has an internal EMF |E| = {emf:.3g} pu, below {EMF_MIN_PU:g} pu: "
                "check its terminal voltage and x'_d."
            )
        if machine.infinite_bus:
            continue
        angle = float(angles[k])
        if abs(angle) >= LOAD_ANGLE_WARN_DEG:
            beyond = "beyond" if abs(angle) >= 90.0 else "near"
            warnings.append(
                f"{where} runs at a load angle of {angle:.1f} deg across its x'_d, {beyond} "
                "the classical machine's 90-degree steady-state limit: check its loading, x'_d "
                "and base."
            )
        h = float(machine.H_s)
        if math.isfinite(h) and not H_RANGE_S[0] <= h <= H_RANGE_S[1]:
            warnings.append(
                f"{where} has H = {h:.3g} s on its {machine.mva_base:g} MVA base, outside the "
                f"typical {H_RANGE_S[0]:g} to {H_RANGE_S[1]:g} s of a single unit (an "
                "equivalent of a larger system, or H on another base?)."
            )
        xdp = float(machine.xdp_pu)
        if math.isfinite(xdp) and not XDP_RANGE_PU[0] <= xdp <= XDP_RANGE_PU[1]:
            warnings.append(
                f"{where} has x'_d = {xdp:.3g} pu on its {machine.mva_base:g} MVA base, "
                f"outside the typical {XDP_RANGE_PU[0]:g} to {XDP_RANGE_PU[1]:g} pu (given on "
                "another base?)."
            )
    pair = widest_strong_pair(op)
    if pair is not None and pair[2] >= LOAD_ANGLE_WARN_DEG:
        i, j, spread = pair
        beyond = "beyond" if spread >= 90.0 else "near"
        warnings.append(
            f"the rotor angles delta0 of the machines at buses {case.machines[i].bus} and "
            f"{case.machines[j].bus}, strongly coupled in the reduced network, differ by "
            f"{spread:.1f} deg, {beyond} the 90 degrees where their synchronising power "
            "vanishes: check the loading and the reactances."
        )
    unstable = open_loop_unstable(op)
    if unstable:
        worst = unstable[0]
        shown = f"{worst.real:.3g} 1/s" + (f" at {worst.imag / (2 * math.pi):.3g} Hz"
                                           if worst.imag > 0 else "")
        warnings.append(
            f"the open loop (classical model, no control, intact network) is unstable: "
            f"{len(unstable)} mode{'s' if len(unstable) > 1 else ''} with a positive real part, "
            f"the largest {shown}."
        )
    return warnings
