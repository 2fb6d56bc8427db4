"""Markdown tables of an operating point, used by the docs (regenerated and compared by a test).

Run ``python -m toolkit.network.report`` to rewrite ``docs/generated/ne39_operating_point.md``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from toolkit.network.operating_point import OperatingPoint


def operating_point_markdown(op: OperatingPoint) -> str:
    """A Markdown table of the machines' data and operating point.

    H on each machine's own base (its rating S_m shown), everything else on the system base.
    """
    case = op.case
    positive = np.all(case.D[case.dynamic] > 0)
    ratio = case.M_over_D() if positive else np.full(len(case.machines), np.nan)
    lines = [
        "| machine | bus | S_m (MVA) | H (s, machine base) | M (pu s²/rad) | D (pu s/rad) "
        "| M/D (s) | E (pu) | δ0 (deg) | P_m0 (pu) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for k, machine in enumerate(case.machines):
        lines.append(
            f"| {machine.machine} | {machine.bus} | {machine.mva_base:g} | {machine.H_s:.2f} "
            f"| {case.M[k]:.4f} "
            f"| {case.D[k]:.5f} | {ratio[k]:.2f} | {op.E[k]:.4f} "
            f"| {np.rad2deg(op.delta0[k]):.3f} | {op.Pm0[k]:.4f} |"
        )
    residual = np.abs(op.reduced.electrical_power(op.E, op.delta0) - op.Pm0).max()
    lines.append("")
    shown = "below 1e-10 pu" if residual < 1e-10 else f"{residual:.1e} pu"
    lines.append(
        f"Largest |P_e(E, δ0) − P_m0| on the intact reduced network: {shown} "
        f"(power flow converged in {op.power_flow.iterations} Newton iterations)."
    )
    return "\n".join(lines) + "\n"


GENERATED = Path("docs/generated/ne39_operating_point.md")


def main() -> None:
    """Write the ne39 table of the docs."""
    from toolkit.cases import load_case
    from toolkit.network.operating_point import operating_point

    target = Path(sys.argv[1]) if len(sys.argv) > 1 else GENERATED
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(operating_point_markdown(operating_point(load_case("ne39"))))


if __name__ == "__main__":
    main()
