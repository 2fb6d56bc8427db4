"""Unit and base conversions used throughout grac.

The swing model of the paper is ``M_i d2(delta_i)/dt2 + D_i d(delta_i)/dt + P_gi = P_mi`` with delta
in rad, t in s and powers in pu of the system base. With H in s on the machine base S_m (MVA) and a
system base S_b (MVA):

- ``H_sys = H * S_m / S_b`` (s, system base);
- ``M = 2 H_sys / omega_s`` (pu s^2/rad), ``omega_s = 2 pi f`` (rad/s);
- ``D = D_pu * (S_m / S_b) / omega_s`` (pu s/rad), where ``D_pu`` is pu power per pu speed on the
  machine base;
- an impedance in pu of the machine base becomes ``z * S_b / S_m`` in pu of the system base.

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


def impedance_on_system_base(z_pu: complex, machine_mva: float, base_mva: float) -> complex:
    """An impedance in pu of the machine base converted to pu of the system base."""
    return z_pu * base_mva / machine_mva
