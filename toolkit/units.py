"""Unit and base conversions used throughout grac.

The swing model of the paper is ``M_i d2(delta_i)/dt2 + D_i d(delta_i)/dt + P_gi = P_mi`` with delta
in rad, t in s and powers in pu of the system base. With H in s on the machine base S_m (MVA) and a
system base S_b (MVA):

- ``H_sys = H * S_m / S_b`` (s, system base);
- ``M = 2 H_sys / omega_s`` (pu s^2/rad), ``omega_s = 2 pi f`` (rad/s);
- ``D = D_pu * (S_m / S_b) / omega_s`` (pu s/rad), where ``D_pu`` is pu power per pu speed on the
  machine base;
- an impedance in pu of the machine base becomes ``z * S_b / S_m`` in pu of the system base;
- a controller gain on the machine base becomes ``k * S_m / S_b`` on the system base
  (:func:`gain_on_system_base`): the control ``k1 x1 + k2 x2`` is a mechanical power, ``k`` pu of
  the machine's rating S_m per rad (k1) or per rad/s (k2), and the swing equation takes it in pu
  of S_b, so ``k_sys x = (k S_m / S_b) x``. A gain per pu speed (a droop, like ``D_pu``) has a
  further ``1 / omega_s``, as D has.

``M / D = 2 H / D_pu`` (s) does not depend on either base.

Examples
--------
>>> round(inertia_coefficient(h_s=5.0, machine_mva=100.0, base_mva=100.0, f_hz=50.0), 6)
0.031831
"""

from __future__ import annotations

import math


def synchronous_speed(f_hz: float) -> float:
    """Electrical synchronous speed ``omega_s = 2 pi f`` in rad/s for a frequency in Hz."""
    return 2.0 * math.pi * f_hz


def inertia_on_system_base(h_s: float, machine_mva: float, base_mva: float) -> float:
    """Inertia constant H in s on the system base, from H in s on the machine base."""
    return h_s * machine_mva / base_mva


def inertia_coefficient(h_s: float, machine_mva: float, base_mva: float, f_hz: float) -> float:
    """Swing-equation inertia ``M = 2 H_sys / omega_s``, pu s^2/rad (H in s, machine base)."""
    return 2.0 * inertia_on_system_base(h_s, machine_mva, base_mva) / synchronous_speed(f_hz)


def damping_coefficient(d_pu: float, machine_mva: float, base_mva: float, f_hz: float) -> float:
    """Swing-equation damping ``D``, pu s/rad, from ``D_pu`` (pu power / pu speed, machine base)."""
    return d_pu * (machine_mva / base_mva) / synchronous_speed(f_hz)


def gain_on_system_base(k_pu: float, machine_mva: float, base_mva: float) -> float:
    """A controller gain on the system base from the same gain on the machine base.

    ``k1`` (pu/rad) and ``k2`` (pu s/rad) of the control ``P_m = P_m^d + k1 x1 + k2 x2``: pu of
    the machine's rating ``S_m`` (MVA) per rad or per rad/s in, pu of the system base ``S_b`` per
    rad or per rad/s out, ``k * S_m / S_b``.

    Examples
    --------
    >>> gain_on_system_base(2.0, machine_mva=900.0, base_mva=100.0)
    18.0
    """
    return k_pu * machine_mva / base_mva


def impedance_on_system_base(z_pu: complex, machine_mva: float, base_mva: float) -> complex:
    """An impedance in pu of the machine base converted to pu of the system base."""
    return z_pu * base_mva / machine_mva
