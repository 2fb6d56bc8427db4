"""The scipy comparator of the speed benchmark runs at equal accuracy (no timing is asserted).

``benchmarks/scipy_comparator.py`` is the scipy implementation grac's speed is compared with
(issue 11): it must simulate the same model (it agrees with grac at tight tolerances), its
analytic Jacobian must be the Jacobian of its right-hand side, and the tolerances at which it is
timed must keep every angle within 0.01 degree of an independent tight reference.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from benchmark_modules import load_benchmark

from toolkit.simulation.integrate import simulate

ROOT = Path(__file__).resolve().parents[1]
sc = load_benchmark("scipy_comparator")

T_END = 20.0


@pytest.fixture(scope="module")
def setting(ne39_op):
    """(comparator, grac at rtol = atol = 1e-12, the comparator's Radau at rtol 1e-11) on the
    20 s of ne39 d1 with adaptive control, as in the benchmark: the paper's law (no anti-windup,
    CVODES), which the comparator writes."""
    d1 = ne39_op.case.scenario("d1")
    grac = simulate(ne39_op, d1, control="adaptive", t_end=T_END, rtol=1e-12, atol=1e-12,
                    anti_windup=False)
    loop = sc.AdaptiveLoop(ne39_op, d1, T_END)
    radau = loop.run(grac.t, "Radau", 1e-11, 1e-13)
    return loop, grac, radau


def test_comparator_simulates_grac_model(setting):
    """At tight tolerances the two implementations agree to 1e-6 degree (measured 5e-9)."""
    _, grac, radau = setting
    assert grac.delta.shape == radau.shape == (2001, 10)
    assert sc.error_deg(radau, grac.delta) < 1e-6


def test_analytic_jacobian_matches_differences(setting):
    """In every segment, at states where P_m limits and C_max are both active and not."""
    loop, _, _ = setting
    rng = np.random.default_rng(1)
    n = loop.n
    for seg in loop.segments:
        for t in (seg.t0, 0.5 * (seg.t0 + seg.t1)):
            y = loop.y0 + rng.normal(scale=0.3, size=4 * n)
            y[2 * n:3 * n] = rng.uniform(0.0, 2 * loop.c_max, n)
            J = loop.jacobian(t, y, seg).copy()
            h = 1e-6
            numeric = np.column_stack([
                (loop.rhs(t, y + h * e, seg) - loop.rhs(t, y - h * e, seg)) / (2 * h)
                for e in np.eye(4 * n)])
            assert np.abs(J - numeric).max() < 1e-5 * max(1.0, np.abs(numeric).max())


def test_loosest_tolerances_meet_target_against_independent_reference(setting):
    """The benchmark's search (against grac's tight run) for the implicit methods: each chosen
    tolerance, run again, is within 0.01 degree of the comparator's own tight Radau run too.
    (DOP853's search takes about a minute; its quoted tolerance is checked below.)"""
    loop, grac, radau = setting
    methods = ("LSODA", "LSODA-odeint", "Radau")
    chosen = sc.loosest_tolerances(loop, grac.t, grac.delta, methods=methods)
    assert {c.method for c in chosen} == set(methods)
    for c in chosen:
        assert c.error_deg <= sc.TARGET_DEG
        delta = loop.run(grac.t, c.method, c.rtol, c.atol)
        assert sc.error_deg(delta, grac.delta) == pytest.approx(c.error_deg, rel=1e-9)
        assert sc.error_deg(delta, radau) <= sc.TARGET_DEG


def test_tolerances_quoted_in_docs_meet_target(setting):
    """Every scipy row of docs/generated/simulation_benchmark.md, run at its quoted tolerances,
    is within 0.01 degree of both tight references: the timed comparison is at equal accuracy."""
    loop, grac, radau = setting
    text = (ROOT / "docs" / "generated" / "simulation_benchmark.md").read_text()
    rows = re.findall(r"\| scipy (\S+) rtol (\S+), atol (\S+) \(adaptive\) \|", text)
    assert {method for method, _, _ in rows} == set(sc.METHODS)
    for method, rtol, atol in rows:
        delta = loop.run(grac.t, method, float(rtol), float(atol))
        assert sc.error_deg(delta, grac.delta) <= sc.TARGET_DEG, method
        assert sc.error_deg(delta, radau) <= sc.TARGET_DEG, method
