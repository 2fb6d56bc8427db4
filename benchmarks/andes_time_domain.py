"""grac's detailed models (GENROU, exciters, governors) against ANDES in the time domain.

Run ``python benchmarks/andes_time_domain.py`` (about nine minutes, most of it ANDES at its
finest steps; needs the ``andes`` extra);
``--write-docs`` also writes ``docs/generated/andes_time_domain.md``.

Both simulators read the same file, ANDES's ``kundur/kundur_full.xlsx`` (four GENROU machines,
each with an EXDC2 exciter and a TGOV1 governor): grac through its importer with
``model="detailed"`` and no control (``P_m`` command constant, the governors' droop acting),
ANDES with its own models. Disturbances, 10 s each:

- ``andes``: the file's own event, line 8-9 circuit 2 opened at 2 s;
- ``fault``: a fault at bus 8 (ANDES's ``Fault``, shunt ``j 1e-4`` pu) from 1.0 to 1.1 s, added
  to both (and again with the exciters' regulator limits out of reach in both).

and ANDES's IEEE 14-bus case as PSS/E raw + dyr (saturated GENROU, ESST3A, EXST1, TGOV1, IEEEG1)
with its own events, its stabilisers switched off in ANDES (grac has none).

The accuracy is the largest difference over the 10 s of any machine's angle relative to machine 1
(degrees; ANDES's samples interpolated to grac's 0.01 s grid), grac at rtol = atol = 1e-8 (and
1e-10, to show it has converged), ANDES's fixed-step trapezoidal method at several steps. Target
(issue 15): <= 0.05 degree. The table also gives how far the ``genrou`` model (the same machines
with the exciters and governors left out: constant field voltage and P_m on the shaft) is from
ANDES, to show that the exciters' and governors' dynamics are what is being matched, and the
largest distance between the eigenvalues of grac's linearised detailed model and ANDES EIG's.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

TARGET_DEG = 0.05
T_END = 10.0
FAULT_BUS, FAULT_ON, FAULT_OFF = 8, 1.0, 1.1
RUNS = (
    # (case, disturbance, ANDES steps, exciter limits removed)
    ("kundur", "andes", (1 / 30, 0.01, 0.005, 0.002), False),
    ("kundur", "fault", (0.01, 0.002, 0.001, 0.0005), False),
    ("kundur", "fault", (0.005, 0.002), True),
    ("ieee14", "andes", (0.01, 0.005, 0.002), False),
)
DOC = Path(__file__).resolve().parents[1] / "docs" / "generated" / "andes_time_domain.md"


def kundur_file() -> Path:
    """ANDES's Kundur case with GENROU, EXDC2 and TGOV1."""
    import andes

    return Path(andes.get_case("kundur/kundur_full.xlsx"))


def ieee14_files() -> tuple[Path, Path]:
    """ANDES's IEEE 14-bus case as PSS/E raw + dyr (GENROU, ESST3A, EXST1, TGOV1, IEEEG1)."""
    import andes

    return Path(andes.get_case("ieee14/ieee14.raw")), Path(andes.get_case("ieee14/ieee14.dyr"))


def stabilisers_off(ss) -> None:  # noqa: ANN001 - andes.System
    """Switch off the power system stabilisers (grac has none)."""
    for name in ("IEEEST", "ST2CUT"):
        model = getattr(ss, name)
        model.u.v[:] = [0] * len(model.u.v)


def scenarios(case):  # noqa: ANN001, ANN201 - Case, dict of Scenario
    """The file's own event and the added bus fault, as grac scenarios."""
    from toolkit.cases.scenario import ClearFault, Fault, Scenario
    from toolkit.simulation.andes_bridge import ANDES_FAULT_REACTANCE

    fault = Scenario("fault", f"fault at bus {FAULT_BUS}, {FAULT_ON}-{FAULT_OFF} s", (
        Fault(FAULT_BUS, FAULT_ON, impedance=1j * ANDES_FAULT_REACTANCE),
        ClearFault(FAULT_BUS, FAULT_OFF)))
    return {"andes": case.scenarios["andes"], "fault": fault}


def add_fault(ss) -> None:  # noqa: ANN001 - andes.System
    """Add the bus fault to an ANDES system and disable the file's line trip."""
    from toolkit.simulation.andes_bridge import ANDES_FAULT_REACTANCE

    ss.add("Fault", {"bus": FAULT_BUS, "tf": FAULT_ON, "tc": FAULT_OFF,
                     "xf": ANDES_FAULT_REACTANCE, "rf": 0.0})
    ss.Toggle.u.v[:] = [0] * len(ss.Toggle.u.v)


NO_LIMIT = 99.0
"""Regulator limit (pu) standing for "no limit" in the runs without exciter limits."""


def remove_limits_andes(ss) -> None:  # noqa: ANN001 - andes.System
    """Set the EXDC2 regulator limits out of reach."""
    ss.EXDC2.VRMAX.v[:] = [NO_LIMIT] * len(ss.EXDC2.VRMAX.v)
    ss.EXDC2.VRMIN.v[:] = [-NO_LIMIT] * len(ss.EXDC2.VRMIN.v)


def remove_limits(case):  # noqa: ANN001, ANN201 - Case
    """The case with its EXDC2 regulator limits out of reach."""
    from dataclasses import replace

    dynamics = case.dynamics
    exciters = tuple(replace(r, VRmax=NO_LIMIT, VRmin=-NO_LIMIT) for r in dynamics.exciters)
    return replace(case, dynamics=replace(dynamics, exciters=exciters))


def eigenvalue_difference(path: Path, case) -> tuple[float, int]:  # noqa: ANN001
    """Largest distance (1/s) between grac's and ANDES EIG's eigenvalues of the detailed model,
    matched one to one (and their number)."""
    import contextlib
    import io
    import logging

    import andes
    import numpy as np
    from scipy.optimize import linear_sum_assignment

    from toolkit.linear import linearise
    from toolkit.network import operating_point

    andes.config_logger(stream_level=logging.ERROR)
    with contextlib.redirect_stdout(io.StringIO()):
        ss = andes.load(str(path), setup=True, no_output=True, default_config=True)
        ss.PFlow.run()
        ss.EIG.run()
    theirs = np.asarray(ss.EIG.mu)
    ours = np.linalg.eigvals(linearise(operating_point(case), model="detailed").system.A)
    distance = np.abs(theirs[:, None] - ours[None, :])
    rows, cols = linear_sum_assignment(distance)
    return float(distance[rows, cols].max()), int(ours.size)


def measure() -> dict:
    """Every row of the table: disturbance, ANDES step, grac's difference at two tolerances."""
    import numpy as np

    from toolkit.importers.andes_case import from_andes
    from toolkit.model.closed_loop import closed_loop
    from toolkit.network import operating_point
    from toolkit.simulation.andes_bridge import andes_file_run, relative_difference_deg
    from toolkit.simulation.integrate import Simulator

    path = kundur_file()
    raw, dyr = ieee14_files()
    cases = {"kundur": (path, None, from_andes(path)),
             "ieee14": (raw, dyr, from_andes(raw, addfile=dyr))}
    rows = []
    for case_name, name, steps, no_limits in RUNS:
        file, addfile, case = cases[case_name]
        this = remove_limits(case) if no_limits else case
        op = operating_point(this)
        scenario = scenarios(this)[name]
        runs = {}
        for model, rtol in (("detailed", 1e-8), ("detailed", 1e-10), ("genrou", 1e-8)):
            sim = Simulator(closed_loop(op, model=model, control="none"), scenario, T_END, 0.01,
                            rtol=rtol, atol=rtol)
            start = time.perf_counter()
            runs[(model, rtol)] = sim.run()
            runs[(model, rtol, "s")] = time.perf_counter() - start
        exact = runs[("detailed", 1e-10)]
        swing = float(np.rad2deg(np.ptp(exact.delta - exact.delta[:, [0]], axis=0).max()))

        def edit(ss, name=name, no_limits=no_limits, case_name=case_name) -> None:  # noqa: ANN001
            if name == "fault":
                add_fault(ss)
            if no_limits:
                remove_limits_andes(ss)
            if case_name == "ieee14":
                stabilisers_off(ss)

        for step in steps:
            run = andes_file_run(file, T_END, step, addfile=addfile, edit=edit)

            def diff(key: tuple, run=run, runs=runs) -> float:
                traj = runs[key]
                return relative_difference_deg(run.t, run.delta, traj.t, traj.delta, 0)

            rows.append({
                "case": case_name,
                "scenario": name + (" (no exciter limits)" if no_limits else ""),
                "andes_step": step, "diff_8": diff(("detailed", 1e-8)),
                "diff_10": diff(("detailed", 1e-10)), "diff_genrou": diff(("genrou", 1e-8)),
                "grac_s": runs[("detailed", 1e-8, "s")], "andes_s": run.seconds,
                "swing_deg": swing,
            })
    eig, n_eig = eigenvalue_difference(path, cases["kundur"][2])
    own = [r for r in rows if r["scenario"] == "andes" and r["case"] == "kundur"]
    ieee14 = [r for r in rows if r["case"] == "ieee14"]
    return {"rows": rows, "max_diff_deg": own[-1]["diff_8"], "finest_step": own[-1]["andes_step"],
            "machines": len(cases["kundur"][2].machines), "eig_diff": eig, "eigenvalues": n_eig,
            "ieee14_diff_deg": ieee14[-1]["diff_8"], "ieee14_step": ieee14[-1]["andes_step"]}


def markdown(result: dict) -> str:
    """The table of :func:`measure` as the generated docs page."""
    lines = [
        "<!-- generated by benchmarks/andes_time_domain.py --write-docs: do not edit -->",
        "",
        f"Kundur (`kundur/kundur_full.xlsx`, {result['machines']} GENROU machines, each with "
        f"EXDC2 and TGOV1), {T_END:g} s without control, grac's `detailed` model against "
        "ANDES. Largest difference of any machine's angle relative to machine 1, degrees "
        f"(target {TARGET_DEG} degree). On the file's own disturbance, at ANDES's step "
        f"{result['finest_step']:g} s: **{result['max_diff_deg']:.4f} degree**. The "
        f"{result['eigenvalues']} eigenvalues of the linearised model agree with ANDES EIG's "
        f"within {result['eig_diff']:.1e} 1/s. IEEE 14-bus (`ieee14/ieee14.raw` + `.dyr`: "
        "five saturated GENROU machines, four ESST3A and one EXST1 exciters, three TGOV1 and two "
        "IEEEG1 governors; its two stabilisers switched off in ANDES, grac having none), the "
        f"file's own events, at ANDES's step {result['ieee14_step']:g} s: "
        f"**{result['ieee14_diff_deg']:.4f} degree**.",
        "",
        "| case | disturbance | ANDES step (s) | grac rtol 1e-8 (deg) | grac rtol 1e-10 (deg) "
        "| `genrou`, no exciters or governors (deg) | angle swing (deg) | grac run (s) "
        "| ANDES run (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        lines.append(
            f"| {r['case']} | {r['scenario']} | {r['andes_step']:.4g} | {r['diff_8']:.4f} "
            f"| {r['diff_10']:.4f} | {r['diff_genrou']:.2f} | {r['swing_deg']:.1f} "
            f"| {r['grac_s']:.2f} | {r['andes_s']:.1f} |")
    lines += [
        "",
        "`andes`: the file's events (Kundur: line 8-9 circuit 2 opened at 2 s; ieee14: line 1-2 "
        "circuit 1 opened at 1 s and reclosed at 1.1 s); `fault` (Kundur): a fault at bus "
        f"{FAULT_BUS} (shunt j 1e-4 pu) from {FAULT_ON} to {FAULT_OFF} s, added to both (the "
        "line trip off). During the fault the regulators of machines 3 and 4 reach their upper "
        "limit V_Rmax; ANDES switches its anti-windup limiter at its steps, so its error there "
        "shrinks only in proportion to the step, and with the limits out of reach "
        f"(V_R within +-{NO_LIMIT:g} pu, in both) the difference is that of the file's event. "
        "The `genrou` column: the same machines with constant field voltage and P_m (no "
        "exciters, no governors) against ANDES with them. The swing is the largest range over "
        "the run of an angle relative to machine 1 (grac, rtol 1e-10).",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    start = time.perf_counter()
    result = measure()
    text = markdown(result)
    print(text)
    if "--write-docs" in sys.argv:
        DOC.write_text(text)
        print(f"wrote {DOC}")
    print(f"({time.perf_counter() - start:.1f} s)")
    if result["max_diff_deg"] > TARGET_DEG:
        sys.exit(1)
