"""Benchmark: certify ne39 and verify the certificate, in the same process.

Run ``python benchmarks/certify.py``. Targets: certify under 5 s, verify under 1 s. The peers are
the parts of a certificate measured separately: the proof obligations, the operating point and
the bounds, so the table shows where the time goes.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

# benchmarks/proofs.py would shadow the proofs package that certify imports
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).parent.resolve()]

from rich.console import Console
from rich.table import Table

from toolkit.benchmarking import median_time
from toolkit.bounds.problem import bound_problem
from toolkit.bounds.regional import regional_bounds
from toolkit.cases import load_case
from toolkit.certificates import (
    CertifyOptions,
    certify,
    dump_certificate,
    parse_certificate,
    verify,
)
from toolkit.certificates.build import proof_obligations
from toolkit.network import operating_point


def main() -> None:
    """Time certify and verify for ne39 (global and regional) and print the table."""
    case = load_case("ne39")
    rows = []
    first = time.perf_counter()
    certificate = certify(case)
    rows.append(("certify ne39 (first call: proofs, builds)", time.perf_counter() - first))
    t, certificate = median_time(lambda: certify(case), repeats=3, warmup=False)
    rows.append(("certify ne39 (global bound, proofs included)", t))
    t, _ = median_time(proof_obligations, repeats=3, warmup=False)
    rows.append(("  of which: the proof obligations", t))
    t, op = median_time(lambda: operating_point(case), repeats=3, warmup=False)
    rows.append(("  of which: power flow and reduction", t))
    text = dump_certificate(certificate)
    t, parsed = median_time(lambda: parse_certificate(text), repeats=5, warmup=False)
    rows.append(("parse the certificate file", t))
    t, result = median_time(lambda: verify(parsed), repeats=5, warmup=False)
    assert result.holds
    rows.append(("verify (file alone, exact)", t))
    t, result = median_time(lambda: verify(parsed, case=case), repeats=3, warmup=False)
    assert result.holds
    rows.append(("verify --case ne39", t))
    obligations = proof_obligations()
    options = CertifyOptions(theta_deg=30.0, auto=True, d_range_pu=(-0.5, 0.5))
    t, regional = median_time(lambda: certify(case, options, obligations=obligations),
                              repeats=3, warmup=False)
    rows.append(("certify ne39 --theta 30 --auto --d-range -0.5 0.5 (proofs cached)", t))
    t, _ = median_time(lambda: regional_bounds(bound_problem(op), 30.0), repeats=3, warmup=False)
    rows.append(("  of which: regional SDP bounds with exact verification", t))
    regional_parsed = parse_certificate(dump_certificate(regional))
    t, _ = median_time(lambda: verify(regional_parsed), repeats=3, warmup=False)
    rows.append(("verify the regional certificate", t))
    table = Table(title="grac certify / verify, ne39 (median of 3 to 5 runs)")
    table.add_column("step")
    table.add_column("time (s)", justify="right")
    table.add_column("target", justify="right")
    targets = {1: "< 5 s", 5: "< 1 s"}
    for k, (name, seconds) in enumerate(rows):
        table.add_row(name, f"{seconds:.3f}", targets.get(k, ""))
    Console().print(table)


if __name__ == "__main__":
    main()
