"""The network layer: power flow, operating point and Kron-reduced networks."""

from toolkit.lazy import lazy_exports

__all__ = [
    "BranchOutage",
    "OperatingPoint",
    "OutageReduction",
    "PowerFlow",
    "ReducedNetwork",
    "branch_outages",
    "bus_admittance",
    "electrical_power",
    "kron_reduce",
    "operating_point",
    "solve_power_flow",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "electrical_power": "toolkit.network.electrical_power",
    "OperatingPoint": "toolkit.network.operating_point",
    "operating_point": "toolkit.network.operating_point",
    "PowerFlow": "toolkit.network.data",
    "solve_power_flow": "toolkit.network.powerflow",
    "ReducedNetwork": "toolkit.network.data",
    "bus_admittance": "toolkit.network.reduction",
    "kron_reduce": "toolkit.network.reduction",
    "BranchOutage": "toolkit.network.outages",
    "OutageReduction": "toolkit.network.outages",
    "branch_outages": "toolkit.network.outages",
})
