"""Dynamic data a case file carries beyond the classical and two-axis records.

A case read from a file with detailed dynamic models (an ANDES xlsx/json, a PSS/E raw + dyr) keeps
them here, one record per device, in the file's own units (each machine's base ``Sn``):

- :class:`GenrouRecord`: the round-rotor subtransient machine (PSS/E and ANDES ``GENROU``);
- :class:`Exdc2Record`, :class:`Exst1Record`, :class:`Esst3aRecord`: the exciters ``EXDC2``
  (IEEE DC2A type), ``EXST1`` and ``ESST3A`` (static);
- :class:`Tgov1Record`, :class:`Ieeeg1Record`: the steam turbine-governors ``TGOV1`` and
  ``IEEEG1`` (single shaft).

:class:`CaseDynamics` holds them for a case (:func:`attach_dynamics`, :func:`case_dynamics`);
the ``genrou`` and ``detailed`` machine models (:mod:`toolkit.model.genrou`) read them from
:attr:`Case.dynamics <toolkit.cases.case.Case>` (a copy made with :func:`dataclasses.replace`
keeps them).

Examples
--------
>>> quadratic_saturation(0.0, 0.0, 1.0, 1.0)
(0.0, 0.0)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from toolkit.cases.case import Case


@dataclass(frozen=True)
class GenrouRecord:
    """GENROU data of one machine, reactances in pu of its own base, times in s.

    Attributes
    ----------
    machine : int
        Machine number (the case's).
    ra, xl, xd, xq, xd1, xq1, xd2, xq2 : float
        Stator resistance, leakage, synchronous, transient and subtransient reactances, pu.
    Td10, Tq10, Td20, Tq20 : float
        Open-circuit transient and subtransient time constants, s.
    S10, S12 : float
        Saturation factors at 1.0 and 1.2 pu air-gap flux (0 and 0: no saturation).
    """

    machine: int
    ra: float
    xl: float
    xd: float
    xq: float
    xd1: float
    xq1: float
    xd2: float
    xq2: float
    Td10: float
    Tq10: float
    Td20: float
    Tq20: float
    S10: float = 0.0
    S12: float = 0.0


@dataclass(frozen=True)
class Exdc2Record:
    """EXDC2 exciter data of one machine (pu of the machine's field and terminal voltage, s).

    Attributes
    ----------
    machine : int
        Machine number.
    TR : float
        Voltage transducer time constant, s (0: none).
    KA, TA : float
        Regulator gain (pu) and time constant (s, > 0).
    TB, TC : float
        Lag and lead time constants of the lead-lag, s (TB = 0: no lead-lag).
    VRmax, VRmin : float
        Regulator output limits, pu.
    KE, TE : float
        Exciter constant (pu) and time constant (s, > 0).
    KF1, TF1 : float
        Rate feedback gain (pu) and time constant (s, > 0).
    E1, SE1, E2, SE2 : float
        Saturation points (field voltage, pu) and factors (0, 0, 1, 1: none).
    """

    machine: int
    TR: float
    KA: float
    TA: float
    TB: float
    TC: float
    VRmax: float
    VRmin: float
    KE: float
    TE: float
    KF1: float
    TF1: float
    E1: float = 0.0
    SE1: float = 0.0
    E2: float = 1.0
    SE2: float = 1.0


@dataclass(frozen=True)
class Exst1Record:
    """EXST1 static exciter data of one machine (pu, s).

    Attributes
    ----------
    machine : int
        Machine number.
    TR : float
        Transducer time constant, s (0: none).
    VImax, VImin : float
        Input limits, pu.
    TC, TB : float
        Lead and lag time constants of the lead-lag, s (TB = 0: none).
    KA, TA : float
        Regulator gain (pu) and time constant (s, 0: none).
    VRmax, VRmin : float
        Output limits, pu (less K_C X_ad I_fd).
    KC : float
        Rectifier loading factor, pu.
    KF, TF : float
        Rate feedback gain (pu) and time constant (s, > 0).
    """

    machine: int
    TR: float
    VImax: float
    VImin: float
    TC: float
    TB: float
    KA: float
    TA: float
    VRmax: float
    VRmin: float
    KC: float
    KF: float
    TF: float


@dataclass(frozen=True)
class Esst3aRecord:
    """ESST3A static exciter data of one machine (pu, s, THETAP in degrees).

    Attributes
    ----------
    machine : int
        Machine number.
    TR : float
        Transducer time constant, s (0: none).
    VImax, VImin : float
        Input limits, pu.
    KM, TM, VMmax, VMmin : float
        Inner loop gain (pu), time constant (s, 0: none) and limits (pu).
    TC, TB : float
        Lead and lag time constants of the lead-lag, s (TB = 0: none).
    KA, TA, VRmax, VRmin : float
        Regulator gain (pu), time constant (s, 0: none) and limits (pu).
    KG, VGmax : float
        Inner loop feedback gain and its upper limit, pu.
    KP, KI, XL, THETAP : float
        Potential circuit gain (pu), current gain (pu), reactance (pu) and phase angle (deg).
    VBmax : float
        Upper limit of the power source voltage, pu.
    KC : float
        Rectifier loading factor, pu.
    """

    machine: int
    TR: float
    VImax: float
    VImin: float
    KM: float
    TC: float
    TB: float
    KA: float
    TA: float
    VRmax: float
    VRmin: float
    KG: float
    KP: float
    KI: float
    VBmax: float
    KC: float
    XL: float
    VGmax: float
    THETAP: float
    TM: float
    VMmax: float
    VMmin: float


@dataclass(frozen=True)
class Ieeeg1Record:
    """IEEEG1 steam turbine-governor data of one machine (single shaft), on the turbine's base.

    Attributes
    ----------
    machine : int
        Machine number.
    K : float
        Governor gain, pu power per pu speed (1/droop).
    T1, T2 : float
        Lag and lead time constants of the speed relay, s.
    T3 : float
        Servo time constant, s (> 0).
    UO, UC : float
        Valve opening and closing rate limits, pu/s.
    PMAX, PMIN : float
        Valve position limits, pu of the turbine base.
    T4, T5, T6, T7 : float
        Steam chest, reheater and crossover time constants, s (0: none).
    K1, K3, K5, K7 : float
        Fractions of the high-pressure shaft's power after each stage (normalised to sum 1).
    Tn : float
        Turbine rating, MVA (0: the machine's).
    """

    machine: int
    K: float
    T1: float
    T2: float
    T3: float
    UO: float
    UC: float
    PMAX: float
    PMIN: float
    T4: float
    T5: float
    T6: float
    T7: float
    K1: float
    K3: float
    K5: float
    K7: float
    Tn: float = 0.0


@dataclass(frozen=True)
class Tgov1Record:
    """TGOV1 turbine-governor data of one machine, on the turbine's base.

    Attributes
    ----------
    machine : int
        Machine number.
    R : float
        Droop, pu speed per pu power of the turbine base.
    T1 : float
        Valve time constant, s (> 0).
    VMAX, VMIN : float
        Valve position limits, pu of the turbine base.
    T2, T3 : float
        Lead and lag time constants of the reheater, s (T3 > 0).
    Dt : float
        Turbine damping, pu power per pu speed.
    Tn : float
        Turbine rating, MVA (0: the machine's).
    """

    machine: int
    R: float
    T1: float
    VMAX: float
    VMIN: float
    T2: float
    T3: float
    Dt: float = 0.0
    Tn: float = 0.0


@dataclass(frozen=True)
class CaseDynamics:
    """The detailed dynamic models of a case.

    Attributes
    ----------
    genrou : tuple of GenrouRecord
        GENROU machines.
    exciters : tuple of Exdc2Record, Exst1Record or Esst3aRecord
        Exciters.
    governors : tuple of Tgov1Record or Ieeeg1Record
        Turbine-governors.
    left_out : tuple of str
        Dynamic models in the file that are not represented (``"IEEEST 1"``: model and idx).
    """

    genrou: tuple[GenrouRecord, ...] = ()
    exciters: tuple[Exdc2Record | Exst1Record | Esst3aRecord, ...] = ()
    governors: tuple[Tgov1Record | Ieeeg1Record, ...] = ()
    left_out: tuple[str, ...] = field(default=())

    def genrou_of(self, machine: int) -> GenrouRecord | None:
        """The GENROU record of a machine number, or None."""
        return next((r for r in self.genrou if r.machine == machine), None)

    def exciter_of(self, machine: int) -> Exdc2Record | Exst1Record | Esst3aRecord | None:
        """The exciter record of a machine number, or None."""
        return next((r for r in self.exciters if r.machine == machine), None)

    def governor_of(self, machine: int) -> Tgov1Record | Ieeeg1Record | None:
        """The governor record of a machine number, or None."""
        return next((r for r in self.governors if r.machine == machine), None)


def attach_dynamics(case: Case, dynamics: CaseDynamics) -> Case:
    """Set the case's :attr:`~toolkit.cases.case.Case.dynamics` (in place) and return the case."""
    object.__setattr__(case, "dynamics", dynamics)
    return case


def case_dynamics(case: Case) -> CaseDynamics | None:
    """The detailed dynamic models of a case, or None."""
    return getattr(case, "dynamics", None)


def machines_with(
    case: Case,
    index: Iterable[int],
    kind: str,
    record_type: type,
    check: Callable[[Any, str], None] | None = None,
) -> tuple[tuple[int, ...], tuple, tuple[str, ...]]:
    """The machines among ``index`` whose ``kind`` record is a ``record_type``.

    Parameters
    ----------
    case : Case
        The case (its :attr:`~toolkit.cases.case.Case.dynamics`).
    index : iterable of int
        Machine positions (case order), e.g. a layout's dynamic machines.
    kind : str
        ``exciter`` or ``governor``.
    record_type : type
        The record class a block represents.
    check : callable, optional
        ``check(record, label)`` raises :class:`~toolkit.errors.InputError` for data the block
        cannot represent.

    Returns
    -------
    (tuple of int, tuple, tuple of str)
        Their positions, records and labels, in case order.
    """
    dynamics = case_dynamics(case)
    if dynamics is None:
        return (), (), ()
    lookup = dynamics.exciter_of if kind == "exciter" else dynamics.governor_of
    chosen = []
    for i in index:
        record = lookup(case.machines[i].machine)
        if isinstance(record, record_type):
            if check is not None:
                check(record, case.machines[i].label)
            chosen.append((i, record))
    return (tuple(i for i, _ in chosen), tuple(r for _, r in chosen),
            tuple(case.machines[i].label for i, _ in chosen))


def quadratic_saturation(e1: float, se1: float, e2: float, se2: float) -> tuple[float, float]:
    """Coefficients ``(A, B)`` of the quadratic saturation ``S(x) x = B (x - A)^2`` for x > A.

    The curve passes through ``S(e1) = se1`` and ``S(e2) = se2`` (ANDES's ``ExcQuadSat``: with
    ``se2 = 0`` the second point is moved to ``(e2 + 2, 2)``, and ``se1 = 0`` gives ``B = 0``, no
    saturation).

    Parameters
    ----------
    e1, e2 : float
        Input points (field voltage or air-gap flux), pu.
    se1, se2 : float
        Saturation factors at those points.
    """
    if se2 == 0:
        e2, se2 = e2 + 2.0, se2 + 2.0
    a = math.sqrt(se1 * e1 / (se2 * e2)) if se2 != 0 else 0.0
    if a == 1.0:
        return 0.0, 0.0
    big_a = e2 - (e1 - e2) / (a - 1.0)
    big_b = se2 * e2 * (a - 1.0) ** 2 / (e1 - e2) ** 2 if a != 0 else 0.0
    return float(big_a), float(big_b)
