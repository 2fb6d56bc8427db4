"""Start-up cost of the ``grac`` commands, whole processes, against a typer/pydantic/rich baseline.

Each command runs in a fresh process several times; the table gives the median CPU time (user +
system, from ``os.wait4``) and the median wall time. The goals of issue 10 ("a lean command
line"):

- ``grac --help`` and ``grac verify CERT.json`` within 1.5x the CPU of
  ``python -c "import typer, pydantic, rich"``;
- ``grac certify ne39`` under 1.5 s CPU warm (proof results and the case cached) and under 4 s
  cold (an empty cache folder each run).

The caches live in temporary folders (``GRAC_CACHE_DIR``): the user's cache is neither read nor
written. Run: ``python benchmarks/cli.py [--repeats N] [--cold-repeats N]``. Not a test: tests
never assert on time.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

# benchmarks/proofs.py would shadow the proofs package: keep this folder off the import path
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from rich.console import Console
from rich.table import Table

BASELINE = "python -c 'import typer, pydantic, rich'"
#: the goals: (row, limit, kind) with kind "ratio" (x baseline CPU) or "cpu" (s)
GOALS = (
    ("grac --help", 1.5, "ratio"),
    ("grac verify CERT.json", 1.5, "ratio"),
    ("grac certify ne39 (warm)", 1.5, "cpu"),
    ("grac certify ne39 (cold)", 4.0, "cpu"),
)


@dataclass(frozen=True)
class Timing:
    """Medians over the runs of one command: CPU (user + sys) and wall time, s."""

    label: str
    runs: int
    cpu: float
    wall: float


def grac_command() -> list[str]:
    """The ``grac`` console script of this interpreter's environment (else ``python -m``)."""
    script = Path(sys.executable).with_name("grac")
    return [str(script)] if script.exists() else [sys.executable, "-m", "toolkit.cli.main"]


def run_once(argv: list[str], env: dict[str, str], cwd: Path) -> tuple[float, float]:
    """Run one process to its end: (CPU s of the process and its waited-for children, wall s).

    Raises
    ------
    RuntimeError
        If the process fails (its stderr is in the message).
    """
    with tempfile.TemporaryFile() as errors:
        start = time.perf_counter()
        process = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                   stderr=errors, env=env, cwd=cwd)
        _, status, usage = os.wait4(process.pid, 0)
        wall = time.perf_counter() - start
        process.returncode = os.waitstatus_to_exitcode(status)
        if process.returncode != 0:
            errors.seek(0)
            text = errors.read().decode("utf-8", "replace").strip()
            raise RuntimeError(f"{' '.join(argv)} exited with {process.returncode}: {text}")
    return usage.ru_utime + usage.ru_stime, wall


def measure(label: str, argv: list[str], repeats: int, env: dict[str, str], cwd: Path,
            fresh_cache: Path | None = None) -> Timing:
    """Median CPU and wall time of ``repeats`` runs; ``fresh_cache``: an empty cache each run."""
    cpu, wall = [], []
    for k in range(max(1, repeats)):
        run_env = dict(env)
        if fresh_cache is not None:
            folder = fresh_cache / f"run{k}"
            folder.mkdir()
            run_env["GRAC_CACHE_DIR"] = str(folder)
        c, w = run_once(argv, run_env, cwd)
        cpu.append(c)
        wall.append(w)
    return Timing(label, len(cpu), statistics.median(cpu), statistics.median(wall))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs per command (default 5)")
    parser.add_argument("--cold-repeats", type=int, default=3,
                        help="runs of the cold certify (default 3)")
    args = parser.parse_args()
    grac = grac_command()
    python = sys.executable
    with tempfile.TemporaryDirectory(prefix="grac-bench-") as tmp:
        work = Path(tmp)
        warm_cache = work / "cache"
        cold_caches = work / "cold"
        cold_caches.mkdir()
        env = {k: v for k, v in os.environ.items() if k != "GRAC_CACHE_DIR"}
        env["GRAC_CACHE_DIR"] = str(warm_cache)
        certificate = work / "c.json"
        certify = [*grac, "certify", "ne39", "--out", str(certificate)]
        # fills the warm cache (proof results, ne39) and writes the certificate verify reads
        run_once(certify, env, work)
        rows = [
            measure("python -c pass", [python, "-c", "pass"], args.repeats, env, work),
            measure(BASELINE, [python, "-c", "import typer, pydantic, rich"], args.repeats,
                    env, work),
            measure("grac --help", [*grac, "--help"], args.repeats, env, work),
            measure("grac verify CERT.json", [*grac, "verify", str(certificate)], args.repeats,
                    env, work),
            measure("grac certify ne39 (warm)", certify, args.repeats, env, work),
            measure("grac certify ne39 (cold)", certify, args.cold_repeats, env, work,
                    fresh_cache=cold_caches),
        ]
    baseline = next(r for r in rows if r.label == BASELINE)
    table = Table(title="grac start-up: whole processes, medians")
    for column in ("command", "runs", "CPU s (user+sys)", "wall s", "CPU / baseline"):
        table.add_column(column, justify="left" if column == "command" else "right")
    for r in rows:
        table.add_row(r.label, str(r.runs), f"{r.cpu:.3f}", f"{r.wall:.3f}",
                      f"{r.cpu / baseline.cpu:.2f}x")
    console = Console()
    console.print(table)
    by_label = {r.label: r for r in rows}
    for label, limit, kind in GOALS:
        timing = by_label[label]
        if kind == "ratio":
            value, goal = timing.cpu / baseline.cpu, f"<= {limit:g}x baseline CPU"
            shown = f"{value:.2f}x"
            met = value <= limit
        else:
            value, goal = timing.cpu, f"< {limit:g} s CPU"
            shown = f"{value:.2f} s"
            met = value < limit
        console.print(f"{label}: {shown} ({goal}): {'met' if met else 'MISSED'}")


if __name__ == "__main__":
    main()
