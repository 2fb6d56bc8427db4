"""The rows of a study's results table: their fields, units and Parquet schema, in one place.

The first eight fields are the public contract of ``grac sweep --json`` (``trip``,
``fault_bus``, ``control``, ``status``, ``reason``, ``cct_s``, ``certificate_holds``,
``limiting_machine``); the others add what a study needs to be read and resumed.

| field | meaning |
|---|---|
| `trip` | tripped branch `F-T#C` (case bus numbers, circuit from 1), or null |
| `fault_bus` | faulted bus, or null |
| `control` | `none`, `primitive` or `adaptive` |
| `status` | `ok`, `skipped` (e.g. an islanding outage) or `failed` |
| `reason` | why skipped or failed (one sentence), or a note; null when ok without a note |
| `cct_s` | critical fault duration (critical clearing time minus the fault time), s |
| `certificate_holds` | the certificate's conditions on this post-fault network (adaptive rows) |
| `limiting_machine` | bus of the machine that loses synchronism first just above the CCT |
| `key` | unique key of the row in its study |
| `contingency` | canonical scenario name (`toolkit.cases.contingency`) |
| `margin_s` | `cct_s` minus the contingency's nominal fault duration (clearing - fault time), s |
| `stable_at_longest` | stable with the longest fault searched (`cct_s` is a lower bound) |
| `largest_c_pu` | largest bound C_i of the post-fault network, pu |
| `largest_c_bus` | bus of that machine |
| `c_i_pu` | bound C_i of every controlled machine (case order), pu (regional with a region) |
| `certificate_method` | `exact` (the trusted base decided it) or `screen` (floating point) |
| `certificate_failure` | first failed condition of the certificate, or null |
| `cct_certified_s` | certified fault duration, s (null where not computed) |
| `certified_method` | `closest-UEP TEF` (none), `region` (adaptive), or null |
| `runs` | simulations the clearing-time search used |
| `seconds` | compute time of the row, s (not part of the results' identity) |
"""

from __future__ import annotations

__all__ = ["CONTRACT_FIELDS", "FIELDS", "IDENTITY_FIELDS", "arrow_schema", "empty_row"]

CONTRACT_FIELDS = ("trip", "fault_bus", "control", "status", "reason", "cct_s",
                   "certificate_holds", "limiting_machine")
"""The fields of every ``--json`` row, in order (public contract)."""

#: every field and its Arrow type name
FIELDS: dict[str, str] = {
    "trip": "string",
    "fault_bus": "int64",
    "control": "string",
    "status": "string",
    "reason": "string",
    "cct_s": "float64",
    "certificate_holds": "bool",
    "limiting_machine": "int64",
    "key": "string",
    "contingency": "string",
    "margin_s": "float64",
    "stable_at_longest": "bool",
    "largest_c_pu": "float64",
    "largest_c_bus": "int64",
    "c_i_pu": "list<float64>",
    "certificate_method": "string",
    "certificate_failure": "string",
    "cct_certified_s": "float64",
    "certified_method": "string",
    "runs": "int64",
    "seconds": "float64",
}

IDENTITY_FIELDS = tuple(k for k in FIELDS if k != "seconds")
"""The fields two runs of the same study must agree on (``seconds`` is wall time)."""


def empty_row(task) -> dict:  # noqa: ANN001 - toolkit.contingency.study.Task
    """The row of a task with every field present: what the task names, the rest null."""
    row: dict = dict.fromkeys(FIELDS)
    row.update(key=task.key, trip=task.trip, fault_bus=task.fault_bus, control=task.control,
               contingency=None if task.contingency is None else task.contingency.name)
    return row


def arrow_schema():  # noqa: ANN201 - pyarrow.Schema (pyarrow imported on use)
    """The Parquet schema of the rows (pyarrow)."""
    import pyarrow as pa

    types = {"string": pa.string(), "int64": pa.int64(), "float64": pa.float64(),
             "bool": pa.bool_(), "list<float64>": pa.list_(pa.float64())}
    return pa.schema([(name, types[kind]) for name, kind in FIELDS.items()])
