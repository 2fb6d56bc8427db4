"""Benchmark: 28 cases nobody here wrote, through `grac network`, `grac eig` and `grac certify`.

Run ``python benchmarks/real_cases.py`` (``--write`` also writes
``docs/generated/real_cases.md``; ``--only NAME`` runs the cases whose name contains NAME). The
cases: pandapower's MATPOWER networks (``pandapower:NAME``, typical machine data by rating), the
cases ANDES ships (xlsx, and PSS/E raw + dyr pairs), a MATPOWER file ANDES ships with
``--machine-defaults typical`` and a pandapower json net. Each command runs as a subprocess, as a
user runs it; ``certify`` gets ``--damping 1`` where the case's data have D = 0 (the controller
needs D > 0), stated in the table. An outcome is "ok" when the command ran to its end: exit 0,
or for ``certify`` exit 1 with the certificate written (the theorem's conditions checked and not
all met, which is a result, not a failure).

The classical eigenvalues (no control) are compared with ANDES EIG on the same data: an ANDES
system built from grac's solved operating point (every bus, branch, shunt and load, one PV or
Slack and one GENCLS per machine, each unit of a bus with its own output), each eigenvalue of
ANDES matched to the nearest of grac's. Certify runs on every case that reaches a power flow (a
case counts as end to end only when all three commands ran: ``ok`` in each column).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import logging
import math
import os
import subprocess
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).parent.resolve()]

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
OUTPUT = ROOT / "docs" / "generated" / "real_cases.md"
ANDES_OFFSET = 1e-8
"""What ANDES's Line adds to every branch's r and x, pu."""
EIG_TOLERANCE = 1e-5
"""Goal for the largest eigenvalue difference with ANDES EIG, 1/s."""


@dataclass
class RealCase:
    """One case: the CLI spec and the extra options it needs."""

    name: str
    spec: str
    options: tuple[str, ...] = ()
    outcome: dict = field(default_factory=dict)


def real_cases(json_net: Path) -> list[RealCase]:
    """The 28 cases (the pandapower json is written to ``json_net`` first)."""
    pandapower = ["case4gs", "case5", "case6ww", "case9", "case14", "case24_ieee_rts", "case30",
                  "case39", "case57", "case118", "case300",
                  "case_illinois200"]
    cases = [RealCase(f"pandapower {n}", f"pandapower:{n}") for n in pandapower]
    andes_files = ["kundur/kundur_full.xlsx", "ieee14/ieee14_full.xlsx", "ieee39/ieee39_full.xlsx",
                   "npcc/npcc.xlsx", "5bus/pjm5bus.xlsx", "smib/SMIB.xlsx", "wecc/wecc_full.xlsx"]
    cases += [RealCase(f"ANDES {f}", f"andes:{f}") for f in andes_files]
    cases.append(RealCase("ANDES ieee14/ieee14_pvd1.xlsx", "andes:ieee14/ieee14_pvd1.xlsx",
                          ("--ibr-as", "load")))
    cases.append(RealCase("ANDES wscc9/wscc9.xlsx (power flow only)", "andes:wscc9/wscc9.xlsx",
                          ("--machine-defaults", "typical")))
    import andes

    for raw, dyr in [("kundur/kundur.raw", "kundur/kundur_full.dyr"),
                     ("ieee14/ieee14.raw", "ieee14/ieee14.dyr"),
                     ("npcc/npcc.raw", "npcc/npcc_full.dyr"),
                     ("nordic44/N44_BC.raw", "nordic44/N44_BC.dyr"),
                     ("wecc/wecc.raw", "wecc/wecc_full.dyr")]:
        cases.append(RealCase(f"PSS/E {raw} + {Path(dyr).name}", f"andes:{raw}",
                              ("--dyr", andes.get_case(dyr))))
    cases.append(RealCase("MATPOWER case5.m (ANDES), typical machines",
                          andes.get_case("matpower/case5.m"), ("--machine-defaults", "typical")))
    cases.append(RealCase("pandapower json (case9 saved by to_json)", str(json_net),
                          ("--machine-defaults", "typical")))
    return cases


def _grac(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, COLUMNS="200")
    return subprocess.run([sys.executable, "-m", "toolkit.cli.main", *args], capture_output=True,
                          text=True, env=env, cwd=ROOT, timeout=1800)


def _last_error(result: subprocess.CompletedProcess) -> str:
    lines = [ln for ln in result.stderr.strip().splitlines()
             if ln.startswith(("error:", "verification failed:"))]
    text = lines[-1] if lines else (result.stderr.strip().splitlines() or ["?"])[-1]
    return text[:160]


def andes_eigenvalue_difference(op) -> float:  # noqa: ANN001 - OperatingPoint
    """Largest distance of an ANDES EIG eigenvalue to the nearest of grac's classical ones, 1/s."""
    import andes
    from pandapower.pypower.idx_brch import (
        BR_B,
        BR_G,
        BR_R,
        BR_STATUS,
        BR_X,
        F_BUS,
        SHIFT,
        T_BUS,
        TAP,
    )
    from pandapower.pypower.idx_bus import BS, BUS_TYPE, GS, REF

    from toolkit.linear import linearise

    andes.config_logger(stream_level=logging.CRITICAL)
    case, pf = op.case, op.power_flow
    base = pf.base_mva
    ss = andes.System(default_config=True, no_output=True)
    ss.config.freq = case.f_hz
    ss.config.mva = base
    ss.PFlow.config.tol = 1e-10
    numbers = pf.bus_number
    alive = [i for i in range(numbers.size) if pf.in_service[i] and numbers[i] >= 0]
    aux = {i: 10 ** 7 + i for i in range(numbers.size) if numbers[i] < 0 and pf.in_service[i]}
    label = {i: int(numbers[i]) for i in alive} | aux
    for i in list(alive) + list(aux):
        v = pf.voltage[i]
        ss.add("Bus", {"idx": label[i], "name": f"bus{label[i]}", "Vn": 100.0, "v0": abs(v),
                       "a0": float(np.angle(v))})
        gs, bs = pf.bus_table[i, GS], pf.bus_table[i, BS]
        if gs or bs:
            ss.add("Shunt", {"bus": label[i], "Vn": 100.0, "g": gs / base, "b": bs / base})
    table = pf.branch_table
    for row in range(table.shape[0]):
        if table[row, BR_STATUS].real <= 0:
            continue
        ratio = table[row, TAP].real or 1.0
        ss.add("Line", {
            "idx": f"L{row}", "bus1": label[int(table[row, F_BUS].real)],
            "bus2": label[int(table[row, T_BUS].real)], "Vn1": 100.0, "Vn2": 100.0,
            # ANDES's Line adds 1e-8 pu to r and x (y = 1 / ((r + 1e-8) + j (x + 1e-8))): take
            # it off, so that both have the same branch admittance
            "r": table[row, BR_R].real - ANDES_OFFSET, "x": table[row, BR_X].real - ANDES_OFFSET,
            "b": table[row, BR_B].real, "g": table[row, BR_G].real,
            "tap": ratio, "phi": math.radians(table[row, SHIFT].real),
            "trans": int(ratio != 1.0 or table[row, SHIFT].real != 0.0)})
    for i in list(alive) + list(aux):
        if pf.load[i] != 0:
            # constant power in ANDES's power flow at any voltage, as in pandapower's
            ss.add("PQ", {"bus": label[i], "Vn": 100.0, "p0": pf.load[i].real,
                          "q0": pf.load[i].imag, "vmin": 1e-3, "vmax": 1e3})
    slack_done = False
    output = op.terminal_voltage * np.conj(op.current)
    for k, m in enumerate(case.machines):
        i = pf.index_of(m.bus)
        v = pf.voltage[i]
        common = {"idx": f"G{k}", "bus": m.bus, "Vn": 100.0, "Sn": m.mva_base,
                  "p0": output[k].real, "q0": output[k].imag, "v0": abs(v), "pmax": 999.0,
                  "pmin": -999.0, "qmax": 999.0, "qmin": -999.0}
        if pf.bus_table[i, BUS_TYPE] == REF and not slack_done:
            ss.add("Slack", {**common, "a0": float(np.angle(v))})
            slack_done = True
        else:
            ss.add("PV", common)
        ss.add("GENCLS", {"idx": f"GC{k}", "bus": m.bus, "gen": f"G{k}", "Sn": m.mva_base,
                          "Vn": 100.0, "fn": case.f_hz, "M": 2.0 * m.H_s,
                          "D": float(case.damping_pu[k]), "ra": m.ra_pu, "xd1": m.xdp_pu})
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()), \
            contextlib.redirect_stderr(io.StringIO()):
        warnings.simplefilter("ignore")
        ss.setup()
        ss.PFlow.run()
        ss.EIG.run()
    mu = np.asarray(ss.EIG.mu)
    ours = linearise(op, "none").modes().eigenvalues
    if mu.size != ours.size:
        raise RuntimeError(f"ANDES has {mu.size} eigenvalues, grac {ours.size}")
    return max(float(np.min(np.abs(ours - v))) for v in mu)


def run_case(case: RealCase, workdir: Path) -> dict:
    """Run the three commands and the ANDES comparison on one case; the outcome row."""
    from toolkit.importers.resolve import resolve_case
    from toolkit.network.operating_point import operating_point

    out: dict = {"case": case.name}
    start = time.perf_counter()
    network = _grac("network", case.spec, *case.options, "--json")
    out["network"] = "ok" if network.returncode == 0 else f"exit {network.returncode}: " \
        f"{_last_error(network)}"
    machines, d_zero = None, False
    if network.returncode == 0:
        data = json.loads(network.stdout)
        machines = len(data["machines"])
        d_zero = any(m["D"] is not None and m["D"] <= 0 for m in data["machines"])
    out["machines"] = machines
    eig = _grac("eig", case.spec, *case.options, "--json")
    out["eig"] = "ok" if eig.returncode == 0 else f"exit {eig.returncode}: {_last_error(eig)}"
    if machines is None:
        out["certify"] = "not run (grac network failed)"
    else:
        certificate = workdir / f"cert{abs(hash(case.name))}.json"
        extra = ("--damping", "1") if d_zero else ()
        result = _grac("certify", case.spec, *case.options, *extra, "--out", str(certificate))
        note = " (--damping 1: the data give D = 0)" if d_zero else ""
        if result.returncode == 0:
            out["certify"] = "ok, holds" + note
        elif result.returncode == 1 and certificate.is_file():
            failed = _last_error(result).removeprefix("verification failed: ")
            out["certify"] = f"ok, does not hold ({failed[:90]})" + note
        else:
            out["certify"] = f"exit {result.returncode}: {_last_error(result)}" + note
    try:
        extra = dict(zip(case.options[::2], case.options[1::2], strict=True))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            resolved = resolve_case(case.spec, addfile=extra.get("--dyr"),
                                    ibr_as=extra.get("--ibr-as"),
                                    machine_defaults=extra.get("--machine-defaults"))
            out["andes_eig"] = andes_eigenvalue_difference(operating_point(resolved))
    except Exception as error:  # a case that fails above fails here too; say why
        out["andes_eig"] = f"n/a ({type(error).__name__}: {str(error)[:80]})"
    out["seconds"] = time.perf_counter() - start
    return out


def _ran(row: dict) -> bool:
    return all(str(row[k]).startswith("ok") for k in ("network", "eig", "certify"))


def andes_power_flow(raw: str, dyr: str) -> tuple[bool, int]:
    """Whether ANDES's own power flow of a raw + dyr pair converges, and its iterations."""
    import andes

    andes.config_logger(stream_level=logging.CRITICAL)
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()), \
            contextlib.redirect_stderr(io.StringIO()):
        warnings.simplefilter("ignore")
        system = andes.load(andes.get_case(raw), addfile=andes.get_case(dyr), setup=True,
                            no_output=True, default_config=True)
        system.PFlow.run()
    return bool(system.PFlow.converged), int(system.PFlow.niter)


def markdown(rows: list[dict], nordic: tuple[bool, int] | None = None) -> str:
    """The outcome table as Markdown (``nordic``: :func:`andes_power_flow` of Nordic44)."""
    ran = sum(_ran(r) for r in rows)
    eig = [r["andes_eig"] for r in rows if isinstance(r["andes_eig"], float)]
    within = sum(d <= EIG_TOLERANCE for d in eig)
    lines = [
        "Generated by `python benchmarks/real_cases.py --write`. Eigenvalues: the largest "
        "distance of an ANDES EIG eigenvalue (ANDES GENCLS system built from grac's operating "
        "point, loads at constant power in its power flow) to the nearest of grac's classical "
        "ones (no control), 1/s.",
        "",
        f"**{ran} of {len(rows)} cases run all three commands end to end; {within} of {len(eig)} "
        f"compared cases have eigenvalues within {EIG_TOLERANCE:g} 1/s of ANDES EIG.**",
        "",
        "| case | machines | network | eig | certify | max abs(λ - λ_ANDES) (1/s) | time (s) |",
        "|---|---:|---|---|---|---:|---:|",
    ]
    for r in rows:
        d = r["andes_eig"]
        shown = f"{d:.1e}" if isinstance(d, float) else d
        lines.append(f"| {r['case']} | {r['machines'] if r['machines'] is not None else '-'} | "
                     f"{r['network']} | {r['eig']} | {r['certify']} | {shown} | "
                     f"{r['seconds']:.0f} |".replace("\n", " "))
    if nordic is not None:
        converged, iterations = nordic
        lines += ["", "Nordic44 (`N44_BC.raw` + `N44_BC.dyr`) as ANDES reads it: ANDES's own "
                  f"power flow {'converges' if converged else 'does not converge'} "
                  f"(`PFlow.run()`, {iterations} iterations)"
                  + ("." if converged else ", and neither does grac's (pandapower's): the case "
                     "fails before any grac model.")]
    lines += ["", "NPCC has several units on buses 23 and 54: network, eigenvalues and "
              "`grac certify` run, the certificate naming each machine by its bus and unit "
              "(`54#2`); certificates with a fault-on scenario are refused on it (the "
              "simulation does not support several units on one bus yet)."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> list[dict]:
    """Run the benchmark, print the table, and with ``--write`` write the Markdown page."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help=f"write {OUTPUT}")
    parser.add_argument("--only", help="run only the cases whose name contains this")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        import pandapower as pp
        import pandapower.networks as networks

        json_net = workdir / "case9_net.json"
        pp.to_json(networks.case9(), str(json_net))
        for case in real_cases(json_net):
            if args.only and args.only not in case.name:
                continue
            row = run_case(case, workdir)
            rows.append(row)
            print(f"{row['case']}: network {row['network']}; eig {row['eig']}; certify "
                  f"{row['certify']}; ANDES {row['andes_eig']}; {row['seconds']:.0f} s",
                  flush=True)
    nordic = None
    if any("nordic44" in r["case"] for r in rows):
        nordic = andes_power_flow("nordic44/N44_BC.raw", "nordic44/N44_BC.dyr")
    text = markdown(rows, nordic)
    print(text)
    if args.write:
        OUTPUT.write_text(text, encoding="utf-8")
    return rows


if __name__ == "__main__":
    main()
