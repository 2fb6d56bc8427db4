"""Importers: MATPOWER files, pandapower nets and (with the ``andes`` extra) ANDES cases.

Each returns a :class:`~toolkit.cases.case.Case`. Machine data come from a CSV in the format of
``ne39_machines.csv`` (MATPOWER, pandapower) or from the case's GENCLS/GENROU models (ANDES).
"""

from toolkit.importers.andes_case import from_andes
from toolkit.importers.matpower import from_matpower
from toolkit.importers.pandapower_net import from_pandapower
from toolkit.importers.resolve import resolve_case

__all__ = ["from_andes", "from_matpower", "from_pandapower", "resolve_case"]
