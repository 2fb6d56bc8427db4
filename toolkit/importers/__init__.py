"""Importers: MATPOWER files, pandapower nets and (with the ``andes`` extra) ANDES cases.

Each returns a :class:`~toolkit.cases.case.Case`. Machine data come from a CSV in the format of
``ne39_machines.csv`` (MATPOWER, pandapower) or from the case's GENCLS/GENROU models (ANDES).
"""

from toolkit.lazy import lazy_exports

__all__ = ["from_andes", "from_matpower", "from_pandapower", "resolve_case"]

__getattr__, __dir__ = lazy_exports(__name__, {
    "from_andes": "toolkit.importers.andes_case",
    "from_matpower": "toolkit.importers.matpower",
    "from_pandapower": "toolkit.importers.pandapower_net",
    "resolve_case": "toolkit.importers.resolve",
})
