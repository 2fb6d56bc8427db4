"""Contingency studies: N-1 outages and faults as data, computed on Dask, stored in Parquet.

:mod:`~toolkit.contingency.study` turns outage and fault sets (or a study file,
:mod:`~toolkit.contingency.study_file`) into tasks; :mod:`~toolkit.contingency.tasks` computes a
chunk of tasks (critical clearing times, certificates) in any process;
:mod:`~toolkit.contingency.engine` runs the chunks serially, on a local Dask cluster or on any
Dask scheduler, streaming rows into a :class:`~toolkit.contingency.store.ResultStore`.
"""

from toolkit.lazy import lazy_exports

__all__ = [
    "ResultStore",
    "Study",
    "StudySettings",
    "SweepSetup",
    "build_study",
    "run_study",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "ResultStore": "toolkit.contingency.store",
    "Study": "toolkit.contingency.study",
    "StudySettings": "toolkit.contingency.study",
    "build_study": "toolkit.contingency.study",
    "SweepSetup": "toolkit.contingency.tasks",
    "run_study": "toolkit.contingency.engine",
})
