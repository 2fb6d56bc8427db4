"""Tests of the proof obligations, the CLI ``grac proofs`` and the generated docs page."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
import typer
from scipy.integrate import solve_ivp
from typer.testing import CliRunner

import proofs.all
from toolkit.cli import proofs as proofs_cli
from toolkit.errors import InputError, VerificationFailed
from toolkit.symbolic import cache as symbolic_cache
from toolkit.symbolic.obligation import Counterexample, Proof, Result, Status
from toolkit.symbolic.report import render_markdown
from toolkit.symbolic.runner import all_settled, run_all

ROOT = Path(__file__).resolve().parents[1]

EXPECTED = {
    "error-dynamics": Status.CORRECTED,
    "lyapunov-matrix": Status.PROVED,
    "adaptive-laws-literal": Status.REFUTED,
    "adaptive-laws-no-abs": Status.REFUTED,
    "sign-controller-vdot": Status.PROVED,
    "smoothed-g-sign": Status.CORRECTED,
    "smoothed-chain": Status.CORRECTED,
    "f-expansion": Status.CORRECTED,
    "paper-bound": Status.CORRECTED,
    "exact-bound": Status.PROVED,
    "damping-error-system": Status.CORRECTED,
    "damping-condition": Status.CORRECTED,
    "decay-rate": Status.CORRECTED,
    "integration-bound": Status.CORRECTED,
    "limit-argument": Status.CORRECTED,
    "saturation-inside": Status.PROVED,
    "saturation-excess": Status.PROVED,
}


@pytest.fixture(scope="module")
def results() -> dict[str, Result]:
    return {r.id: r for r in run_all()}


def test_statuses(results):
    assert {k: r.status for k, r in results.items()} == EXPECTED
    assert all_settled(results.values())


def test_every_step_of_a_settled_obligation_is_accounted_for(results):
    for r in results.values():
        assert r.steps, r.id
        if r.status is Status.PROVED:
            assert all(s.holds for s in r.steps), r.id
        else:
            assert any(not s.holds for s in r.steps if s.part == "printed"), r.id
            assert all(s.holds for s in r.steps if s.part != "printed"), r.id


def _check_cx(cx: Counterexample) -> None:
    relation = {">0": lambda v: v > 0, "<0": lambda v: v < 0, "<=0": lambda v: v <= 0,
                "!=0": lambda v: v != 0}[cx.relation]
    exact = sp.simplify(sp.sympify(cx.expression).subs(cx.values).doit())
    assert exact.is_number and exact.is_real
    assert relation(exact)
    assert all(isinstance(v, sp.Rational) for v in cx.values.values())
    num = cx.numeric_value()
    assert math.isclose(num, float(exact), rel_tol=1e-12, abs_tol=1e-12)
    assert relation(num)
    # the values satisfy every hypothesis (by substitution) and the symbols' assumptions
    for h in cx.hypotheses:
        assert sp.simplify(sp.sympify(h).subs(dict(cx.values)).doit()) is sp.true, (h, cx)
    for symbol, value in cx.values.items():
        for assumption in ("positive", "nonnegative", "real", "integer"):
            if getattr(symbol, f"is_{assumption}"):
                assert getattr(value, f"is_{assumption}"), (symbol, value)


def test_counterexamples_reevaluate(results):
    seen = 0
    for r in results.values():
        for cx in ([r.counterexample] if r.counterexample else []) + r.witnesses:
            _check_cx(cx)
            seen += 1
        if r.status in (Status.REFUTED, Status.CORRECTED):
            assert r.counterexample is not None and r.correction
            assert r.counterexample.hypotheses, r.id  # checked against the printed ones
    assert seen >= 13


def test_refutations_carry_the_printed_hypotheses():
    """Every accepted counterexample was checked against its obligation's printed hypotheses."""
    from proofs import sign_controller, unknown_damping

    r = unknown_damping.damping_condition()
    assert set(unknown_damping.CONDITION) <= set(r.counterexample.hypotheses)
    assert "k_2i > Abs(d_i)" in r.counterexample.to_json()["hypotheses"]
    r = sign_controller.adaptive_laws_no_abs()
    assert set(sign_controller.HYPOTHESES) <= set(r.counterexample.hypotheses)


def test_eqn_28_with_the_derived_sign_is_proved_not_corrected(monkeypatch):
    """Issue 13: with eqn 28's sign made correct the obligation is proved, whatever the script
    states as a correction."""
    from proofs import unknown_damping

    assert unknown_damping.damping_error_system().status is Status.CORRECTED
    monkeypatch.setattr(unknown_damping, "PRINTED_EQN28_SIGN", -1)
    r = unknown_damping.damping_error_system()
    assert r.status is Status.PROVED
    assert r.counterexample is None and r.correction is None
    assert all(s.holds for s in r.steps)


def test_a_counterexample_outside_the_printed_hypotheses_refutes_nothing(monkeypatch):
    """Issue 13: k2 = 1/2 < |d| = 1 violates the paper's condition k2 > |d|: even though
    x^T Q' x < 0 there, it is no refutation of the condition."""
    from proofs import unknown_damping

    S = unknown_damping.S
    bad = {**unknown_damping.CONDITION_COUNTEREXAMPLE, S.k2: sp.Rational(1, 2)}
    monkeypatch.setattr(unknown_damping, "CONDITION_COUNTEREXAMPLE", bad)
    r = unknown_damping.damping_condition()
    assert r.status is Status.INCONCLUSIVE
    assert r.status not in (Status.REFUTED, Status.CORRECTED)
    assert r.counterexample is None
    offered = [s for s in r.steps if s.part == "counterexample"]
    assert len(offered) == 1 and not offered[0].holds
    assert "k_2i > Abs(d_i)" in offered[0].evidence
    # the value itself is negative: only the hypothesis check rejects it
    form = unknown_damping.quadratic_form(unknown_damping.QP, S)
    assert form.subs(bad) < 0


def test_status_rules():
    x, y = sp.Symbol("x", real=True), sp.Symbol("y", positive=True)
    good = Counterexample("x = -1", x, {x: sp.Integer(-1)}, "<0")

    def proof(printed_holds: bool) -> Proof:
        p = Proof("t", "eqn 0", "$x \\ge 0$ for $x \\le 0$", hypotheses=(x <= 0,))
        p.printed("x >= 0", printed_holds)
        return p

    p = proof(True)
    p.correct("something")  # a correction stated for a statement that holds changes nothing
    p.corrected("it holds too", True)
    assert p.status() is Status.PROVED
    p = proof(False)
    assert p.status() is Status.INCONCLUSIVE  # a failed check is not a refutation
    assert p.refute(good) and p.status() is Status.REFUTED
    p.correct("x >= 0 for x >= 0")
    assert p.status() is Status.REFUTED  # stated, no steps here: proved elsewhere or not at all
    p.corrected("x >= 0 for x >= 0", True)
    assert p.status() is Status.CORRECTED
    p.corrected("a failing step of the correction", False)
    assert p.status() is Status.INCONCLUSIVE
    p = proof(False)
    assert not p.refute(Counterexample("x = 1 > 0 violates x <= 0", -x, {x: sp.Integer(1)},
                                       "<0"))
    assert p.counterexample is None and p.status() is Status.INCONCLUSIVE
    p = proof(False)  # a value against the symbol's own assumption (y > 0) is rejected too
    assert not p.refute(Counterexample("y = -1", y + x, {x: sp.Integer(0), y: sp.Integer(-1)},
                                       "<0"))
    p = proof(True)
    p.refute(good)  # a counterexample to a statement whose checks all pass: something is wrong
    assert p.status() is Status.INCONCLUSIVE


def test_specific_counterexample_values(results):
    assert results["damping-condition"].counterexample.exact_value() == sp.Rational(-11, 150)
    assert results["smoothed-g-sign"].counterexample.exact_value() == sp.Rational(78, 11)
    assert results["adaptive-laws-literal"].counterexample.exact_value() == 1
    assert results["adaptive-laws-no-abs"].counterexample.exact_value() == 4


def test_damping_counterexample_independently():
    k1, k2, d, M, D = 0.01, 2.0, 1.0, 1.0, 1.0
    assert k1 > 0 and k2 > abs(d)
    Q = np.array([[k1, d], [0.0, (k2 + d) * M / D]])
    assert np.linalg.eigvalsh((Q + Q.T) / 2).min() < 0


def test_integration_bound_counterexample_by_simulation():
    """x(t0) = 0, psi(t0) = 1: V_1(t) + lambda_1 int V_1 exceeds V_1(t0) = 0, not V(t0)."""
    M = D = k1 = k2 = 1.0
    eps, beta = 1.0, 1.0
    P = np.array([[D + k2 + M / D * k1, M], [M, M**2 / D]])
    lam1 = min(k1, k2 * M / D) / np.linalg.eigvalsh(P).max()

    def rhs(t, y):
        x1, x2, chat, psi, integ = y
        s = x1 + M / D * x2
        g = s / (abs(s) + eps * math.exp(-beta * t))
        v1 = 0.5 * np.array([x1, x2]) @ P @ np.array([x1, x2])
        return [x2, (-k1 * x1 - (k2 + D) * x2 - 0.0 - chat * g - psi) / M, abs(s), s, v1]

    sol = solve_ivp(rhs, (0.0, 0.5), [0.0, 0.0, 0.0, 1.0, 0.0], rtol=1e-10, atol=1e-12)
    x1, x2, chat, psi, integ = sol.y[:, -1]
    v1 = 0.5 * np.array([x1, x2]) @ P @ np.array([x1, x2])
    lhs = v1 + lam1 * integ
    assert lhs > 1e-4  # > V_1(t0) = 0: the printed (21) fails
    v0 = 0.5 * 0.0 + 0.5 * 1.0**2  # V(t0) = phi^2/2 + psi^2/2 with phi(t0) = 0 (C_i = 0)
    assert lhs <= v0  # the corrected (21) holds


def test_proof_status_is_computed_not_declared():
    p = Proof("t", "eqn 0", "x")
    p.printed("false claim", False)
    assert p.status() is Status.INCONCLUSIVE
    p.correct("something")
    p.corrected("the correction fails", False)
    assert p.status() is Status.INCONCLUSIVE
    x = sp.Symbol("x")
    q = Proof("t", "eqn 0", "x")
    q.printed("claim", False)
    assert not q.refute(Counterexample("bogus", x, {x: sp.Integer(1)}, "<0"))
    assert q.status() is Status.INCONCLUSIVE


def test_obligation_error_becomes_status_error():
    from toolkit.symbolic.obligation import Obligation

    def boom() -> Result:
        raise RuntimeError("bug")

    assert Obligation("b", boom).run().status is Status.ERROR


def test_scripts_runnable_and_listed():
    ids = [ob.id for ob in proofs.all.OBLIGATIONS]
    assert ids == list(EXPECTED)
    from proofs import _common, unknown_damping

    assert _common.main(unknown_damping.OBLIGATIONS) == 0


def _app() -> typer.Typer:
    app = typer.Typer()
    app.command()(proofs_cli.proofs)
    return app


def test_cli_json_and_report(tmp_path):
    report = tmp_path / "r.md"
    res = CliRunner().invoke(_app(), ["--json", "--report", str(report)])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert [d["id"] for d in data] == list(EXPECTED)
    for d in data:
        assert set(d) == {"id", "paper_ref", "statement", "status", "detail", "counterexample",
                          "correction"}
        assert d["status"] == str(EXPECTED[d["id"]])
    assert report.read_text().startswith("# Proofs")


def test_cli_table():
    res = CliRunner().invoke(_app(), [])
    assert res.exit_code == 0
    assert "damping-condition" in res.stdout


def test_cli_failure_and_input_errors(monkeypatch, tmp_path):
    monkeypatch.setattr(symbolic_cache, "cached_results",
                        lambda use_cache=True: [Result("x", "", "", Status.INCONCLUSIVE, "")])
    with pytest.raises(VerificationFailed):
        proofs_cli.proofs(json_output=True, report=None)
    with pytest.raises(InputError):
        proofs_cli.proofs(report=tmp_path)
    with pytest.raises(InputError):
        proofs_cli.proofs(report=tmp_path / "missing" / "r.md")


def test_docs_page_is_regenerated(results):
    committed = (ROOT / "docs" / "proofs.md").read_text(encoding="utf-8")
    assert committed == render_markdown(list(results.values()))
    findings = committed.split("## All obligations")[0]
    for k, st in EXPECTED.items():
        assert (f"**{k}**" in findings) == (st is not Status.PROVED)
