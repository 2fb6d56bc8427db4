"""Eigenvalues, frequencies, damping ratios and participation factors of a state matrix.

Participation factors follow Kundur (Power System Stability and Control, 12.2.7): with right
eigenvectors ``r_i`` and left eigenvectors ``l_i`` scaled so that ``l_i^T r_i = 1``, the
participation of state k in mode i is ``p_ki = l_ki r_ki``; the p_ki of a mode sum to one exactly
(a test checks it). A machine's participation is the sum of ``|p_ki|`` over its states, normalised
over the machines; the dominant machines of a mode are those with at least half of the largest
machine participation.

A mode is reported once per complex-conjugate pair (imag > 0) and once per real eigenvalue.
A *zero mode* is an eigenvalue that is zero to working precision: ``|lambda| <= ZERO_MODE_RELATIVE
max_k |lambda_k|`` (:func:`zero_mode_tolerance`; 1e-6 of the spectrum's scale, and at least
1e-6 1/s). The classical model without an infinite bus always has one (the common rotor angle);
with D = 0 it has a defective double zero eigenvalue, which floating point splits into a pair
``+-a`` or ``+-ja`` of size about ``sqrt(machine epsilon)`` of the scale (3e-8 1/s on ne39, 1.3e-7
rad/s on wscc9, 1e-8 of the scale or less). A zero mode has kind ``zero``, frequency 0 and no
damping ratio (NaN; JSON null), not the meaningless +-1 or 0 of its rounding error.
Electromechanical modes are the oscillatory modes with 0.1 to 3 Hz whose participation lies mostly
(> 50 %) in rotor angles and speeds. Such a mode is labelled inter-area when its frequency is in
Kundur's inter-area range (here up to 0.8 Hz) and its rotor-speed mode shape swings at least three
machines (amplitude at least 30 % of the largest) in two groups in opposite phase (more than 90
degrees apart); otherwise local.

Examples
--------
>>> import numpy as np
>>> A = np.array([[0.0, 1.0], [-4.0, -0.4]])
>>> analysis = modal_analysis(A, ["delta_1", "omega_1"], [1, 1], mechanical=[True, True])
>>> mode = analysis.modes[0]
>>> round(mode.freq_hz, 4), round(mode.damping_ratio, 4)
(0.3167, 0.1)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

OSCILLATORY_IMAG_TOL = 1e-9
#: eigenvalues of modulus at most this fraction of the spectrum's largest modulus are zero modes:
#: well above the ~1e-8 relative rounding of a defective double zero (sqrt of machine epsilon),
#: well below any physical mode (a time constant a million times the fastest one's)
ZERO_MODE_RELATIVE = 1e-6
ELECTROMECHANICAL_HZ = (0.1, 3.0)
INTER_AREA_MAX_HZ = 0.8
DOMINANT_FRACTION = 0.5
SIGNIFICANT_FRACTION = 0.3


@dataclass(frozen=True)
class Mode:
    """One mode (a complex pair with imag > 0, or a real eigenvalue).

    Attributes
    ----------
    eigenvalue : complex
        Eigenvalue, 1/s (imag in rad/s).
    freq_hz : float
        Damped frequency imag / (2 pi), Hz (0 for a real eigenvalue).
    damping_ratio : float
        -real / |eigenvalue| (1 for a real negative eigenvalue, -1 for a real positive one;
        NaN for a zero mode, an eigenvalue that is zero to working precision such as the
        angle-reference mode of a system without an infinite bus).
    participation : numpy.ndarray of complex
        p_ki = l_ki r_ki for every state k (sums to one).
    machine_participation : dict
        Bus -> share of the mode's participation (sums to one over machines).
    dominant : tuple of int
        Buses of the dominant machines.
    kind : str
        ``inter-area``, ``local`` (electromechanical), ``oscillatory`` (another oscillatory mode),
        ``real`` or ``zero`` (a zero mode: ``|eigenvalue|`` below :func:`zero_mode_tolerance`;
        its eigenvalue is kept as computed, its frequency is 0).
    mechanical_share : float
        Share of the mode's participation in rotor angles and speeds (0 to 1).
    right, left : numpy.ndarray of complex
        Right and left eigenvectors (l^T r = 1).
    """

    eigenvalue: complex
    freq_hz: float
    damping_ratio: float
    participation: np.ndarray
    machine_participation: dict[int, float]
    dominant: tuple[int, ...]
    kind: str
    mechanical_share: float = 0.0
    right: np.ndarray = field(default=None, repr=False)
    left: np.ndarray = field(default=None, repr=False)

    @property
    def is_zero(self) -> bool:
        """True for a zero mode (an eigenvalue zero to working precision)."""
        return self.kind == "zero"

    def as_json(self) -> dict:
        """The mode as ``{"real", "imag", "freq_hz", "damping_ratio", "dominant", "kind"}``."""
        ratio = self.damping_ratio
        return {
            "real": float(self.eigenvalue.real),
            "imag": float(self.eigenvalue.imag),
            "freq_hz": float(self.freq_hz),
            "damping_ratio": None if not np.isfinite(ratio) else float(ratio),
            "dominant": [int(b) for b in self.dominant],
            "kind": self.kind,
        }


@dataclass(frozen=True)
class ModalAnalysis:
    """All modes of a state matrix.

    Attributes
    ----------
    modes : tuple of Mode
        Sorted with the oscillatory modes first (ascending frequency), then real modes
        (descending real part), then zero modes.
    state_names : tuple of str
        Names of the states indexing the participation vectors.
    eigenvalues : numpy.ndarray of complex
        Every eigenvalue of A (both members of each pair).
    """

    modes: tuple[Mode, ...]
    state_names: tuple[str, ...]
    eigenvalues: np.ndarray

    @property
    def electromechanical(self) -> tuple[Mode, ...]:
        """The electromechanical modes (inter-area, local and other electromechanical)."""
        kinds = ("inter-area", "local", "electromechanical")
        return tuple(m for m in self.modes if m.kind in kinds)

    @property
    def inter_area(self) -> tuple[Mode, ...]:
        """The inter-area modes."""
        return tuple(m for m in self.modes if m.kind == "inter-area")

    @property
    def least_damped(self) -> Mode | None:
        """The oscillatory mode with the smallest damping ratio (None when no mode oscillates)."""
        oscillatory = [m for m in self.modes if m.freq_hz > 0]
        return min(oscillatory, key=lambda m: m.damping_ratio, default=None)

    def to_pandas(self) -> pd.DataFrame:
        """Every mode as a DataFrame row (:func:`toolkit.display.modes_frame`)."""
        from toolkit.display import modes_frame

        return modes_frame(self)

    def _repr_html_(self) -> str:
        """Every mode as an HTML table (:func:`toolkit.display.modes_html`)."""
        from toolkit.display import modes_html

        return modes_html(self)


def zero_mode_tolerance(eigenvalues: np.ndarray) -> float:
    """The modulus (1/s) at or below which an eigenvalue is a zero mode.

    ``ZERO_MODE_RELATIVE * max(1, max_k |lambda_k|)``: relative to the spectrum's scale (and at
    least ``ZERO_MODE_RELATIVE`` 1/s for a spectrum slower than 1 1/s).

    Examples
    --------
    >>> float(f"{zero_mode_tolerance(np.array([-3 + 4j, 0.0])):.3g}")
    5e-06
    """
    values = np.asarray(eigenvalues)
    scale = float(np.max(np.abs(values))) if values.size else 0.0
    return ZERO_MODE_RELATIVE * max(1.0, scale)


def _damping_ratio(eigenvalue: complex, zero_tolerance: float) -> float:
    magnitude = abs(eigenvalue)
    if magnitude <= zero_tolerance:
        return float("nan")
    return float(-eigenvalue.real / magnitude)


def _classify(
    eigenvalue: complex,
    participation: np.ndarray,
    right: np.ndarray,
    machine_share: dict[int, float],
    dominant: tuple[int, ...],
    mechanical: np.ndarray,
    speed_index: dict[int, int],
) -> str:
    freq = eigenvalue.imag / (2 * np.pi)
    if freq <= OSCILLATORY_IMAG_TOL:
        return "real"
    magnitude = np.abs(participation)
    share = magnitude[mechanical].sum() / magnitude.sum() if magnitude.sum() > 0 else 0.0
    if not (ELECTROMECHANICAL_HZ[0] <= freq <= ELECTROMECHANICAL_HZ[1] and share > 0.5):
        return "oscillatory"
    if freq >= INTER_AREA_MAX_HZ:
        return "local"
    shape = {b: right[k] for b, k in speed_index.items()}
    largest = max((abs(v) for v in shape.values()), default=0.0)
    significant = [b for b, v in shape.items() if abs(v) >= SIGNIFICANT_FRACTION * largest > 0]
    if len(significant) < 3:
        return "local"
    reference = shape[max(significant, key=lambda b: abs(shape[b]))]
    phases = {b: np.angle(shape[b] / reference) for b in significant}
    opposite = [b for b, ph in phases.items() if abs(ph) > np.pi / 2]
    same = [b for b, ph in phases.items() if abs(ph) <= np.pi / 2]
    return "inter-area" if opposite and same else "local"


def mode_from_eigenpair(
    eigenvalue: complex,
    right: np.ndarray,
    left: np.ndarray,
    state_machine: Sequence[int | None],
    mechanical: np.ndarray,
    speed_index: dict[int, int],
    zero_tolerance: float,
) -> Mode:
    """One :class:`Mode` from an eigenvalue and its right and left eigenvectors.

    Parameters
    ----------
    eigenvalue : complex
        The eigenvalue, 1/s (the member with imag >= 0 of a pair).
    right, left : numpy.ndarray of complex
        ``A r = lambda r`` and ``w^T A = lambda w^T`` (any scaling: w is rescaled so that
        ``w^T r = 1``).
    state_machine : sequence of int or None
        The bus of the machine of each state.
    mechanical : numpy.ndarray of bool
        Which states are rotor angles or speeds.
    speed_index : dict of int to int
        Bus -> index of the machine's speed state (for the mode shape).
    zero_tolerance : float
        Eigenvalues of at most this modulus (1/s) are zero modes (kind ``zero``, frequency 0,
        damping ratio NaN): :func:`zero_mode_tolerance` of the spectrum.

    Returns
    -------
    Mode
        O(n) in the number of states.
    """
    r = np.asarray(right)
    w = np.asarray(left)
    w = w / (w @ r)
    participation = w * r
    magnitude = np.abs(participation)
    machines = np.array([-1 if b is None else b for b in state_machine])
    buses, inverse = np.unique(machines, return_inverse=True)
    sums = np.bincount(inverse, weights=magnitude, minlength=buses.size)
    per_machine = {int(b): float(v) for b, v in zip(buses, sums, strict=True) if b >= 0}
    total = sum(per_machine.values())
    share = {b: v / total for b, v in per_machine.items()} if total > 0 else per_machine
    largest = max(share.values()) if share else 0.0
    dominant = tuple(
        sorted((b for b, v in share.items() if v >= DOMINANT_FRACTION * largest and v > 0),
               key=lambda b: -share[b])
    )
    zero = abs(eigenvalue) <= zero_tolerance
    real = zero or abs(eigenvalue.imag) <= OSCILLATORY_IMAG_TOL * max(1.0, abs(eigenvalue))
    value = complex(eigenvalue) if zero else (
        complex(eigenvalue.real, 0.0) if real else complex(eigenvalue))
    kind = "zero" if zero else _classify(value, participation, r, share, dominant, mechanical,
                                         speed_index)
    mech = float(magnitude[mechanical].sum() / magnitude.sum()) if magnitude.sum() else 0.0
    return Mode(
        eigenvalue=value,
        freq_hz=0.0 if real else float(value.imag / (2 * np.pi)),
        damping_ratio=_damping_ratio(value, zero_tolerance),
        participation=participation,
        machine_participation=share,
        dominant=dominant,
        kind=kind,
        mechanical_share=mech,
        right=r,
        left=w,
    )


def modal_analysis(
    A: np.ndarray,
    state_names: Sequence[str],
    state_machine: Sequence[int | None],
    mechanical: Sequence[bool] | None = None,
    speed_states: Sequence[str] | None = None,
) -> ModalAnalysis:
    """Eigen-analysis of a state matrix with participation factors by machine.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix (n x n), 1/s.
    state_names : sequence of str
        Names of the n states.
    state_machine : sequence of int or None
        The bus of the machine each state belongs to (None for states of no machine).
    mechanical : sequence of bool, optional
        Which states are rotor angles or speeds (for the electromechanical test); by default
        the states named ``delta_*`` or ``omega_*``.
    speed_states : sequence of str, optional
        The rotor-speed state of each machine (for the mode shape); by default ``omega_<bus>``.
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    names = tuple(state_names)
    if A.shape != (n, n) or len(names) != n or len(state_machine) != n:
        raise ValueError("A must be square with one name and one machine per state")
    if mechanical is None:
        mechanical = [name.startswith(("delta_", "omega_")) for name in names]
    mechanical_mask = np.asarray(mechanical, dtype=bool)
    speed_names = speed_states or [f"omega_{b}" for b in state_machine if b is not None]
    speed_index = {
        state_machine[k]: k for k, name in enumerate(names) if name in set(speed_names)
    }
    import scipy.linalg  # here, not with the module: zero_mode_tolerance needs numpy only

    eigenvalues, left, right = scipy.linalg.eig(A, left=True, right=True)
    # eigenvalues this small are zero to working precision (e.g. the angle-reference mode)
    zero_tolerance = zero_mode_tolerance(eigenvalues)
    modes: list[Mode] = []
    for i, eigenvalue in enumerate(eigenvalues):
        if eigenvalue.imag < -OSCILLATORY_IMAG_TOL * max(1.0, abs(eigenvalue)) and \
                abs(eigenvalue) > zero_tolerance:
            continue  # the other member of a pair (a split zero pair keeps both members)
        # scipy's left eigenvectors satisfy l^H A = lambda l^H: w = conj(l) has w^T A = lambda w^T
        modes.append(mode_from_eigenpair(eigenvalue, right[:, i], np.conj(left[:, i]),
                                         state_machine, mechanical_mask, speed_index,
                                         zero_tolerance))
    modes.sort(key=lambda m: (m.is_zero, m.freq_hz == 0,
                              m.freq_hz if m.freq_hz > 0 else -m.eigenvalue.real))
    return ModalAnalysis(modes=tuple(modes), state_names=names, eigenvalues=eigenvalues)
