"""``grac proofs``: run every symbolic obligation of the paper and report what holds.

Exit code 0 when every obligation is proved, refuted (a counterexample that satisfies the printed
hypotheses) or corrected (such a counterexample and a proved correction); 1 when any is
inconclusive (a printed check failed without such a counterexample) or raised. The results come
from the user cache while the proof sources are unchanged (:mod:`toolkit.symbolic.cache`);
``--no-cache`` runs every proof again and refreshes the cache.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from toolkit.errors import InputError, VerificationFailed


def proofs(
    json_output: Annotated[
        bool, typer.Option("--json", help="Print the results as JSON on stdout.")
    ] = False,
    report: Annotated[
        Path | None, typer.Option("--report", help="Write a Markdown report to this file.")
    ] = None,
    no_cache: Annotated[
        bool, typer.Option("--no-cache", help="Run every proof again and refresh the cache.")
    ] = False,
) -> None:
    """Check every step of the paper's Lyapunov derivation with sympy (proved/refuted/corrected)."""
    from toolkit.cli.output import emit_json, print_table
    from toolkit.symbolic.cache import cached_results
    from toolkit.symbolic.obligation import Status
    from toolkit.symbolic.report import render_markdown, table_rows
    from toolkit.symbolic.runner import all_settled

    if report is not None and report.exists() and report.is_dir():
        raise InputError(f"--report {report} is a directory, not a file.")
    if report is not None and not report.parent.exists():
        raise InputError(f"the directory of --report {report} does not exist.")
    results = cached_results(use_cache=not no_cache)
    if report is not None:
        from toolkit.atomic import write_text_atomic

        write_text_atomic(report, render_markdown(results))
    if json_output:
        emit_json([r.to_json() for r in results])
    else:
        print_table("Obligations of Jiang et al. (1994)", ["id", "paper", "status", "time"],
                    table_rows(results))
    if not all_settled(results):
        # ``typer.Exit(code=1)`` would be swallowed by ``main.run`` (``standalone_mode=False``
        # returns the code instead of exiting); VerificationFailed is mapped to exit code 1.
        bad = [r.id for r in results if r.status in (Status.INCONCLUSIVE, Status.ERROR)]
        raise VerificationFailed(f"{len(bad)} obligation(s) not settled: {', '.join(bad)}.")
