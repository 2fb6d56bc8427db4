"""Helpers shared by the proof scripts: running one script as ``python -m proofs.NAME``."""

from __future__ import annotations

from collections.abc import Sequence

from toolkit.symbolic.obligation import Obligation


def main(obligations: Sequence[Obligation]) -> int:
    """Run the obligations of one script and print each claim; returns an exit code."""
    code = 0
    for ob in obligations:
        r = ob.run()
        print(f"== {r.id} ({r.paper_ref}): {r.status}  [{r.seconds:.2f} s]")
        print(f"   paper: {r.statement}")
        if r.correction:
            print(f"   correct: {r.correction}")
        for line in r.detail.splitlines():
            print(f"   {line}")
        if r.status in ("inconclusive", "error"):
            code = 1
    return code
