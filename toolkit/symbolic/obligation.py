"""Data types of a proof obligation: the paper's statement, the checks, and the outcome.

An obligation is built by a proof script in :mod:`proofs` with :class:`Proof`. Every check records
a step (a claim in words plus whether sympy established it), in one of four parts: ``printed``
(a claim of the paper as printed), ``correction`` (a claim of the corrected statement), ``note``
(a supporting fact) and ``counterexample`` (a counterexample, accepted or not). The printed
statement's hypotheses are sympy relations given to :class:`Proof` (``hypotheses``); a
counterexample is accepted only when its exact value satisfies its relation *and* every one of
those hypotheses (plus any it states itself) evaluates to true at its values, by substitution.
The status is *computed* from the recorded steps, never declared:

- ``proved``: every printed claim was established (and no counterexample was accepted);
- ``corrected``: a printed claim failed, an accepted counterexample shows the printed statement
  false under its own hypotheses, and the corrected statement is proved (it is stated with
  :meth:`Proof.correct` and has at least one ``correction`` step, all of which hold);
- ``refuted``: a printed claim failed and an accepted counterexample shows the printed statement
  false, but no correction is proved here (none is stated, or the one stated is proved by
  another obligation, which its text names, and has no steps here);
- ``inconclusive``: a printed claim failed but no counterexample was accepted (for instance one
  that violates a printed hypothesis: that is not a refutation), or a supporting fact, an
  offered counterexample or a step of the stated correction failed, or a counterexample was
  accepted although every printed claim holds;
- ``error``: the script raised.

Calling :meth:`Proof.correct` never makes a statement ``corrected`` by itself: a printed statement
whose claims all hold is ``proved`` whatever the script states as a correction.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # sympy is imported where it is used: results read from the cache need none
    import sympy as sp

__all__ = [
    "signs",
    "hypothesis_holds",
    "Status",
    "Part",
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


class Part(StrEnum):
    """Which statement a step belongs to."""

    PRINTED = "printed"
    CORRECTION = "correction"
    NOTE = "note"
    COUNTEREXAMPLE = "counterexample"


#: Relations a counterexample can exhibit: the expression, evaluated exactly, satisfies it.
_RELATIONS: dict[str, Callable[[Any], bool]] = {
    ">0": lambda v: bool(v > 0),
    "<0": lambda v: bool(v < 0),
    "<=0": lambda v: bool(v <= 0),
    "!=0": lambda v: bool(v != 0),
}


#: Symbol assumptions a counterexample's values must respect.
_ASSUMPTIONS = ("real", "integer", "positive", "nonnegative", "negative", "nonpositive")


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
        A :class:`Part`: ``"printed"`` (a claim of the paper), ``"correction"`` (a claim of the
        corrected statement), ``"note"`` (supporting fact) or ``"counterexample"`` (holds when
        the counterexample was accepted).
    evidence : str
        Short description of the certificate (e.g. the simplified difference).
    """

    claim: str
    holds: bool
    part: str = "printed"
    evidence: str = ""


def hypothesis_holds(hypothesis: Any, values: Mapping[Any, Any]) -> bool:
    """True when a sympy relation evaluates to true after substituting ``values``.

    Symbols left free must not matter: the substituted relation has to simplify to ``True``
    (e.g. ``Max(0, x) >= 0``); anything else (``False``, an undecided relation) is not satisfied.
    """
    import sympy as sp

    value = sp.sympify(hypothesis).subs(dict(values))
    if value is sp.true or value is sp.false:
        return value is sp.true
    try:
        value = sp.simplify(value.doit())
    except (TypeError, ValueError, AttributeError, NotImplementedError):  # pragma: no cover
        return False
    return value is sp.true


def signs(positive: Iterable[Any] = (), nonnegative: Iterable[Any] = ()) -> tuple[Any, ...]:
    """Sign hypotheses ``s > 0`` / ``s >= 0`` kept unevaluated, so that they read as stated even
    for symbols declared positive (sympy would turn ``M > 0`` into ``True`` at once); they are
    decided when a counterexample's values are substituted."""
    import sympy as sp

    return (tuple(sp.StrictGreaterThan(s, 0, evaluate=False) for s in positive)
            + tuple(sp.GreaterThan(s, 0, evaluate=False) for s in nonnegative))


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
        Exact values of every free symbol of ``expression`` (and of the hypotheses' symbols).
    relation : str
        One of ``">0"``, ``"<0"``, ``"<=0"``, ``"!=0"``: the value satisfies this relation,
        while the printed statement says it cannot.
    hypotheses : tuple of sympy relations
        Relations the values must satisfy: :meth:`Proof.refute` and :meth:`Proof.witness`
        prepend the printed statement's hypotheses; a counterexample that is a function (whose
        hypotheses cannot be stated before it is chosen) adds the printed hypotheses instantiated
        on it.
    """

    description: str
    expression: sp.Expr
    values: Mapping[sp.Symbol, sp.Rational]
    relation: str
    hypotheses: tuple[Any, ...] = ()

    def exact_value(self) -> sp.Expr:
        """The expression evaluated exactly (a sympy number)."""
        import sympy as sp

        missing = set(sp.sympify(self.expression).free_symbols) - set(self.values)
        if missing:
            raise ValueError(f"counterexample leaves symbols free: {sorted(map(str, missing))}")
        return sp.nsimplify(sp.simplify(
            sp.sympify(self.expression).subs(self.values).doit()))

    def numeric_value(self) -> float:
        """The expression evaluated in floating point through :func:`sympy.lambdify`."""
        import sympy as sp

        expression = sp.sympify(self.expression).doit()
        symbols = sorted(expression.free_symbols, key=str)
        fn = sp.lambdify(symbols, expression, modules="math")
        return float(fn(*(float(self.values[s]) for s in symbols)))

    def violated_hypotheses(self) -> list[str]:
        """The hypotheses the values do not satisfy (see :func:`hypothesis_holds`), as text.

        The symbols' own assumptions count as hypotheses too: a value given to a symbol declared
        ``positive`` (``nonnegative``, ``integer``, ...) must have that property.
        """
        import sympy as sp

        bad = [f"{k} {a}" for k, v in self.values.items() if isinstance(k, sp.Symbol)
               for a in _ASSUMPTIONS
               if getattr(k, f"is_{a}") is True and getattr(sp.sympify(v), f"is_{a}") is not True]
        return bad + [sp.sstr(h) for h in self.hypotheses
                      if not hypothesis_holds(h, self.values)]

    def relation_holds(self) -> bool:
        """True when the exact value satisfies :attr:`relation`."""
        return _RELATIONS[self.relation](self.exact_value())

    def verify(self) -> bool:
        """True when the exact value satisfies :attr:`relation` and the values satisfy every
        hypothesis."""
        return self.relation_holds() and not self.violated_hypotheses()

    def evidence(self) -> str:
        """One line: the value against the relation and the hypotheses checked or violated."""
        try:
            value = f"value {self.exact_value()} {self.relation[:-1]} 0"
            ok = self.relation_holds()
        except (ValueError, TypeError) as exc:
            return f"not evaluated: {exc}"
        bad = self.violated_hypotheses()
        tail = (f"violates the hypotheses {', '.join(bad)}" if bad else
                f"satisfies the {len(self.hypotheses)} hypotheses and the symbols' assumptions")
        return f"{value}{'' if ok else ' FAILS'}; {tail}"

    def to_json(self) -> dict[str, Any]:
        """Plain-JSON form: values as exact strings, the hypotheses checked as text."""
        import sympy as sp

        return {
            "description": self.description,
            "values": {str(k): str(v)
                       for k, v in sorted(self.values.items(), key=lambda kv: str(kv[0]))},
            "expression": sp.sstr(self.expression),
            "value": str(self.exact_value()),
            "relation": self.relation,
            "hypotheses": [sp.sstr(h) for h in self.hypotheses],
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
    hypotheses : iterable of sympy relations
        The printed statement's hypotheses (e.g. ``k_1 > 0``, ``k_2 > Abs(d)``): a counterexample
        is accepted only where all of them hold.
    """

    def __init__(self, id: str, paper_ref: str, statement: str,
                 hypotheses: Iterable[Any] = ()) -> None:
        self.id = id
        self.paper_ref = paper_ref
        self.statement = statement
        self.hypotheses: tuple[Any, ...] = tuple(hypotheses)
        self.steps: list[Step] = []
        self.counterexample: Counterexample | None = None
        self.correction: str | None = None
        self.findings: list[str] = []
        self.witnesses: list[Counterexample] = []

    # -- recording -------------------------------------------------------------------------
    def claim(self, claim: str, holds: bool, evidence: str = "", part: str = "printed") -> bool:
        """Record a claim and the outcome of its check; returns ``holds``."""
        self.steps.append(Step(claim, bool(holds), str(Part(part)), evidence))
        return bool(holds)

    def printed(self, claim: str, holds: bool, evidence: str = "") -> bool:
        """Record a claim of the paper as printed (``holds`` must come from a check that
        establishes it; a claim no check establishes is recorded with ``holds=False``)."""
        return self.claim(claim, holds, evidence, Part.PRINTED)

    def corrected(self, claim: str, holds: bool, evidence: str = "") -> bool:
        """Record a claim of the corrected statement."""
        return self.claim(claim, holds, evidence, Part.CORRECTION)

    def note(self, claim: str, holds: bool, evidence: str = "") -> bool:
        """Record a supporting fact (it must hold, whatever the status)."""
        return self.claim(claim, holds, evidence, Part.NOTE)

    def _check(self, counterexample: Counterexample,
               hypotheses: Iterable[Any]) -> tuple[Counterexample, bool]:
        cx = replace(counterexample,
                     hypotheses=tuple(hypotheses) + tuple(counterexample.hypotheses))
        try:
            ok = cx.verify()
        except (ValueError, TypeError):  # symbols left free: not a counterexample
            ok = False
        evidence = cx.evidence()
        self.claim(f"Counterexample: {cx.description}", ok, evidence, Part.COUNTEREXAMPLE)
        return cx, ok

    def refute(self, counterexample: Counterexample) -> bool:
        """Offer a counterexample to the printed statement; returns whether it is accepted.

        It is accepted when its exact value satisfies its relation and its values satisfy the
        printed hypotheses (:attr:`hypotheses`), its own and the symbols' assumptions. An offer
        that is not accepted is recorded as a failed step (the status is then ``inconclusive``: a
        counterexample outside the printed hypotheses refutes nothing).
        """
        cx, ok = self._check(counterexample, self.hypotheses)
        if ok:
            self.counterexample = cx
        return ok

    def witness(self, counterexample: Counterexample,
                hypotheses: Iterable[Any] | None = None) -> bool:
        """Attach a counterexample to a *step* or to a variant of the statement (supporting: it
        never refutes by itself); checked like :meth:`refute`, against ``hypotheses`` (default:
        the printed ones). Returns whether it is accepted."""
        cx, ok = self._check(counterexample,
                             self.hypotheses if hypotheses is None else hypotheses)
        if ok:
            self.witnesses.append(cx)
        return ok

    def correct(self, correction: str) -> None:
        """State the corrected statement (its claims are recorded with :meth:`corrected`; a
        correction proved by another obligation has no steps here and names it in its text)."""
        self.correction = correction

    def finding(self, text: str) -> None:
        """Record a one-line finding for the detail text."""
        self.findings.append(text)

    # -- outcome ---------------------------------------------------------------------------
    def status(self) -> Status:
        """Compute the status from the recorded steps (see the module docstring)."""
        def parts(*names: str) -> list[Step]:
            return [s for s in self.steps if s.part in names]

        printed = parts(Part.PRINTED)
        if not printed or not all(s.holds for s in parts(Part.NOTE, Part.COUNTEREXAMPLE)):
            return Status.INCONCLUSIVE
        if all(s.holds for s in printed):
            # a counterexample accepted against checks that all pass: something is wrong
            return Status.INCONCLUSIVE if self.counterexample is not None else Status.PROVED
        if self.counterexample is None:
            return Status.INCONCLUSIVE  # a failed check is not a refutation
        correction = parts(Part.CORRECTION)
        if not correction:
            return Status.REFUTED
        if self.correction is not None and all(s.holds for s in correction):
            return Status.CORRECTED
        return Status.INCONCLUSIVE  # the stated correction is not established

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
