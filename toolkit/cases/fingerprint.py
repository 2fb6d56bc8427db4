"""A fingerprint of a case's data: the SHA-256 of a canonical serialisation.

The serialisation holds what determines every computed result: the system base and frequency, the
machine records and damping, and the input tables of the pandapower net (buses, branches, loads,
shunts, generators and their set-points; result tables and geodata are left out). Columns are
sorted, floats are written with ``repr`` (exact round trip), missing values as null, so the same
data give the same fingerprint on any machine, and any change of a number changes it.

Examples
--------
>>> from toolkit.cases import load_case
>>> fingerprint(load_case("smib")) == fingerprint(load_case("smib"))
True
>>> fingerprint(load_case("smib")) == fingerprint(load_case("smib", damping=3.0))
False
"""

from __future__ import annotations

import hashlib
import json
import math

from toolkit.cases.case import Case

NETWORK_TABLES = (
    "bus", "line", "trafo", "trafo3w", "impedance", "switch", "load", "sgen", "gen", "ext_grid",
    "shunt", "ward", "xward", "dcline", "storage", "motor",
)
IGNORED_COLUMNS = {"geo"}


def _canonical(value: object) -> object:
    if isinstance(value, bool) or value is None or isinstance(value, str | int):
        return value
    if isinstance(value, float):
        return None if math.isnan(value) else repr(value)
    if hasattr(value, "item"):  # numpy scalar
        return _canonical(value.item())
    return str(value)


def _table(net, name: str) -> list[dict] | None:  # noqa: ANN001 - pandapowerNet
    frame = getattr(net, name, None)
    if frame is None or len(frame) == 0:
        return None
    columns = sorted(c for c in frame.columns if c not in IGNORED_COLUMNS)
    return [
        {"index": int(index), **{c: _canonical(row[c]) for c in columns}}
        for index, row in frame.iterrows()
    ]


def network_tables(net) -> dict[str, list[dict] | None]:  # noqa: ANN001 - pandapowerNet
    """The canonical input tables of a net (:data:`NETWORK_TABLES`; None for an empty one)."""
    return {name: _table(net, name) for name in NETWORK_TABLES}


def canonical_data(case: Case) -> dict:
    """The canonical, JSON-serialisable description of a case's data."""
    lazy = case.lazy_net
    tables = lazy.network_tables() if lazy is not None else None
    return {
        "base_mva": repr(float(case.base_mva)),
        "f_hz": repr(float(case.f_hz)),
        "machines": [
            {k: _canonical(v) for k, v in sorted(m.model_dump().items())} for m in case.machines
        ],
        "damping_pu": [repr(float(d)) for d in case.damping_pu],
        "network": tables if tables is not None else network_tables(case.net),
    }


def fingerprint(case: Case) -> str:
    """``sha256:<hex>`` of the canonical serialisation of the case's data."""
    text = json.dumps(canonical_data(case), sort_keys=True, separators=(",", ":"))
    return "sha256:" + hashlib.sha256(text.encode("utf-8")).hexdigest()
