"""A notebook view of certificates: HTML tables, standard library only.

Part of the trusted base's package but not of the decision: nothing here is on the path of
:func:`toolkit.verifier.verify` (module docstring of :mod:`toolkit.verifier`). It lets a
:class:`~toolkit.verifier.schema.Certificate` show itself in Jupyter (``_repr_html_``) without the
verifier importing the rest of the toolkit (trust flows one way: :mod:`toolkit.display` imports
the table writer from here, not the reverse).
"""

from __future__ import annotations

import html
import math
from collections.abc import Iterable, Sequence
from fractions import Fraction
from typing import Any

__all__ = ["CERTIFICATE_HEADER", "certificate_html", "certificate_rows", "html_table"]

_STYLE = ("border-collapse:collapse;font-size:12px;font-family:monospace;"
          "margin:0.3em 0")
_CELL = "border:1px solid #ccc;padding:1px 6px;text-align:right"


def _cell(value: Any, digits: int = 6) -> str:
    """One value as table text: floats with ``digits`` significant digits, None as ``-``."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, Fraction):
        value = float(value)
    if isinstance(value, float) or type(value).__name__.startswith("float"):
        value = float(value)
        if math.isnan(value):
            return "-"
        return f"{value:.{digits}g}"
    if isinstance(value, (list, tuple)):
        return ", ".join(_cell(v, digits) for v in value)
    return str(value)


def html_table(header: Sequence[str], rows: Iterable[Sequence[Any]], caption: str = "",
               notes: Sequence[str] = ()) -> str:
    """An HTML table: every row given (no truncation), escaped text, compact style.

    Parameters
    ----------
    header : sequence of str
        Column names (with their units).
    rows : iterable of sequences
        The rows; floats are shown with 6 significant digits, None and NaN as ``-``.
    caption : str
        Bold caption above the table.
    notes : sequence of str
        Lines of small print below the table.
    """
    parts = [f'<table style="{_STYLE}">']
    if caption:
        parts.append(f'<caption style="text-align:left;font-weight:bold">'
                     f'{html.escape(caption)}</caption>')
    parts.append("<thead><tr>" + "".join(
        f'<th style="{_CELL}">{html.escape(str(h))}</th>' for h in header) + "</tr></thead>")
    parts.append("<tbody>")
    for row in rows:
        parts.append("<tr>" + "".join(
            f'<td style="{_CELL}">{html.escape(_cell(v))}</td>' for v in row) + "</tr>")
    parts.append("</tbody></table>")
    for note in notes:
        parts.append(f'<div style="font-size:11px;color:#555">{html.escape(note)}</div>')
    return "".join(parts)


CERTIFICATE_HEADER = ("machine", "bus", "k1 (pu/rad)", "k2 (pu s/rad)", "C (pu)", "C_max (pu)",
                      "V1 dissipation rate (1/s)", "M/D (s)", "x1_max (rad)",
                      "|Pm - Pm_d| max (pu)", "holds")
"""Columns of :func:`certificate_rows` (gains, ``C`` and ``C_max`` on the system base)."""


def certificate_rows(certificate: Any) -> list[list[Any]]:
    """One row per machine of a gain certificate (:data:`CERTIFICATE_HEADER`; exact values)."""
    return [[m.machine, m.bus, m.k1, m.k2, m.bound.C, m.C_max, m.v1_dissipation_rate,
             m.M_over_D, m.transient.x1_max, m.transient.pm_deviation_max, m.holds]
            for m in certificate.machines]


def certificate_html(certificate: Any) -> str:
    """An HTML summary of a gain certificate: verdict, case, warnings, then every machine."""
    verdict = "holds" if certificate.holds else "does not hold"
    caption = (f"certificate for {certificate.case.name}: {verdict}, "
               f"{len(certificate.machines)} machines")
    notes = [f"failure: {f}" for f in certificate.failures]
    notes += [f"warning: {w}" for w in getattr(certificate, "warnings", [])]
    notes.append("exact rationals shown to 6 significant digits; gains on the system base; "
                 "check it with toolkit.certificates.verify or grac verify")
    return html_table(CERTIFICATE_HEADER, certificate_rows(certificate), caption, notes)
