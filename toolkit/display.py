"""Notebook views: HTML tables and pandas DataFrames of cases, operating points, bounds, modes
and certificates.

The classes' ``_repr_html_`` methods delegate here, so that Jupyter shows a compact table of
every machine (never truncated) when a cell ends with a :class:`~toolkit.cases.case.Case`, an
:class:`~toolkit.network.operating_point.OperatingPoint`, the records of
:func:`~toolkit.bounds.report.machine_bounds` (a :class:`BoundRecords`), a
:class:`~toolkit.modal.modes.ModalAnalysis` or a certificate. The ``*_frame`` functions give the
same data as :class:`pandas.DataFrame` objects (the ``to_pandas`` methods). Every column names
its unit: angles in degrees where a table is read by eye (the column says so), powers in pu of
the system base unless the column says machine base, time in s.

Only the standard library is imported here; numpy and pandas are imported by the functions that
need them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction
from typing import TYPE_CHECKING, Any

from toolkit.verifier import view as _view
from toolkit.verifier.view import html_table

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "BoundRecords",
    "bounds_frame",
    "bounds_html",
    "case_frame",
    "case_html",
    "certificate_frame",
    "certificate_html",
    "html_table",
    "modes_frame",
    "modes_html",
    "operating_point_frame",
    "operating_point_html",
]

def _frame(header: Sequence[str], rows: Sequence[Sequence[Any]], index: str) -> pd.DataFrame:
    import pandas as pd

    def plain(v: Any) -> Any:
        return float(v) if isinstance(v, Fraction) else v

    frame = pd.DataFrame([[plain(v) for v in row] for row in rows], columns=list(header))
    return frame.set_index(index)


# --- cases ---------------------------------------------------------------------------------------
_CASE_HEADER = ("machine", "bus", "S (MVA)", "H (s, machine base)", "H (s, system base)",
                "x'd (pu, machine base)", "ra (pu, machine base)", "D (pu, machine base)",
                "M (pu s^2/rad)", "D (pu s/rad)", "M/D (s)", "two-axis data", "exciter",
                "infinite bus")


def _case_rows(case: Any) -> list[list[Any]]:
    H, M, D = case.H_system, case.M, case.D
    excited = {e.machine for e in case.exciters}
    rows = []
    for k, m in enumerate(case.machines):
        ratio = M[k] / D[k] if (not m.infinite_bus and D[k] > 0) else None
        two_axis = all(getattr(m, f) is not None
                       for f in ("xd_pu", "Tdop_s", "xq_pu", "xqp_pu", "Tqop_s"))
        rows.append([m.machine, m.bus, m.mva_base, m.H_s, float(H[k]), m.xdp_pu, m.ra_pu,
                     case.damping_pu[k], float(M[k]), float(D[k]), ratio, two_axis,
                     m.machine in excited, m.infinite_bus])
    return rows


def case_frame(case: Any) -> pd.DataFrame:
    """The machines of a :class:`~toolkit.cases.case.Case`, one row per machine (index: bus).

    Columns as in :func:`case_html`; ``M``, ``D`` and ``M/D`` on the system base (the
    controller's), ``H``, ``x'd``, ``ra`` and the damping as given on each machine's own base
    (and ``H`` also on the system base).
    """
    return _frame(_CASE_HEADER, _case_rows(case), "bus")


def case_html(case: Any) -> str:
    """An HTML summary of a case: name, bases, scenarios, then a table of every machine."""
    scenarios = ", ".join(case.scenarios) or "none"
    notes = [case.description, f"damping: {case.damping_note}", f"scenarios: {scenarios}"]
    caption = (f"case {case.name}: {len(case.machines)} machines, system base "
               f"{case.base_mva:g} MVA, {case.f_hz:g} Hz")
    return html_table(_CASE_HEADER, _case_rows(case), caption, notes)


# --- operating points ----------------------------------------------------------------------------
_OP_HEADER = ("bus", "E (pu)", "delta0 (deg)", "Pm0 (pu)", "Qg (pu)", "|V_t| (pu)",
              "angle V_t (deg)")


def _op_rows(op: Any) -> list[list[Any]]:
    import numpy as np

    rows = []
    for k, bus in enumerate(op.case.buses):
        v = complex(op.terminal_voltage[k])
        rows.append([bus, float(op.E[k]), float(np.rad2deg(op.delta0[k])), float(op.Pm0[k]),
                     float(op.Qg[k]), abs(v), math.degrees(math.atan2(v.imag, v.real))])
    return rows


def operating_point_frame(op: Any) -> pd.DataFrame:
    """An :class:`~toolkit.network.operating_point.OperatingPoint` per machine (index: bus).

    ``E`` and ``delta0`` are the internal EMF behind ``ra + j x'd`` (angles in degrees here, rad
    on the object), ``Pm0`` and ``Qg`` the machine's output, ``V_t`` its terminal voltage; pu of
    the system base.
    """
    return _frame(_OP_HEADER, _op_rows(op), "bus")


def operating_point_html(op: Any) -> str:
    """An HTML table of an operating point: every machine's EMF, angle and powers."""
    total = float(sum(op.Pm0))
    caption = (f"operating point of {op.case.name}: {len(op.case.machines)} machines, "
               f"total Pm0 = {total:.6g} pu")
    return html_table(_OP_HEADER, _op_rows(op), caption,
                      ["pu of the system base; delta0 is the angle of the internal EMF in the "
                       "power flow's frame"])


# --- bounds --------------------------------------------------------------------------------------
_BOUND_COLUMNS = (("bus", "bus"), ("P_ref", "P_ref (pu)"), ("C_paper", "C_paper (pu)"),
                  ("C_exact", "C_exact (pu)"), ("C_region", "C_region (pu)"),
                  ("C_region_lower", "C_region_lower (pu)"), ("gap", "gap (pu)"),
                  ("s_i", "s_i"), ("verified", "verified"), ("reason", "reason"))


def _bound_rows(records: Sequence[dict]) -> tuple[list[str], list[list[Any]]]:
    keys = [k for k, _ in _BOUND_COLUMNS]
    header = [h for _, h in _BOUND_COLUMNS]
    return header, [[r.get(k) for k in keys] for r in records]


def bounds_frame(records: Sequence[dict]) -> pd.DataFrame:
    """The records of :func:`~toolkit.bounds.report.machine_bounds` as a DataFrame (index: bus).

    Columns ``P_ref``, ``C_paper``, ``C_exact``, ``C_region``, ``C_region_lower``, ``gap``
    (pu of the system base), ``s_i``, ``verified``, ``reason``; ``frame.attrs`` holds the
    region's ``theta_deg`` and method when the records have them.
    """
    import pandas as pd

    keys = [k for k, _ in _BOUND_COLUMNS]
    frame = pd.DataFrame([{k: r.get(k) for k in keys} for r in records], columns=keys)
    frame = frame.set_index("bus")
    for key in ("theta_deg", "region_method"):
        values = {r.get(key) for r in records}
        if len(values) == 1 and None not in values:
            frame.attrs[key] = values.pop()
    frame.attrs["units"] = {k: "pu" for k in ("P_ref", "C_paper", "C_exact", "C_region",
                                              "C_region_lower", "gap")}
    return frame


def bounds_html(records: Sequence[dict]) -> str:
    """An HTML table of bound records (every machine)."""
    header, rows = _bound_rows(records)
    theta = {r.get("theta_deg") for r in records} - {None}
    region = f", region Theta = {theta.pop():g} deg" if len(theta) == 1 else ""
    return html_table(header, rows, f"interconnection bounds |f_i| <= C_i{region}",
                      ["pu of the system base; C_region_lower is attained by a feasible state"])


class BoundRecords(list):
    """The list of :func:`~toolkit.bounds.report.machine_bounds` records (one dict per machine),
    shown as a table in a notebook and convertible with :meth:`to_pandas`."""

    def to_pandas(self) -> pd.DataFrame:
        """:func:`bounds_frame` of the records."""
        return bounds_frame(self)

    def _repr_html_(self) -> str:
        return bounds_html(self)


# --- modes ---------------------------------------------------------------------------------------
_MODE_HEADER = ("mode", "real (1/s)", "imag (rad/s)", "frequency (Hz)", "damping ratio", "kind",
                "dominant buses", "mechanical share")


def _mode_rows(analysis: Any) -> list[list[Any]]:
    rows = []
    for k, m in enumerate(analysis.modes, start=1):
        ratio = float(m.damping_ratio)
        rows.append([k, float(m.eigenvalue.real), float(m.eigenvalue.imag), float(m.freq_hz),
                     None if not math.isfinite(ratio) else ratio, m.kind,
                     " ".join(str(b) for b in m.dominant), float(m.mechanical_share)])
    return rows


def modes_frame(analysis: Any) -> pd.DataFrame:
    """The modes of a :class:`~toolkit.modal.modes.ModalAnalysis`, one row each (index: mode).

    Columns: ``real (1/s)``, ``imag (rad/s)``, ``frequency (Hz)``, ``damping ratio`` (NaN for
    an eigenvalue zero to working precision), ``kind``, ``dominant buses``, ``mechanical
    share``; in the analysis's order (oscillatory modes by frequency, then real ones).
    """
    frame = _frame(_MODE_HEADER, _mode_rows(analysis), "mode")
    return frame.astype({"damping ratio": float})


def modes_html(analysis: Any) -> str:
    """An HTML table of every mode of a modal analysis."""
    n_em = len(analysis.electromechanical)
    caption = (f"{len(analysis.modes)} modes ({n_em} electromechanical) of "
               f"{len(analysis.state_names)} states")
    least = analysis.least_damped
    notes = [] if least is None else [
        f"least damped: {least.freq_hz:.4g} Hz, damping ratio {least.damping_ratio:.4g}"]
    return html_table(_MODE_HEADER, _mode_rows(analysis), caption, notes)


# --- certificates --------------------------------------------------------------------------------
def certificate_frame(certificate: Any) -> pd.DataFrame:
    """The machines of a gain certificate, one row each (index: bus; exact values as floats).

    Gains on the system base (pu/rad, pu s/rad), the bound ``C`` and ``C_max`` in pu, the
    certified ``V_1`` dissipation rate in 1/s and the transient bounds after the clearing.
    """
    return _frame(_view.CERTIFICATE_HEADER, _view.certificate_rows(certificate), "bus")


def certificate_html(certificate: Any) -> str:
    """An HTML summary of a gain certificate: verdict, case, warnings, then every machine
    (:func:`toolkit.verifier.view.certificate_html`, which the certificate's ``_repr_html_``
    calls)."""
    return _view.certificate_html(certificate)
