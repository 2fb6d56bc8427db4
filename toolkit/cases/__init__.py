"""Cases: networks with their machine data, damping and named scenarios.

Built-in cases load by name with :func:`load_case`; importers for MATPOWER files, pandapower nets
and ANDES cases are in :mod:`toolkit.importers`.
"""

from toolkit.cases.builtin import BUILTIN_CASES, load_case
from toolkit.cases.case import Case
from toolkit.cases.records import ExciterRecord, MachineRecord
from toolkit.cases.scenario import ClearFault, Fault, NetworkState, Scenario, TripBranch

__all__ = [
    "BUILTIN_CASES",
    "Case",
    "ClearFault",
    "ExciterRecord",
    "Fault",
    "MachineRecord",
    "NetworkState",
    "Scenario",
    "TripBranch",
    "load_case",
]
