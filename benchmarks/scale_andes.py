"""grac against ANDES per run on a large case with the same classical (GENCLS) data.

Run ``python benchmarks/scale_andes.py ne39x5`` (or through ``benchmarks/scale.py``). Both
simulate ne39's disturbance d1 (in copy 0 of a replicated case) without control for 20 s, the
bolted fault given ANDES's fault reactance in both (:func:`toolkit.simulation.andes_bridge.
with_andes_fault`). Accuracy: the largest error of any machine's angle relative to bus 39's,
degrees, against grac at rtol = atol = 1e-10. grac runs at the loosest of rtol 1e-6 .. 1e-9
meeting 0.01 degree, ANDES (fixed step, its trapezoidal DAE solver) at the largest step of
1/30, 0.01, 0.005, 0.002 and 0.001 s meeting it. The ratio is ANDES's ``TDS.run`` time over
grac's median run time (builds excluded on both sides).
"""

from __future__ import annotations

import sys
import time

TARGET_DEG = 0.01
T_END = 20.0
ANDES_STEPS = (1 / 30, 0.01, 0.005, 0.002, 0.001)
GRAC_RTOLS = (1e-6, 1e-7, 1e-8, 1e-9)


def measure_andes(spec: str, reference_bus: int = 39) -> dict:
    """Per-run times of grac and ANDES at 0.01 degree on one case, and their ratio.

    Parameters
    ----------
    spec : str
        A built-in case name (``ne39x5``).
    reference_bus : int
        Bus of the machine the angles are taken relative to.

    Returns
    -------
    dict
        ``grac_s``, ``grac_rtol``, ``grac_err_deg``, ``andes_s``, ``andes_step``,
        ``andes_err_deg``, ``ratio`` (ANDES / grac), ``machines``.
    """
    import numpy as np

    from toolkit.benchmarking import median_time
    from toolkit.cases import load_case
    from toolkit.model.closed_loop import closed_loop
    from toolkit.network import operating_point
    from toolkit.simulation.andes_bridge import andes_run, relative_difference_deg, with_andes_fault
    from toolkit.simulation.integrate import Simulator

    op = operating_point(load_case(spec))
    scenario = with_andes_fault(op.case.scenario("d1"))
    k = list(op.case.buses).index(reference_bus)
    loop = closed_loop(op, control="none")
    exact = Simulator(loop, scenario, T_END, 0.01, rtol=1e-10, atol=1e-10).run()

    def error(delta: np.ndarray) -> float:
        relative = delta - delta[:, [k]]
        return float(np.rad2deg(np.abs(relative - (exact.delta - exact.delta[:, [k]])).max()))

    grac = None
    for rtol in GRAC_RTOLS:
        sim = Simulator(loop, scenario, T_END, 0.01, rtol=rtol, atol=rtol / 10)
        err = error(sim.run().delta)
        if err <= TARGET_DEG:
            seconds = median_time(sim.run, 3)[0]
            grac = (rtol, seconds, err)
            break
    if grac is None:
        raise RuntimeError("no grac tolerance meets 0.01 degree")
    andes = None
    for step in ANDES_STEPS:
        run = andes_run(op, scenario, T_END, step)
        err = relative_difference_deg(run.t, run.delta, exact.t, exact.delta, k)
        if err <= TARGET_DEG:
            andes = (step, run.seconds, err)
            break
    if andes is None:
        raise RuntimeError("no ANDES step meets 0.01 degree")
    return {"machines": len(op.case.machines), "grac_rtol": grac[0], "grac_s": grac[1],
            "grac_err_deg": grac[2], "andes_step": andes[0], "andes_s": andes[1],
            "andes_err_deg": andes[2], "ratio": andes[1] / grac[1], "seconds": grac[1]}


if __name__ == "__main__":
    start = time.perf_counter()
    print(measure_andes(sys.argv[1] if len(sys.argv) > 1 else "ne39x1"))
    print(f"({time.perf_counter() - start:.1f} s)")
