"""Scale benchmark of issue 11: the replicated NE39 family and a >= 500-generator MATPOWER case.

Run ``python benchmarks/scale.py`` (all sizes: N = 10, 50, 200, 1000 and case2869pegase, 510
machines; tens of minutes) or e.g. ``python benchmarks/scale.py --sizes 10,50 --steps case,modes``.

Every step runs in its own child process (``multiprocessing``, spawn), which reports its wall
time and its peak resident memory (``resource.getrusage(RUSAGE_SELF).ru_maxrss``), so that no step
inherits another's memory. Steps:

- ``case``: case build + power flow + Kron reduction (:func:`toolkit.network.operating_point`).
- ``simulation``: simulator build and a 20 s ne39 d1 fault run (adaptive control, classical);
  ``benchmarks/scale_simulation.py``'s ``measure_simulation(case)`` when that file exists,
  otherwise :class:`toolkit.simulation.integrate.Simulator` timed directly.
- ``sensitivity``: ``benchmarks/scale_sensitivity.py``'s ``measure_gradient`` (every machine's
  k1 and k2) when present.
- ``bounds``: ``benchmarks/scale_bounds.py``'s ``measure_bounds(case)`` when present.
- ``modes``: the 20 least damped electromechanical modes, open loop, timed from the reduced
  network on (the Kron reduction, part of the case step, is reported apart as ``reduction_s``;
  :func:`toolkit.linear.structured.structured_state_matrix` +
  :func:`toolkit.modal.sparse.least_damped_modes` with its default ``spectrum`` method: every
  eigenvalue by dense QR, eigenvectors of those 20 modes by structured inverse iteration;
  residuals checked inside). ``--modes-method sweep`` times the ARPACK shift-invert sweep instead.
- ``andes``: ANDES (GENCLS) against grac on the same case and data, no control, at 0.01 degree
  against a tight grac reference (``benchmarks/scale_andes.py``), at the sizes given by
  ``--andes-sizes``.

For each step the times are fitted as ``t = a N^p`` by least squares on log t vs log N over the
replicated sizes, and each goal of the issue is printed as met or missed.

OpenBLAS threads: the children run with ``OPENBLAS_NUM_THREADS=1`` unless ``--threads`` says
otherwise (on a machine shared by several jobs, threaded BLAS on small matrices spins and costs
up to 20x in the sweep of ``modes``).
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import multiprocessing as mp
import os
import sys
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPLICATED = {10: "ne39x1", 50: "ne39x5", 200: "ne39x20", 1000: "ne39x100"}
MATPOWER = "pandapower:case2869pegase"

GOALS = (
    # (step, size, metric, limit, text)
    ("simulation", 200, "build_s", 5.0, "simulator build <= 5 s at N = 200"),
    ("simulation", 200, "build_peak_gb", 1.0, "simulator build <= 1 GB at N = 200"),
    ("simulation", 1000, "run_s", 30.0, "20 s fault run <= 30 s at N = 1000"),
    ("simulation", 1000, "peak_gb", 4.0, "20 s fault run <= 4 GB at N = 1000"),
    ("sensitivity", 200, "nominal_runs", 10.0, "k1, k2 gradient at N = 200 <= 10 nominal runs"),
    ("bounds", 200, "seconds", 30.0, "regional C_i, all machines, N = 200 <= 30 s"),
    ("bounds", 1000, "seconds", 600.0, "regional C_i, all machines, N = 1000 <= 10 min"),
    ("modes", 1000, "seconds", 30.0, "20 least damped modes of N = 1000 <= 30 s"),
)


def _module(name: str):  # noqa: ANN202 - a module or None
    path = HERE / f"{name}.py"
    if not path.is_file():
        return None
    spec = importlib.util.spec_from_file_location(f"benchmarks_{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def load(spec: str):  # noqa: ANN201 - Case
    """A case by name: a built-in name or ``pandapower:<function of pandapower.networks>``."""
    if spec.startswith("pandapower:"):
        from toolkit.importers.generic_machines import load_pandapower_case

        return load_pandapower_case(spec.split(":", 1)[1], warn=False)
    from toolkit.cases import load_case

    return load_case(spec)


# --- the steps (each runs in a child) --------------------------------------------------------
def step_case(spec: str) -> dict:
    """Case build + power flow + reduction."""
    from toolkit.network import operating_point

    start = time.perf_counter()
    op = operating_point(load(spec))
    op.reduced  # noqa: B018 - the reduction is the timed work
    return {"seconds": time.perf_counter() - start, "machines": len(op.case.machines),
            "iterations": op.power_flow.iterations}


def step_simulation(spec: str) -> dict:
    """Simulator build and one 20 s fault run (the other engineer's benchmark when present)."""
    other = _module("scale_simulation")
    if other is not None and hasattr(other, "measure_simulation"):
        result = other.measure_simulation(spec)
        return dict(result) if isinstance(result, dict) else vars(result)
    import resource

    from toolkit.model.closed_loop import closed_loop
    from toolkit.network import operating_point
    from toolkit.simulation.integrate import Simulator

    case = load(spec)
    op = operating_point(case)
    scenario = case.scenario("d1") if "d1" in case.scenarios else None
    if scenario is None:
        from toolkit.cases import Scenario
        from toolkit.cases.scenario import ClearFault, Fault

        bus = case.buses[0]
        scenario = Scenario("fault", "bolted fault at the first machine's bus, 0.1 s",
                            (Fault(bus, 1.0), ClearFault(bus, 1.1)))
    start = time.perf_counter()
    sim = Simulator(closed_loop(op, control="adaptive"), scenario, t_end=20.0, dt=0.01)
    build = time.perf_counter() - start
    build_peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
    start = time.perf_counter()
    sim.run()
    return {"build_s": build, "run_s": time.perf_counter() - start, "seconds": build,
            "build_peak_gb": build_peak}


def step_sensitivity(spec: str) -> dict:
    """Gradient of one metric with respect to every machine's k1 and k2."""
    other = _module("scale_sensitivity")
    if other is None:
        return {"skipped": "benchmarks/scale_sensitivity.py is absent"}
    timing = other.measure_gradient(load(spec) if spec.startswith("pandapower:") else spec)
    out = dict(vars(timing)) if hasattr(timing, "__dict__") else dict(timing._asdict())
    out["seconds"] = out.get("gradient_s", float("nan"))
    out["nominal_runs"] = out.get("ratio", float("nan"))
    return out


def step_bounds(spec: str) -> dict:
    """Regional bounds C_i of every machine."""
    other = _module("scale_bounds")
    if other is not None and hasattr(other, "measure_bounds"):
        result = other.measure_bounds(spec)
        return dict(result) if isinstance(result, dict) else vars(result)
    if other is not None and hasattr(other, "measure_window") and spec.startswith("ne39x"):
        result = dict(other.measure_window(10 * int(spec[5:])))
        result.setdefault("seconds", result.get("seconds_total", result.get("time_s")))
        return result
    return {"skipped": "benchmarks/scale_bounds.py has no measure_bounds / measure_window"}


def step_modes(spec: str) -> dict:
    """The 20 least damped electromechanical modes of the open loop."""
    from toolkit.linear.structured import structured_state_matrix
    from toolkit.modal.sparse import least_damped_modes
    from toolkit.network import operating_point

    op = operating_point(load(spec))
    start = time.perf_counter()
    op.reduced  # noqa: B018 - the Kron reduction, timed in the case step too: reported apart
    reduction = time.perf_counter() - start
    start = time.perf_counter()
    system = structured_state_matrix(op)
    build = time.perf_counter() - start
    result = least_damped_modes(system, count=min(20, system.n_machines - 1),
                                method=os.environ.get("GRAC_MODES_METHOD", "spectrum"))
    seconds = time.perf_counter() - start
    least = result.modes[0]
    return {"seconds": seconds, "reduction_s": reduction, "matrix_s": build,
            "method": result.method,
            "states": system.n_states, "shifts": len(result.shifts),
            "complete": result.complete, "residual": result.residual,
            "zeta_20": result.zeta_max,
            "least_damped": f"{least.freq_hz:.3f} Hz, zeta {least.damping_ratio:.4f}"}


def step_andes(spec: str) -> dict:
    """ANDES against grac, per-run time ratio at 0.01 degree."""
    other = _module("scale_andes")
    return other.measure_andes(spec)


STEPS = {"case": step_case, "simulation": step_simulation, "sensitivity": step_sensitivity,
         "bounds": step_bounds, "modes": step_modes, "andes": step_andes}


def _child(step: str, spec: str, queue) -> None:  # noqa: ANN001 - multiprocessing queue
    import resource
    import warnings

    warnings.simplefilter("ignore")
    try:
        out = STEPS[step](spec)
    except Exception as error:  # reported, the benchmark goes on
        out = {"error": f"{type(error).__name__}: {error}",
               "trace": traceback.format_exc(limit=3)}
    out["peak_gb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6  # kB on Linux
    queue.put(out)


def run_step(step: str, spec: str, timeout: float) -> dict:
    """One step in a fresh child process: its result with ``peak_gb`` and ``wall_s``."""
    context = mp.get_context("spawn")
    queue = context.Queue()
    start = time.perf_counter()
    process = context.Process(target=_child, args=(step, spec, queue))
    process.start()
    try:
        out = queue.get(timeout=timeout)
    except Exception:
        process.kill()
        out = {"error": f"timed out after {timeout:g} s"}
    process.join()
    out["wall_s"] = time.perf_counter() - start
    return out


def fit_exponent(sizes: list[int], seconds: list[float]) -> float:
    """p of the least-squares fit ``log t = log a + p log N`` (NaN with fewer than 2 points)."""
    import numpy as np

    pairs = [(n, t) for n, t in zip(sizes, seconds, strict=True)
             if t is not None and math.isfinite(t) and t > 0]
    if len(pairs) < 2:
        return float("nan")
    x, y = np.log([p[0] for p in pairs]), np.log([p[1] for p in pairs])
    return float(np.polyfit(x, y, 1)[0])


def _main_metric(result: dict) -> float | None:
    for key in ("seconds", "run_s", "gradient_s"):
        value = result.get(key)
        if isinstance(value, int | float):
            return float(value)
    return None


def main(argv: list[str] | None = None) -> None:
    """Run the chosen steps at the chosen sizes, print the table, the fits and the goals."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="10,50,200,1000",
                        help="replicated NE39 sizes N (multiples of 10)")
    parser.add_argument("--steps", default="case,simulation,sensitivity,bounds,modes,andes")
    parser.add_argument("--matpower", action=argparse.BooleanOptionalAction, default=True,
                        help=f"also run the MATPOWER case {MATPOWER}")
    parser.add_argument("--andes-sizes", default="10,50",
                        help="sizes at which ANDES is compared (it is slow at large N)")
    parser.add_argument("--timeout", type=float, default=1800.0, help="per step, s")
    parser.add_argument("--threads", default="1", help="OPENBLAS_NUM_THREADS of the children")
    parser.add_argument("--modes-method", default="spectrum", choices=("spectrum", "sweep"),
                        help="method of the modes step (toolkit.modal.sparse)")
    args = parser.parse_args(argv)
    os.environ["OPENBLAS_NUM_THREADS"] = args.threads
    os.environ["GRAC_MODES_METHOD"] = args.modes_method
    sizes = [int(s) for s in args.sizes.split(",") if s]
    steps = [s for s in args.steps.split(",") if s]
    andes_sizes = {int(s) for s in args.andes_sizes.split(",") if s}
    specs = [(n, f"ne39x{n // 10}") for n in sizes]
    if args.matpower:
        specs.append((510, MATPOWER))
    results: dict[tuple[str, str], dict] = {}
    print(f"{'step':<12} {'case':<28} {'N':>5} {'time (s)':>10} {'peak (GB)':>10}  details")
    for step in steps:
        for n, spec in specs:
            if step == "andes" and (n not in andes_sizes or spec == MATPOWER):
                continue
            out = run_step(step, spec, args.timeout)
            results[(step, spec)] = out
            metric = _main_metric(out)
            details = {k: v for k, v in out.items()
                       if k not in ("seconds", "peak_gb", "wall_s", "trace")}
            shown = "-" if metric is None else f"{metric:.3f}"
            print(f"{step:<12} {spec:<28} {n:>5} {shown:>10} {out['peak_gb']:>10.2f}  "
                  f"{details}", flush=True)
    print()
    for step in steps:
        pairs = [(n, _main_metric(results.get((step, spec), {})))
                 for n, spec in specs if spec != MATPOWER and (step, spec) in results]
        if len(pairs) >= 2:
            exponent = fit_exponent([p[0] for p in pairs], [p[1] for p in pairs])
            print(f"fitted exponent of {step}: time ~ N^{exponent:.2f} "
                  f"(sizes {', '.join(str(p[0]) for p in pairs)})")
    print()
    by_size = dict(specs)
    for step, n, metric, limit, text in GOALS:
        if step not in steps:
            continue
        out = results.get((step, by_size.get(n, "")))
        value = None if out is None else out.get(metric)
        if not isinstance(value, int | float) or (isinstance(value, float) and
                                                  not math.isfinite(value)):
            reason = "not measured" if out is None else out.get("error") or out.get("skipped") \
                or f"no {metric}"
            print(f"goal {text}: not measured ({reason})")
            continue
        print(f"goal {text}: {'met' if value <= limit else 'missed'} ({metric} = {value:.3g})")
    for (step, spec), out in results.items():
        if step == "andes" and "ratio" in out:
            ratio = out["ratio"]
            print(f"goal grac >= 20x faster than ANDES per run ({spec}): "
                  f"{'met' if ratio >= 20 else 'missed'} (ANDES / grac = {ratio:.1f}x)")


if __name__ == "__main__":
    main()
