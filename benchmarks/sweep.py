"""Benchmark: contingency sweeps on Dask (issue 12's goals), side by side in one process run.

Run ``python benchmarks/sweep.py [--quick] [--large pandapower-name] [--sizes 10,200,1000]``.

1. NE39, every N-1 branch outage x a fault at both ends x {none, adaptive}, CCT to 2 ms: the
   whole study on a local cluster of 2 workers, cluster start included (goal <= 60 s on 2
   cores); the rows against a serial run of the same study (identical to the CCT tolerance:
   here, every field but the wall time, exactly).
2. Parallel efficiency: the same study on an already started local cluster of 1 and of 2
   workers, each worker warmed by one task per control (:func:`toolkit.contingency.tasks.
   warm_up`: the case loaded, the simulators built), so that the comparison is of the sweep and
   not of process start and imports: goal 2 workers >= 1.8 x one.
3. The robust certificate of the same study (goal <= 10 s) and its verification by the trusted
   base.
4. N-1 certificate status for every outage of a >= 500-generator case (case2869pegase, 510
   machines; screened, 2 workers; goal <= 10 minutes), and the same screen at N = 10, 200,
   1000 (ne39, ne39x20, ne39x100) for the scaling.
5. One CCT search (fault at bus 16 cleared by tripping 16-17) at N = 10 and 200 (and 1000 with
   ``--sizes``).

``--quick`` runs 1-3 only, ``--scale-only`` 4-5 only. The machine has 2 cores; other load on
it shows in the times.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import warnings
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).parent.resolve()]


def _study(name: str, outages: str = "n-1", faults: str | None = "at-ends",
           controls: tuple[str, ...] = ("none", "adaptive"), method: str = "exact"):  # noqa: ANN202
    from toolkit.certificates.build import CertifyOptions
    from toolkit.contingency.run import prepare_setup
    from toolkit.contingency.study import StudySettings, build_study
    from toolkit.importers import resolve_case
    from toolkit.network import operating_point

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        case = resolve_case(name)
        op = operating_point(case)
    settings = StudySettings()
    study = build_study(op, controls, outages, faults, settings=settings)
    setup = prepare_setup(case, op, name, settings, CertifyOptions(), method,
                          contingencies=[c.name for c in study.contingencies]
                          if method == "exact" else ())
    return case, op, study, setup


def _warm_client(workers: int, setup, tasks):  # noqa: ANN001, ANN202 - (Client, LocalCluster)
    """A local cluster whose workers have built the study's case and simulators."""
    import logging

    from distributed import Client, LocalCluster

    from toolkit.contingency.tasks import warm_up

    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR)
    client = Client(cluster)
    client.run(warm_up, setup, list(tasks))
    return client, cluster


def _identity(rows: list[dict]) -> list[dict]:
    from toolkit.contingency.rows import IDENTITY_FIELDS

    return [{k: r[k] for k in IDENTITY_FIELDS} for r in rows]


def ne39_study() -> dict:
    """Sections 1-3."""
    from toolkit.contingency.run import execute, write_robust_certificate

    out: dict = {}
    started = time.perf_counter()
    case, op, study, setup = _study("ne39")
    out["setup_s"] = time.perf_counter() - started
    out["rows"] = len(study.tasks)
    out["computed"] = sum(t.contingency is not None for t in study.tasks)
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        local = execute(study, setup, Path(tmp) / "local", workers=2).rows
        out["local_2_cold_s"] = time.perf_counter() - started + out["setup_s"]
        started = time.perf_counter()
        serial = execute(study, setup, Path(tmp) / "serial", serial=True).rows
        out["serial_s"] = time.perf_counter() - started
        out["identical_local_serial"] = _identity(local) == _identity(serial)
        for workers in (1, 2):
            client, cluster = _warm_client(workers, setup, study.tasks)
            try:
                started = time.perf_counter()
                rows = execute(study, setup, Path(tmp) / f"warm{workers}", client=client).rows
                out[f"warm_{workers}_s"] = time.perf_counter() - started
                out[f"identical_warm_{workers}"] = _identity(rows) == _identity(serial)
            finally:
                client.close()
                cluster.close()
        started = time.perf_counter()
        robust = write_robust_certificate(case, study, setup, Path(tmp) / "robust.json")
        out["robust_s"] = time.perf_counter() - started
        out["robust_holds"] = robust.holds
        out["robust_members"] = len(robust.members)
        from toolkit.verifier.reading import read_any_certificate
        from toolkit.verifier.robust import verify_robust

        started = time.perf_counter()
        verdict = verify_robust(read_any_certificate(Path(tmp) / "robust.json"))
        out["robust_verify_s"] = time.perf_counter() - started
        out["robust_verified"] = verdict.holds
    stable = [r for r in serial if r["control"] == "adaptive" and r["stable_at_longest"]]
    out["adaptive_at_longest"] = len(stable)
    out["adaptive_rows_with_cct"] = sum(r["control"] == "adaptive" and r["cct_s"] is not None
                                        for r in serial)
    return out


def screen_study(name: str, workers: int = 2) -> dict:
    """N-1 certificate status of every outage (screened) on a local cluster."""
    from toolkit.contingency.run import execute

    started = time.perf_counter()
    case, op, study, setup = _study(name, faults=None, controls=("adaptive",), method="screen")
    setup_s = time.perf_counter() - started
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        rows = execute(study, setup, Path(tmp) / "store", workers=workers).rows
        run_s = time.perf_counter() - started
    return {
        "case": name, "machines": len(case.machines), "outages": len(study.tasks),
        "skipped": sum(r["status"] == "skipped" for r in rows),
        "failed": sum(r["status"] == "failed" for r in rows),
        "holds": sum(bool(r["certificate_holds"]) for r in rows),
        "setup_s": setup_s, "run_s": run_s, "total_s": setup_s + run_s,
    }


def cct_search(size: int) -> dict:
    """One CCT search at N machines: build and search times."""
    from toolkit.cases import load_case
    from toolkit.cases.contingency import Contingency
    from toolkit.cases.scenario import TripBranch
    from toolkit.network import operating_point
    from toolkit.simulation.clearing import ClearingTimeSearch

    name = "ne39" if size == 10 else f"ne39x{size // 10}"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        op = operating_point(load_case(name))
    started = time.perf_counter()
    search = ClearingTimeSearch(op, control="none")
    build = time.perf_counter() - started
    started = time.perf_counter()
    result = search.search(Contingency(16, TripBranch(16, 17, 1.1, 1), 1.0, 1.1))
    return {"size": size, "build_s": build, "search_s": time.perf_counter() - started,
            "runs": result.runs, "cct_s": result.cct_s}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="sections 1-3 only")
    parser.add_argument("--scale-only", action="store_true", help="sections 4-5 only")
    parser.add_argument("--large", default="pandapower:case2869pegase")
    parser.add_argument("--sizes", default="10,200,1000",
                        help="N for the screen scaling (CCT searches at those <= 200)")
    args = parser.parse_args()
    if not args.scale_only:
        report_ne39(ne39_study())
    if not args.quick:
        report_scale(args)


def report_ne39(ne39: dict) -> None:
    """Print sections 1-3."""
    print("NE39 study: N-1 x faults at both ends x {none, adaptive}, CCT to 2 ms")
    print(f"  rows {ne39['rows']} ({ne39['computed']} computed, the rest islanding outages)")
    print(f"  local cluster, 2 workers, cold (cluster start and setup included): "
          f"{ne39['local_2_cold_s']:.1f} s   goal <= 60 s: "
          f"{'met' if ne39['local_2_cold_s'] <= 60 else 'MISSED'}")
    print(f"  serial in this process: {ne39['serial_s']:.1f} s")
    ratio = ne39["warm_1_s"] / ne39["warm_2_s"]
    print(f"  warm cluster: 1 worker {ne39['warm_1_s']:.1f} s, 2 workers {ne39['warm_2_s']:.1f}"
          f" s, speed-up {ratio:.2f}x   goal >= 1.8x: {'met' if ratio >= 1.8 else 'MISSED'}")
    same = ne39["identical_local_serial"] and ne39["identical_warm_1"] and \
        ne39["identical_warm_2"]
    print(f"  rows identical between serial, cold local and warm clusters: {same}")
    print(f"  robust certificate over {ne39['robust_members']} contingencies: "
          f"{ne39['robust_s']:.1f} s (holds: {ne39['robust_holds']})   goal <= 10 s: "
          f"{'met' if ne39['robust_s'] <= 10 else 'MISSED'}; trusted-base verification "
          f"{ne39['robust_verify_s']:.1f} s (holds: {ne39['robust_verified']})")
    print(f"  adaptive CCT at the longest fault searched (1 s) in {ne39['adaptive_at_longest']}"
          f" of {ne39['adaptive_rows_with_cct']} contingencies")


def report_scale(args: argparse.Namespace) -> None:
    """Run and print sections 4-5."""
    sizes = [int(s) for s in args.sizes.split(",") if s.strip()]
    print("\nN-1 certificate status of every outage (screen, local cluster of 2 workers)")
    print(f"  {'case':28s} {'N':>5s} {'outages':>8s} {'skipped':>8s} {'failed':>7s} "
          f"{'holds':>6s} {'setup s':>8s} {'run s':>8s}")
    names = [("ne39" if n == 10 else f"ne39x{n // 10}") for n in sizes] + [args.large]
    for name in names:
        r = screen_study(name)
        goal = ""
        if name == args.large:
            goal = f"   goal <= 600 s: {'met' if r['total_s'] <= 600 else 'MISSED'}"
        print(f"  {name:28s} {r['machines']:5d} {r['outages']:8d} {r['skipped']:8d} "
              f"{r['failed']:7d} {r['holds']:6d} {r['setup_s']:8.1f} {r['run_s']:8.1f}{goal}")
    print("\nOne CCT search (fault at 16 cleared by tripping 16-17#1, control none)")
    for size in [n for n in sizes if n <= 200]:
        r = cct_search(size)
        print(f"  N = {r['size']:5d}: build {r['build_s']:.2f} s, search {r['search_s']:.2f} s "
              f"({r['runs']} runs, CCT {r['cct_s']:.3f} s)")


if __name__ == "__main__":
    main()
