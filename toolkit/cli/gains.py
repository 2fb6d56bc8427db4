"""``grac gains CASE --d-range LO HI``: admissible gain regions, certified V_1 dissipation rates.

Every gain the command takes or prints is on each machine's own base (pu of its rating S_m per
rad for k1, per rad/s for k2), like ``--gains``, ``--k1``, ``--k2``, ``--d-range`` and
``--damping``: ``k_sys = k S_m / S_b`` (:func:`toolkit.units.gain_on_system_base`). The JSON
keeps the library's fields: ``k1``, ``k2``, ``k1_max``, ``k2_max`` and ``region`` on the system
base, ``k1_pu``, ``k2_pu``, ``k_max_pu`` on the machine base.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from toolkit.cli.options import (
    CaseArgument,
    DampingOption,
    DyrOption,
    IbrAsOption,
    JsonOption,
    MachineDefaultsOption,
    MachinesOption,
)
from toolkit.errors import InputError
from toolkit.gains.constants import DEFAULT_K_MAX

DRangeOption = Annotated[
    tuple[float, float],
    typer.Option("--d-range", help="Unknown damping deviation d in [LO, HI], pu power per pu "
                 "speed on each machine's own base (like --damping and the gains).",
                 metavar="LO HI"),
]
KMaxOption = Annotated[
    float,
    typer.Option("--k-max", help="Bound on k1 (pu/rad) and k2 (pu s/rad) on each machine's "
                 "own base (pu of its rating S_m, like --gains, --k1 and --k2).", metavar="K"),
]
PlotOption = Annotated[
    Path | None,
    typer.Option("--plot", help="Save a figure of the regions (one panel per machine).",
                 metavar="FILE.png"),
]


def gains(
    case: CaseArgument,
    d_range: DRangeOption,
    k_max: KMaxOption = DEFAULT_K_MAX,
    damping: DampingOption = None,
    machines: MachinesOption = None,
    dyr: DyrOption = None,
    ibr_as: IbrAsOption = None,
    machine_defaults: MachineDefaultsOption = None,
    json_output: JsonOption = False,
    plot: PlotOption = None,
) -> None:
    """Admissible (k1, k2) per machine for d in [LO, HI], gains maximising the certified V_1
    dissipation rate alpha (dV/dt <= -alpha V_1; not a decay rate of the state), the rates.

    Gains and regions are shown on each machine's own base (the base --gains takes).
    """
    from toolkit.cli.output import emit_json, print_table, print_warnings, stdout, use_file_backend
    from toolkit.gains.region import GAIN_BOUND_RANGE_PU, MAX_DEVIATION_PU, gain_problem
    from toolkit.gains.report import gain_report
    from toolkit.importers.resolve import resolve_case
    from toolkit.network.operating_point import operating_point
    from toolkit.network.plausibility import plausibility_warnings

    lo, hi = d_range
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise InputError(f"--d-range must be two finite numbers (got {lo:g} {hi:g}).")
    if lo > hi:
        raise InputError(f"--d-range is inverted: LO = {lo:g} > HI = {hi:g}.")
    if max(abs(lo), abs(hi)) > MAX_DEVIATION_PU:
        raise InputError(f"--d-range must lie within +-{MAX_DEVIATION_PU:g} pu (got {lo:g} "
                         f"{hi:g}): larger values overflow the gain formulas.")
    k_lo, k_hi = GAIN_BOUND_RANGE_PU
    if not (math.isfinite(k_max) and k_lo <= k_max <= k_hi):
        raise InputError(f"--k-max must lie in [{k_lo:g}, {k_hi:g}] pu (got {k_max:g}): outside "
                         "it the dissipation-rate formulas overflow.")
    resolved = resolve_case(case, machines=machines, damping=damping, addfile=dyr,
                     ibr_as=ibr_as, machine_defaults=machine_defaults)
    resolved.M_over_D()  # one clear error when a machine the controller needs has D = 0
    problem = gain_problem(resolved, d_range, k_max)
    warnings = plausibility_warnings(operating_point(resolved))
    print_warnings(warnings)
    if plot is not None and plot.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise InputError(f"--plot must name a .png, .pdf or .svg file (got {plot}).")
    records = gain_report(problem)
    if plot is not None:
        use_file_backend()
        import matplotlib.pyplot as plt

        from toolkit.gains.plot import plot_regions

        try:
            plt.close(plot_regions(problem, plot))
        except OSError as error:
            raise InputError(f"cannot write {error.filename}: {error.strerror}") from None
    if json_output:
        emit_json({"case": resolved.name, "d_range_pu": list(d_range), "k_max_pu": k_max,
                   "units": {"gains": "pu/rad, pu s/rad (system base; k1_pu, k2_pu and "
                             "k_max_pu on each machine's own base)", "d": "pu s/rad",
                             "alpha": "1/s"},
                   "machines": records, "warnings": warnings})
        return
    rows = [
        (r["bus"], f"{r['M_over_D']:.4g}", f"{r['k1_pu']:.4g}", f"{r['k2_pu']:.4g}",
         "-" if r["alpha"] is None else f"{r['alpha']:.5g}", f"{r['alpha_cap']:.5g}",
         f"{r['paper_lambda1']:.4g}", "yes" if r["verified"] else "NO")
        for r in records
    ]
    print_table(
        f"{resolved.name}: d in [{d_range[0]:g}, {d_range[1]:g}] pu, |k| <= {k_max:g} pu, "
        "all on each machine's own base",
        ("bus", "M/D s", "k1 (pu/rad, machine base)", "k2 (pu s/rad, machine base)",
         "V_1 dissipation rate α (1/s)", "2D/M", "paper λ1", "ok"),
        rows,
    )
    stdout.print("admissible regions (each machine's own base, k1 in pu/rad, k2 in pu s/rad):")
    for r in records:
        text, paper = machine_base_region(r)
        stdout.print(f"  bus {r['bus']}: {text}; paper: {paper}")
    if plot is not None:
        stdout.print(f"figure: {plot}")


def machine_base_region(record: dict) -> tuple[str, str]:
    """A machine's region and the paper's, as text on the machine's own base.

    The region of :func:`toolkit.gains.region.region_description` is ``k2 > c_d / k1 - d`` on
    the system base; with ``k = r k_pu`` (``r = S_m / S_b``, the ratio of ``k1`` to ``k1_pu``)
    it reads ``k2_pu > (c_d / r^2) / k1_pu - d / r``, and the paper's ``k2 > |d|`` reads
    ``k2_pu > |d| / r``.
    """
    r = record["k1"] / record["k1_pu"]
    region = record["region"]
    ends = [(e["coefficient"] / r**2, e["offset"] / r) for e in region["boundary"]]
    text = "k1 > 0 and k2 > max(" + ", ".join(
        f"{c:.4g}/k1 {'+' if o >= 0 else '-'} {abs(o):.4g}" for c, o in ends) + ")"
    return text, f"k1 > 0 and k2 > {region['paper']['k2_min'] / r:.4g}"
