"""Run the paper's obligations (the explicit list in :mod:`proofs.all`) and time each one."""

from __future__ import annotations

from collections.abc import Sequence

from toolkit.symbolic.obligation import Obligation, Result, Status

__all__ = ["all_obligations", "run_all", "all_settled"]


def all_obligations() -> list[Obligation]:
    """The obligations of every proof script, in the order of ``proofs.all.MODULES``."""
    import proofs.all

    return list(proofs.all.OBLIGATIONS)


def run_all(obligations: Sequence[Obligation] | None = None) -> list[Result]:
    """Run obligations (default: all) and return their results with timings (s)."""
    return [ob.run() for ob in (all_obligations() if obligations is None else obligations)]


def all_settled(results: Sequence[Result]) -> bool:
    """True when every result is proved, refuted or corrected (nothing inconclusive/error).

    An inconclusive result is a printed check that failed without an accepted counterexample
    (e.g. one outside the printed hypotheses): not settled.
    """
    return all(r.status in (Status.PROVED, Status.REFUTED, Status.CORRECTED) for r in results)
