"""Cases: networks with their machine data, damping and named scenarios.

Built-in cases load by name with :func:`load_case`; importers for MATPOWER files, pandapower nets
and ANDES cases are in :mod:`toolkit.importers`.
"""

from toolkit.lazy import lazy_exports

__all__ = [
    "BUILTIN_CASES",
    "Case",
    "ClearFault",
    "CloseBranch",
    "ExciterRecord",
    "Fault",
    "MachineRecord",
    "NetworkState",
    "Scenario",
    "TripBranch",
    "load_case",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "BUILTIN_CASES": "toolkit.cases.builtin",
    "load_case": "toolkit.cases.builtin",
    "Case": "toolkit.cases.case",
    "ExciterRecord": "toolkit.cases.records",
    "MachineRecord": "toolkit.cases.records",
    "ClearFault": "toolkit.cases.scenario",
    "CloseBranch": "toolkit.cases.scenario",
    "Fault": "toolkit.cases.scenario",
    "NetworkState": "toolkit.cases.scenario",
    "Scenario": "toolkit.cases.scenario",
    "TripBranch": "toolkit.cases.scenario",
})
