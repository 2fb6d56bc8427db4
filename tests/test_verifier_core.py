"""The trusted base: independent of the solver side, tied to the proofs, exact where it decides.

- importing and running the verifier loads none of the solver side's packages or modules;
- its formulas equal the sympy-proved expressions at random exact rationals (hypothesis);
- its rational cosines, sines, reference powers and closed-form ranges enclose the true values
  (checked against mpmath at 300 bits, an independent implementation);
- its S-procedure constraint set is the solver's formulation (same order, same matrices);
- a bug planted in a solver-side formula (P_i, Q'_i, C_i) makes ``certify`` fail and ``verify``
  reject: the two sides no longer share a formula.
"""

from __future__ import annotations

import ast
import json
import sys
from fractions import Fraction
from pathlib import Path

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from independence import CLI_DECLARATIONS, run_and_list_modules, solver_side

from toolkit.verifier import exact, formulas
from toolkit.verifier.sprocedure import region_model

ROOT = Path(__file__).parents[1]
VERIFIER = ROOT / "toolkit" / "verifier"

mpmath.mp.prec = 300

rationals = st.fractions(min_value=Fraction(-20), max_value=Fraction(20), max_denominator=10**6)
positive = st.fractions(min_value=Fraction(1, 1000), max_value=Fraction(100),
                        max_denominator=10**6)


def _mp(value: Fraction) -> mpmath.mpf:
    return mpmath.mpf(value.numerator) / value.denominator


# --- independence -------------------------------------------------------------------------------

def test_verifier_modules_import_only_the_standard_library_pydantic_and_themselves():
    stdlib = set(sys.stdlib_module_names)
    for path in sorted(VERIFIER.glob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            for name in names:
                top = name.split(".")[0]
                allowed = (top in stdlib or top in ("pydantic", "pydantic_core")
                           or name.startswith("toolkit.verifier") or name == "toolkit.errors")
                assert allowed, f"{path.name} imports {name}"


def test_running_the_verifier_loads_nothing_of_the_solver_side(tmp_path, ne39_certificate_file):
    out = run_and_list_modules(
        "from toolkit.verifier.reading import read_certificate\n"
        "from toolkit.verifier.core import verify\n"
        f"result = verify(read_certificate({str(ne39_certificate_file)!r}))\n"
        "assert result.holds, result.failures\n"
        "import toolkit.certificates, toolkit.certificates.verification\n"
        f"result = toolkit.certificates.verification.verify(read_certificate("
        f"{str(ne39_certificate_file)!r}))\n"
        "assert result.holds\n"
    )
    assert solver_side(out) == []


def test_the_verify_command_loads_nothing_of_the_solver_side(ne39_certificate_file):
    out = run_and_list_modules(
        "from toolkit.cli.main import app\n"
        f"app(['verify', {str(ne39_certificate_file)!r}], standalone_mode=False)\n"
    )
    assert any("holds" in line for line in out)
    assert solver_side(out, CLI_DECLARATIONS) == []


# --- the formulas are the proved ones -----------------------------------------------------------

@settings(max_examples=60, deadline=None)
@given(k1=positive, k2=positive, M=positive, D=positive, d=rationals)
def test_lyapunov_and_damping_matrices_equal_the_proved_expressions(k1, k2, M, D, d):
    import proofs.unknown_damping as unknown_damping
    from toolkit.symbolic.error_system import SYM, lyapunov_matrix

    values = {SYM.k1: k1, SYM.k2: k2, SYM.M: M, SYM.D: D, SYM.d: d}
    proved_P = lyapunov_matrix(SYM).subs(values)
    assert sp.Matrix(formulas.lyapunov_matrix(k1, k2, M, D)) == proved_P
    QP = unknown_damping.QP
    proved_Q = ((QP + QP.T) / 2).subs(values)
    core_Q = formulas.q_prime(k1, k2, d, M, D)
    assert sp.Matrix(core_Q) == proved_Q
    # and its definiteness is the proved exact condition 4 M k1 (k2 + d) > D d^2 (k1 > 0)
    assert exact.positive_definite(core_Q) == (4 * M * k1 * (k2 + d) > D * d * d)


def test_q_prime_is_the_lyapunov_derivative_of_the_derived_error_system():
    """Symbolically: dV/dt along the error system with damping D + d has -x^T Q'_sym x."""
    from toolkit.symbolic.error_system import (
        SYM,
        derived_error_rhs,
        lyapunov_derivative,
        quadratic_form,
    )

    S = SYM
    derived = derived_error_rhs(S, damping_deviation=S.d)
    vdot = sp.expand(lyapunov_derivative(derived, 0, 0, S))
    # keep the terms quadratic in the state (f, C_hat, psi terms are handled by the adaptive laws)
    state_part = sum(term for term in sp.Add.make_args(vdot)
                     if not term.has(S.f, S.C_hat, S.psi, S.g))
    core = sp.Matrix(formulas.q_prime(S.k1, S.k2, S.d, S.M, S.D))
    assert sp.simplify(state_part + quadratic_form(core, S)) == 0


@settings(max_examples=40, deadline=None)
@given(x=st.fractions(min_value=Fraction(-40), max_value=Fraction(40),
                      max_denominator=10**9))
def test_cos_sin_enclose_the_true_values(x):
    c, s, e = exact.cos_sin(x)
    assert abs(_mp(c) - mpmath.cos(_mp(x))) <= _mp(e)
    assert abs(_mp(s) - mpmath.sin(_mp(x))) <= _mp(e)
    assert e <= Fraction(1, 2**63)


@settings(max_examples=40, deadline=None)
@given(v=st.fractions(min_value=Fraction(0), max_value=Fraction(10**6), max_denominator=10**9))
def test_square_roots_are_rounded_outward(v):
    up, down = exact.sqrt_up(v), exact.sqrt_down(v)
    assert down * down <= v <= up * up
    assert up - down <= Fraction(1, 2**95)


def test_pi_is_enclosed():
    assert _mp(exact.PI_LOW) < mpmath.pi < _mp(exact.PI_HIGH)


def _network(seed: int, n: int):
    rng = np.random.default_rng(seed)
    G = rng.uniform(-0.5, 0.5, (n, n))
    B = rng.uniform(-3, 3, (n, n))
    G, B = (G + G.T) / 2, (B + B.T) / 2
    np.fill_diagonal(G, rng.uniform(0.0, 1.0, n))
    E = rng.uniform(0.9, 1.2, n)
    delta = rng.uniform(-1.0, 1.0, n)
    to = lambda a: [[Fraction(float(v)) for v in row] for row in a]  # noqa: E731
    return to(G), to(B), [Fraction(float(v)) for v in E], [Fraction(float(v)) for v in delta]


@pytest.mark.parametrize("seed", range(4))
def test_reference_powers_enclose_a_300_bit_evaluation(seed):
    G, B, E, delta = _network(seed, 5)
    P, Q, R = formulas.reference_powers(G, B, E, delta)
    for i in range(5):
        p = _mp(G[i][i]) * _mp(E[i]) ** 2
        q = -_mp(B[i][i]) * _mp(E[i]) ** 2
        for j in range(5):
            if j != i:
                d = _mp(delta[i]) - _mp(delta[j])
                p += _mp(E[i]) * _mp(E[j]) * (_mp(G[i][j]) * mpmath.cos(d)
                                              + _mp(B[i][j]) * mpmath.sin(d))
                q += _mp(E[i]) * _mp(E[j]) * (_mp(G[i][j]) * mpmath.sin(d)
                                              - _mp(B[i][j]) * mpmath.cos(d))
        assert abs(_mp(P[i]) - p) <= _mp(R[i]) and abs(_mp(Q[i]) - q) <= _mp(R[i])
        assert R[i] < Fraction(1, 10**16)


@pytest.mark.parametrize("seed", range(4))
def test_closed_form_range_contains_every_state_and_is_attained(seed):
    """Sampled states stay inside [lower, upper]; the proved maximisers reach the ends."""
    from toolkit.symbolic.bounds import power_range as proved_range

    G, B, E, _ = _network(seed, 4)
    E_min = [e * Fraction(9, 10) for e in E]
    E_max = [e * Fraction(11, 10) for e in E]
    rng = np.random.default_rng(seed + 100)
    f = lambda a: np.array([[float(v) for v in row] for row in a])  # noqa: E731
    for i in range(4):
        lower, upper = formulas.power_range(G, B, E_min, E_max, i)
        for _ in range(200):
            e = [lo + (hi - lo) * Fraction(float(rng.uniform())) for lo, hi in
                 zip(E_min, E_max, strict=True)]
            d = rng.uniform(-np.pi, np.pi, 4)
            value = sum(_mp(e[i]) * _mp(e[j]) * (_mp(G[i][j]) * mpmath.cos(d[i] - d[j])
                                                 + _mp(B[i][j]) * mpmath.sin(d[i] - d[j]))
                        for j in range(4))
            assert _mp(lower) <= value <= _mp(upper)
        (p_min, *_), (p_max, *_) = proved_range(i, f(G)[i], f(B)[i],
                                                [float(v) for v in E_min],
                                                [float(v) for v in E_max])
        assert float(lower) == pytest.approx(p_min, rel=1e-12, abs=1e-12)
        assert float(upper) == pytest.approx(p_max, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize(("fixed", "theta", "band"), [
    ((False, False, False), 30.0, 0.0), ((False, False, False), 60.0, 0.1),
    ((True, False, False), 45.0, 0.05), ((False, False, False), 120.0, 0.0),
])
def test_region_model_is_the_solver_formulation(fixed, theta, band):
    """Same constraints in the same order, matrices and levels equal to rounding."""
    from toolkit.bounds.formulation import quadratic_model
    from toolkit.bounds.problem import BoundProblem

    G, B, E, delta = _network(7, 3)
    fixed_arr = np.array(fixed)
    f = lambda a: np.array([[float(v) for v in row] for row in a])  # noqa: E731
    E_f = np.array([float(v) for v in E])
    lo = np.where(fixed_arr, E_f, E_f * (1 - band))
    hi = np.where(fixed_arr, E_f, E_f * (1 + band))
    problem = BoundProblem(Y=f(G) + 1j * f(B), buses=(1, 2, 3), E_min=lo, E_max=hi, E_ref=E_f,
                           delta_ref=np.array([float(v) for v in delta]), fixed=fixed_arr,
                           label="test")
    solver = quadratic_model(problem, np.radians(theta))
    band_q = Fraction(repr(band))
    E_min = [e if fx else (1 - band_q) * e for e, fx in zip(E, fixed, strict=True)]
    E_max = [e if fx else (1 + band_q) * e for e, fx in zip(E, fixed, strict=True)]
    core = region_model(G, B, E, delta, E_min, E_max, list(fixed), Fraction(repr(theta)))
    assert len(core.constraints) == len(solver.c) and core.size == solver.size
    for k, (A, c) in enumerate(core.constraints):
        dense = np.zeros((core.size, core.size))
        for (r, col), v in A.items():
            dense[r, col] = float(v)
        np.testing.assert_allclose(dense, solver.A[k], atol=1e-12, err_msg=core.labels[k])
        assert float(c) == pytest.approx(float(solver.c[k]), abs=1e-12), core.labels[k]
    for i in range(3):
        dense = np.zeros((core.size, core.size))
        for (r, col), v in core.objective_rows[i].items():
            dense[r, col] = float(v)
        np.testing.assert_allclose(dense, solver.power_form(i), atol=1e-12)


# --- bugs planted in the solver side are caught -------------------------------------------------

def _planted(monkeypatch, target: str, replacement) -> None:
    module, name = target.rsplit(".", 1)
    monkeypatch.setattr(f"{module}.{name}", replacement)


@pytest.mark.parametrize("planted", ["P", "Q", "C"])
def test_a_bug_in_a_solver_formula_is_rejected(monkeypatch, obligations, planted):
    import toolkit.certificates.build as build
    from toolkit.cases import load_case
    from toolkit.certificates.build import certify
    from toolkit.verifier.core import verify
    from toolkit.verifier.reading import parse_certificate
    from toolkit.verifier.schema import dump_certificate

    if planted == "P":  # the k1 term of P_i doubled
        monkeypatch.setattr(build, "lyapunov_matrix",
                            lambda k1, k2, M, D: [[D + k2 + 2 * (M / D) * k1, M], [M, M * M / D]])
    elif planted == "Q":  # the off-diagonal of Q'_i without the 1/2
        monkeypatch.setattr(build, "q_prime_sym",
                            lambda k1, k2, d, M, D: [[k1, d], [d, (k2 + d) * (M / D)]])
    else:  # C_i from a range 10 % too narrow
        original = build.closed_form_range

        def narrow(network, i):
            lo, hi = original(network, i)
            mid = (lo + hi) / 2
            return mid - (mid - lo) * Fraction(9, 10), mid + (hi - mid) * Fraction(9, 10)

        monkeypatch.setattr(build, "closed_form_range", narrow)
    options = build.CertifyOptions(d_range_pu=(-0.5, 0.5)) if planted == "Q" else None
    certificate = certify(load_case("ne39"), options, obligations=obligations)
    assert not certificate.holds
    # even with its verdict forged to "holds", the verifier rejects the file
    forged = certificate.model_copy(update={
        "holds": True, "failures": [],
        "machines": [m.model_copy(update={
            "holds": True,
            "conditions": [c.model_copy(update={"passed": True}) for c in m.conditions]})
            for m in certificate.machines]})
    result = verify(parse_certificate(dump_certificate(forged)))
    assert not result.holds
    expected = {"P": "P_i as in the proof", "Q": "Q'_i at d_lo as derived",
                "C": "global bound: range of P_ei"}[planted]
    assert any(expected in line for line in result.failures), result.failures[:5]


def test_json_schema_round_trip_is_exact(ne39_certificate_file):
    from toolkit.verifier.reading import read_certificate
    from toolkit.verifier.schema import dump_certificate

    text = ne39_certificate_file.read_text(encoding="utf-8")
    assert dump_certificate(read_certificate(ne39_certificate_file)) == text
    data = json.loads(text)
    assert data["version"] == 4 and len(data["network"]["P_ref_error"]) == 10
