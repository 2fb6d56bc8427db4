"""Data types of a proof obligation: the paper's statement, the checks, and the outcome.

An obligation is built by a proof script in :mod:`proofs` with :class:`Proof`. Every check records
a step (a claim in words plus whether sympy established it). The status is *computed* from the
recorded steps, never declared:

- ``proved``: every check of the printed statement succeeded and nothing was flagged;
- ``refuted``: a counterexample to the printed statement was verified exactly (a correction,
  if given, must be proved as well);
- ``corrected``: the printed statement is wrong or incomplete, and every check of the corrected
  statement succeeded;
- ``inconclusive``: a printed check failed and neither a verified counterexample nor a proved
  correction explains it, or a check of the correction failed;
- ``error``: the script raised.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # sympy is imported where it is used: results read from the cache need none
    import sympy as sp

__all__ = [
    "Status",
    "Step",
    "Counterexample",
    "Result",
    "Proof",
    "Obligation",
]


class Status(StrEnum):
    """Outcome of one obligation."""

    PROVED = "proved"
    REFUTED = "refuted"
    CORRECTED = "corrected"
    INCONCLUSIVE = "inconclusive"
    ERROR = "error"


#: Relations a counterexample can exhibit: the expression, evaluated exactly, satisfies it.
_RELATIONS: dict[str, Callable[[Any], bool]] = {
    ">0": lambda v: bool(v > 0),
    "<0": lambda v: bool(v < 0),
    "<=0": lambda v: bool(v <= 0),
    "!=0": lambda v: bool(v != 0),
}


@dataclass(frozen=True)
class Step:
    """One named claim of a proof and whether it was established.

    Parameters
    ----------
    claim : str
        The claim in words (may contain ``$...$`` math).
    holds : bool
        Whether the check established the claim.
    part : str
        ``"printed"`` (a claim of the paper), ``"correction"`` (a claim of the corrected
        statement) or ``"note"`` (supporting fact).
    evidence : str
        Short description of the certificate (e.g. the simplified difference).
    """

    claim: str
    holds: bool
    part: str = "printed"
    evidence: str = ""


@dataclass(frozen=True)
class Counterexample:
    """Exact rational values at which an expression violates the printed statement.

    Parameters
    ----------
    description : str
        What the counterexample shows, in words.
    expression : sympy.Expr
        The expression whose value refutes the statement.
    values : Mapping[sympy.Symbol, sympy.Rational]
        Exact values of every free symbol of ``expression``.
    relation : str
        One of ``">0"``, ``"<0"``, ``"<=0"``, ``"!=0"``: the value satisfies this relation,
        while the printed statement says it cannot.
    """

    description: str
    expression: sp.Expr
    values: Mapping[sp.Symbol, sp.Rational]
    relation: str

    def exact_value(self) -> sp.Expr:
        """The expression evaluated exactly (a sympy number)."""
        import sympy as sp

        missing = set(sp.sympify(self.expression).free_symbols) - set(self.values)
        if missing:
            raise ValueError(f"counterexample leaves symbols free: {sorted(map(str, missing))}")
        return sp.nsimplify(sp.simplify(sp.sympify(self.expression).subs(self.values)))

    def numeric_value(self) -> float:
        """The expression evaluated in floating point through :func:`sympy.lambdify`."""
        import sympy as sp

        symbols = sorted(self.values, key=str)
        fn = sp.lambdify(symbols, self.expression, modules="math")
        return float(fn(*(float(self.values[s]) for s in symbols)))

    def verify(self) -> bool:
        """True when the exact value satisfies :attr:`relation`."""
        return _RELATIONS[self.relation](self.exact_value())

    def to_json(self) -> dict[str, Any]:
        """Plain-JSON form: values as exact strings."""
        import sympy as sp

        return {
            "description": self.description,
            "values": {str(k): str(v)
                       for k, v in sorted(self.values.items(), key=lambda kv: str(kv[0]))},
            "expression": sp.sstr(self.expression),
            "value": str(self.exact_value()),
            "relation": self.relation,
        }


@dataclass
class Result:
    """Outcome of one obligation, in the shape of the ``grac proofs --json`` records."""

    id: str
    paper_ref: str
    statement: str
    status: Status
    detail: str
    steps: list[Step] = field(default_factory=list)
    counterexample: Counterexample | None = None
    correction: str | None = None
    witnesses: list[Counterexample] = field(default_factory=list)
    seconds: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """The JSON record: id, paper_ref, statement, status, detail, counterexample, correction."""
        return {
            "id": self.id,
            "paper_ref": self.paper_ref,
            "statement": self.statement,
            "status": str(self.status),
            "detail": self.detail,
            "counterexample": (None if self.counterexample is None
                               else self.counterexample.to_json()),
            "correction": self.correction,
        }


class Proof:
    """Recorder for the claims of one obligation; the status is computed by :meth:`result`.

    Parameters
    ----------
    id : str
        Stable identifier, e.g. ``"error-dynamics"``.
    paper_ref : str
        The equations concerned, e.g. ``"eqn 9"``.
    statement : str
        The paper's statement as printed (``$...$`` math allowed).
    """

    def __init__(self, id: str, paper_ref: str, statement: str) -> None:
        self.id = id
        self.paper_ref = paper_ref
        self.statement = statement
        self.steps: list[Step] = []
        self.counterexample: Counterexample | None = None
        self.correction: str | None = None
        self.findings: list[str] = []
        self.witnesses: list[Counterexample] = []

    # -- recording -------------------------------------------------------------------------
    def claim(self, claim: str, holds: bool, evidence: str = "", part: str = "printed") -> bool:
        """Record a claim and the outcome of its check; returns ``holds``."""
        self.steps.append(Step(claim, bool(holds), part, evidence))
        return bool(holds)

    def printed(self, claim: str, holds: bool, evidence: str = "") -> bool:
        """Record a claim of the paper as printed."""
        return self.claim(claim, holds, evidence, "printed")

    def corrected(self, claim: str, holds: bool, evidence: str = "") -> bool:
        """Record a claim of the corrected statement."""
        return self.claim(claim, holds, evidence, "correction")

    def note(self, claim: str, holds: bool, evidence: str = "") -> bool:
        """Record a supporting fact (counts like a correction claim: it must hold)."""
        return self.claim(claim, holds, evidence, "note")

    def refute(self, counterexample: Counterexample) -> bool:
        """Attach a counterexample to the printed statement; it is verified exactly here."""
        ok = counterexample.verify()
        self.claim(f"Counterexample: {counterexample.description}", ok,
                   f"value {counterexample.exact_value()} {counterexample.relation[:-1]} 0",
                   "correction")
        if ok:
            self.counterexample = counterexample
        return ok

    def witness(self, counterexample: Counterexample) -> bool:
        """Attach a counterexample to a *step* or to the statement without a hypothesis that the
        correction adds (the status stays ``corrected``); verified exactly here."""
        ok = counterexample.verify()
        self.claim(f"Counterexample: {counterexample.description}", ok,
                   f"value {counterexample.exact_value()} {counterexample.relation[:-1]} 0",
                   "note")
        if ok:
            self.witnesses.append(counterexample)
        return ok

    def correct(self, correction: str) -> None:
        """State the corrected statement (its claims are recorded with :meth:`corrected`)."""
        self.correction = correction

    def finding(self, text: str) -> None:
        """Record a one-line finding for the detail text."""
        self.findings.append(text)

    # -- outcome ---------------------------------------------------------------------------
    def status(self) -> Status:
        """Compute the status from the recorded steps (see the module docstring)."""
        printed_ok = all(s.holds for s in self.steps if s.part == "printed")
        support_ok = all(s.holds for s in self.steps if s.part != "printed")
        if not support_ok:
            return Status.INCONCLUSIVE
        if self.counterexample is not None:
            if printed_ok:
                # a verified counterexample must contradict some failed printed check
                return Status.INCONCLUSIVE
            return Status.REFUTED
        if self.correction is not None:
            return Status.CORRECTED
        return Status.PROVED if printed_ok else Status.INCONCLUSIVE

    def result(self) -> Result:
        """Freeze the proof into a :class:`Result`."""
        lines = list(self.findings)
        for s in self.steps:
            mark = "✓" if s.holds else "✗"
            tail = f" [{s.evidence}]" if s.evidence else ""
            lines.append(f"{mark} ({s.part}) {s.claim}{tail}")
        return Result(
            id=self.id,
            paper_ref=self.paper_ref,
            statement=self.statement,
            status=self.status(),
            detail="\n".join(lines),
            steps=list(self.steps),
            counterexample=self.counterexample or (self.witnesses[0] if self.witnesses else None),
            correction=self.correction,
            witnesses=list(self.witnesses),
        )


@dataclass(frozen=True)
class Obligation:
    """A named obligation: a function that builds and returns its :class:`Result`.

    Parameters
    ----------
    id : str
        Stable identifier.
    check : Callable[[], Result]
        The proof; raises only on a bug.
    """

    id: str
    check: Callable[[], Result]

    def run(self) -> Result:
        """Run the proof, timing it; an exception becomes a result with status ``error``."""
        start = time.perf_counter()
        try:
            result = self.check()
        except Exception as exc:  # a failing proof script must not stop the others
            result = Result(self.id, "", "", Status.ERROR, f"{type(exc).__name__}: {exc}")
        result.seconds = time.perf_counter() - start
        return result
