"""The network layer: power flow, operating point and Kron-reduced networks."""

from toolkit.network.electrical_power import electrical_power
from toolkit.network.operating_point import OperatingPoint, operating_point
from toolkit.network.powerflow import PowerFlow, solve_power_flow
from toolkit.network.reduction import ReducedNetwork, bus_admittance, kron_reduce

__all__ = [
    "OperatingPoint",
    "PowerFlow",
    "ReducedNetwork",
    "bus_admittance",
    "electrical_power",
    "kron_reduce",
    "operating_point",
    "solve_power_flow",
]
