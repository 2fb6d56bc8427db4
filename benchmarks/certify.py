"""Benchmark: certify ne39 and verify the certificate, in the same process.

Run ``python benchmarks/certify.py``. Targets: certify under 5 s, verify under 1 s. The peers are
the parts of a certificate measured separately: the proof obligations, the operating point and
the bounds, so the table shows where the time goes.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

# benchmarks/proofs.py would shadow the proofs package that certify imports
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).parent.resolve()]

from rich.console import Console
from rich.table import Table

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
from toolkit.certificates.build import _obligations
from toolkit.network import operating_point


def timed(function, repeats: int = 3) -> tuple[float, object]:
    """Median wall time in s of ``function()`` and its last result."""
    samples, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples), result


def main() -> None:
    """Time certify and verify for ne39 (global and regional) and print the table."""
    case = load_case("ne39")
    rows = []
    first = time.perf_counter()
    certificate = certify(case)
    rows.append(("certify ne39 (first call: proofs, builds)", time.perf_counter() - first))
    t, certificate = timed(lambda: certify(case))
    rows.append(("certify ne39 (global bound, proofs included)", t))
    t, _ = timed(_obligations)
    rows.append(("  of which: the proof obligations", t))
    t, op = timed(lambda: operating_point(case))
    rows.append(("  of which: power flow and reduction", t))
    text = dump_certificate(certificate)
    t, parsed = timed(lambda: parse_certificate(text), repeats=5)
    rows.append(("parse the certificate file", t))
    t, result = timed(lambda: verify(parsed), repeats=5)
    assert result.holds
    rows.append(("verify (file alone, exact)", t))
    t, result = timed(lambda: verify(parsed, case=case))
    assert result.holds
    rows.append(("verify --case ne39", t))
    obligations = _obligations()
    options = CertifyOptions(theta_deg=30.0, auto=True, d_range_pu=(-0.5, 0.5))
    t, regional = timed(lambda: certify(case, options, obligations=obligations))
    rows.append(("certify ne39 --theta 30 --auto --d-range -0.5 0.5 (proofs cached)", t))
    t, _ = timed(lambda: regional_bounds(bound_problem(op), 30.0))
    rows.append(("  of which: regional SDP bounds with exact verification", t))
    regional_parsed = parse_certificate(dump_certificate(regional))
    t, _ = timed(lambda: verify(regional_parsed))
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
