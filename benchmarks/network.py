"""Benchmark: ne39 case load, power flow and reductions, against pandapower's own power flow.

Run ``python benchmarks/network.py``. Every step is timed in the same process, repeated, and the
median is reported with its ratio to pandapower's ``runpp`` on the same network.
"""

from __future__ import annotations

import copy
import warnings

import pandapower as pp
from rich.console import Console
from rich.table import Table

from toolkit.benchmarking import median_time as _median_time
from toolkit.cases import load_case
from toolkit.network import operating_point
from toolkit.network.powerflow import solve_power_flow

REPEATS = 20


def median_time(function) -> float:
    """Median wall time (s) of ``function()`` over REPEATS runs after one warm-up."""
    return _median_time(function, REPEATS)[0]


def main() -> None:
    """Time each step and print the table."""
    warnings.simplefilter("ignore")
    case = load_case("ne39")
    op = operating_point(case)
    d1 = case.scenario("d1")

    def pandapower_runpp() -> None:
        net = copy.deepcopy(case.net)
        pp.runpp(net, numba=False, tolerance_mva=1e-8, init="dc")

    timings = {
        "pandapower runpp (peer)": median_time(pandapower_runpp),
        "grac load_case('ne39')": median_time(lambda: load_case("ne39")),
        "grac power flow": median_time(lambda: solve_power_flow(case)),
        "grac operating point + intact reduction": median_time(
            lambda: operating_point(case).reduced
        ),
        "grac one reduction (intact)": median_time(lambda: op.reduce()),
        "grac d1 fault-on + post-fault reductions": median_time(
            lambda: (op.reduce(d1.fault_on), op.reduce(d1.post_fault))
        ),
    }
    peer = timings["pandapower runpp (peer)"]
    table = Table(title=f"ne39 network layer, median of {REPEATS} runs")
    table.add_column("step")
    table.add_column("time (ms)", justify="right")
    table.add_column("ratio to pandapower runpp", justify="right")
    for step, seconds in timings.items():
        table.add_row(step, f"{seconds * 1e3:.2f}", f"{seconds / peer:.2f}")
    Console().print(table)


if __name__ == "__main__":
    main()
