"""Certificates: certify, verify, the mutation sweep, honest failures and the transient bound."""

from __future__ import annotations

import json
import subprocess
import sys
from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest

from toolkit.cases import load_case
from toolkit.certificates import (
    CertifyOptions,
    certify,
    dump_certificate,
    parse_certificate,
    verify,
)
from toolkit.errors import InputError


@pytest.fixture(scope="module")
def ne39_certificate(obligations):
    return certify(load_case("ne39"), obligations=obligations)


@pytest.fixture(scope="module")
def regional_certificate(obligations):
    options = CertifyOptions(theta_deg=40.0, auto=True, k_max_pu=5.0, epsilon=0.001)
    return certify(load_case("wscc9"), options, obligations=obligations)


def test_default_ne39_certificate_holds_and_verifies(ne39_certificate):
    c = ne39_certificate
    assert c.holds and c.failures == []
    assert [m.bus for m in c.machines] == list(range(30, 40))
    for m in c.machines:
        assert m.holds and all(k.passed for k in m.conditions)
        assert m.C_max > m.bound.C and m.bound.evidence.method == "exact"
        assert m.v1_dissipation_rate > 0
    text = dump_certificate(c)
    parsed = parse_certificate(text)
    assert parsed == c  # exact numbers survive the round trip
    assert verify(parsed).holds
    assert verify(parsed, case=load_case("ne39")).holds


def test_certified_bound_matches_the_closed_form(ne39_certificate):
    from toolkit.bounds.exact import exact_bounds
    from toolkit.bounds.problem import bound_problem
    from toolkit.network import operating_point

    results = exact_bounds(bound_problem(operating_point(load_case("ne39"))))
    for m, r in zip(ne39_certificate.machines, results, strict=True):
        # the certified C is rigorous for the decimal data; a state attains it to rounding
        assert float(m.bound.C) == pytest.approx(r.supremum, rel=1e-12)
        assert float(m.bound.C) >= r.value_at_maximiser * (1 - 1e-14)


def test_verify_against_another_case_fails(ne39_certificate):
    result = verify(ne39_certificate, case=load_case("ne39", damping=2.0))
    assert not result.holds
    assert any("fingerprint" in line for line in result.failures)


def _numeric_paths(node, path=()):
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _numeric_paths(value, (*path, key))
    elif isinstance(node, list):
        for k, value in enumerate(node):
            yield from _numeric_paths(value, (*path, k))
    elif isinstance(node, bool) or isinstance(node, int | Decimal):
        yield path
    elif isinstance(node, str) and node.count("/") == 1 and node.replace("/", "").lstrip(
            "-").isdigit():
        yield path


def _key_paths(node, path=()):
    if isinstance(node, dict):
        for key, value in node.items():
            yield (*path, key)
            yield from _key_paths(value, (*path, key))
    elif isinstance(node, list):
        for k, value in enumerate(node):
            yield from _key_paths(value, (*path, k))


def _get(node, path):
    for key in path:
        node = node[key]
    return node


def _mutated(value):
    if isinstance(value, bool):
        return not value
    if isinstance(value, int):
        return value + 1
    if isinstance(value, Decimal):
        return value * Decimal("1.001") + Decimal("0.001")
    f = Fraction(value) * Fraction(1001, 1000) + Fraction(1, 1000)
    return f"{f.numerator}/{f.denominator}"


def _encode(data) -> str:
    return json.dumps(data, default=lambda d: format(d, "f") if isinstance(d, Decimal) else d)


def _sweep(certificate):
    text = dump_certificate(certificate)
    data = json.loads(text, parse_float=Decimal)
    accepted, paths = [], list(_numeric_paths(data))
    for path in paths:
        mutated = json.loads(text, parse_float=Decimal)
        parent = _get(mutated, path[:-1])
        parent[path[-1]] = _mutated(parent[path[-1]])
        try:
            result = verify(parse_certificate(_encode(mutated)))
        except InputError:
            continue  # malformed: rejected
        if result.holds:
            accepted.append(path)
    return paths, accepted


def test_mutation_sweep_every_number_of_a_regional_certificate(regional_certificate):
    assert regional_certificate.holds, regional_certificate.failures
    assert regional_certificate.regional.self_consistent
    paths, accepted = _sweep(regional_certificate)
    assert len(paths) > 300
    assert accepted == [], f"changed numbers that verify still accepted: {accepted[:5]}"


def test_mutation_sweep_every_number_of_a_global_certificate(obligations):
    certificate = certify(load_case("smib"), CertifyOptions(d_range_pu=(-0.5, 1.0)),
                          obligations=obligations)
    assert certificate.holds, certificate.failures
    paths, accepted = _sweep(certificate)
    assert len(paths) > 60
    assert accepted == [], f"changed numbers that verify still accepted: {accepted[:5]}"


def test_removing_any_field_is_rejected(regional_certificate):
    text = dump_certificate(regional_certificate)
    data = json.loads(text, parse_float=Decimal)
    # every field but the informational, optional ``warnings`` (tests/test_consistency.py)
    paths = [path for path in _key_paths(data) if path != ("warnings",)]
    assert len(paths) > 100
    for path in paths:
        mutated = json.loads(text, parse_float=Decimal)
        del _get(mutated, path[:-1])[path[-1]]
        with pytest.raises(InputError):
            parse_certificate(_encode(mutated))


def test_parsing_never_evaluates(tmp_path):
    from toolkit.verifier.numbers import parse_exact

    for text in ("__import__('os').system('true')", "1/0", "nan", "inf", "2**10", "1e999999"):
        with pytest.raises((ValueError, ZeroDivisionError, OverflowError)):
            value = parse_exact(text)
            assert abs(value) < float("inf")
    with pytest.raises(InputError, match="NaN is not a number"):
        parse_certificate('{"version": NaN}')
    with pytest.raises(InputError, match="not valid JSON"):
        parse_certificate('{"version": 2')


def test_paper_condition_is_not_enough_and_the_certificate_says_so(obligations):
    """k2 > |d| (the paper) with a tiny k1 fails the exact condition 4 M k1 (k2 + d) > D d^2."""
    case = load_case("ne39")
    d_hi = 0.5 * 10 / (2 * np.pi * 60)  # 0.5 pu on 1000 MVA, system base
    options = CertifyOptions(gains=(1e-5, 1.5 * d_hi), d_range_pu=(-0.5, 0.5))
    certificate = certify(case, options, obligations=obligations)
    assert not certificate.holds
    assert any("Q'_i positive definite" in line for line in certificate.failures)
    assert not verify(certificate).holds


def test_a_negatively_damped_plant_is_certified(obligations):
    """No condition asks D + d_lo > 0: the theorem does not need it (proofs: damping-condition)."""
    certificate = certify(load_case("smib"), CertifyOptions(d_range_pu=(-3.0, 0.5)),
                          obligations=obligations)
    machine = certificate.machines[0]
    assert machine.D + machine.d_lo < 0
    assert certificate.holds, certificate.failures
    names = [c.name for c in machine.conditions]
    assert "damping uncertainty converted" in names
    assert not any("physical" in name for name in names)
    assert verify(parse_certificate(dump_certificate(certificate))).holds


def test_unsatisfied_c_max_is_reported_not_hidden(obligations):
    certificate = certify(load_case("ne39"), CertifyOptions(c_max=10.0), obligations=obligations)
    assert not certificate.holds
    failing = {line.split(":")[0] for line in certificate.failures if "C_max > C_i" in line}
    assert failing  # the controller's default c_max = 10 pu is below the global bound here


def test_transient_bound_contains_a_simulated_d1_trajectory(obligations):
    """Along a simulated d1 (adaptive control, no limits), V_i(t) and every certified bound hold."""
    from toolkit.network import operating_point
    from toolkit.simulation.integrate import simulate

    case = load_case("ne39")
    certificate = certify(case, CertifyOptions(scenario="d1"), obligations=obligations)
    assert certificate.holds, certificate.failures
    op = operating_point(case)
    machines = certificate.machines
    params = {
        "k1": np.array([float(m.k1) for m in machines]),
        "k2": np.array([float(m.k2) for m in machines]),
        "c_max": np.array([float(m.C_max) for m in machines]),
        "epsilon": float(machines[0].epsilon), "beta": float(machines[0].beta),
    }
    traj = simulate(op, case.scenario("d1"), control="adaptive", t_end=8.0, dt=0.01,
                    limits=False, **params)
    t0 = float(machines[0].transient.t0)
    after = traj.t >= t0 - 1e-9
    for m in machines:
        b = m.bus
        x1 = op.delta0[m.index] - traj.states[f"delta_{b}"][after]
        x2 = -traj.states[f"omega_{b}"][after]
        c_hat = traj.states[f"c_hat_{b}"][after]
        dp_hat = traj.states[f"dp_hat_{b}"][after]
        P = np.array([[float(v) for v in row] for row in m.P])
        V = (0.5 * (P[0, 0] * x1**2 + 2 * P[0, 1] * x1 * x2 + P[1, 1] * x2**2)
             + 0.5 * (c_hat - float(m.bound.C)) ** 2 + 0.5 * (dp_hat - float(m.dP_m)) ** 2)
        assert V[0] == pytest.approx(float(m.transient.V0), rel=1e-6, abs=1e-9)
        assert np.all(V <= float(m.transient.V_bound) * (1 + 1e-9))
        assert np.all(np.abs(x1) <= float(m.transient.x1_max))
        assert np.all(np.abs(x2) <= float(m.transient.x2_max))
        pm = traj.pm[after, list(case.buses).index(b)]
        assert np.all(np.abs(pm - float(m.pm_d)) <= float(m.transient.pm_deviation_max))
        assert np.all(c_hat <= float(m.C_max) + 1e-9)


def grac(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", "from toolkit.cli.main import run; run()", *args],
                          capture_output=True, text=True, timeout=300)


def test_cli_certify_verify_and_exit_codes(tmp_path):
    cert, report = tmp_path / "smib.json", tmp_path / "smib.md"
    made = grac("certify", "smib", "--out", str(cert), "--report", str(report))
    assert made.returncode == 0, made.stderr
    assert "certificate holds" in made.stdout and "# Certificate: smib" in report.read_text()
    assert grac("verify", str(cert), "--case", "smib").returncode == 0
    data = json.loads(cert.read_text(), parse_float=Decimal)
    data["machines"][0]["k2"] = data["machines"][0]["k2"] * 2
    tampered = tmp_path / "tampered.json"
    tampered.write_text(_encode(data))
    result = grac("verify", str(tampered))
    assert result.returncode == 1 and "bus 1" in result.stdout
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema_name": "grac-certificate"}')
    result = grac("verify", str(bad))
    assert result.returncode == 2 and "malformed" in result.stderr
    assert "Traceback" not in result.stderr
    failing = grac("certify", "smib", "--gains", "1,0", "--out", str(tmp_path / "f.json"))
    assert failing.returncode == 1 and "does NOT hold" in failing.stdout
    assert grac("verify", str(tmp_path / "f.json")).returncode == 1
    assert grac("certify", "smib", "--gains", "1", "--out", str(cert)).returncode == 2
    assert grac("certify", "smib", "--theta", "190", "--out", str(cert)).returncode == 2


def test_docs_certificate_examples_are_current():
    from pathlib import Path

    from toolkit.certificates.report import (
        GENERATED,
        TRUSTED_BASE,
        generated_page,
        trusted_base_table,
    )

    committed = (Path(__file__).parents[1] / GENERATED).read_text()
    assert committed == generated_page(), "run python -m toolkit.certificates.report"
    committed = (Path(__file__).parents[1] / TRUSTED_BASE).read_text()
    assert committed == trusted_base_table(), "run python -m toolkit.certificates.report"


def test_out_of_range_numbers_and_emptied_assumptions(obligations):
    certificate = certify(load_case("smib"), obligations=obligations)
    data = json.loads(dump_certificate(certificate), parse_float=Decimal)
    data["machines"][0]["C_max"] = "1e400"
    with pytest.raises(InputError, match="out of range"):
        parse_certificate(_encode(data))
    data["machines"][0]["C_max"] = Decimal("9e299")
    result = verify(parse_certificate(_encode(data)))
    assert not result.holds  # huge but finite: evaluated, fails, no exception
    data = json.loads(dump_certificate(certificate), parse_float=Decimal)
    data["assumptions"] = []
    assert not verify(parse_certificate(_encode(data))).holds


def test_extreme_controller_constants_are_one_sentence(tmp_path):
    out = str(tmp_path / "c.json")
    for flags in (["--beta", "1e-320"], ["--epsilon", "1e300"], ["--c-max", "nan"],
                  ["--gains", "1,inf"], ["--theta", "nan"], ["--c-hat0", "inf"],
                  ["--d-range", "0", "inf"]):
        result = grac("certify", "smib", "--out", out, *flags)
        assert result.returncode == 2, (flags, result.stderr)
        assert "Traceback" not in result.stderr and result.stderr.count("\n") == 1, flags
    assert not (tmp_path / "c.json").exists()


def test_certify_writes_nothing_new_when_any_output_fails(tmp_path, monkeypatch, obligations):
    """The certificate and its report are written together or not at all; old files survive."""
    from typer.testing import CliRunner

    import toolkit.certificates.report as report_module
    from toolkit.cli.main import app

    cert = tmp_path / "smib.json"
    cert.write_text("old certificate", encoding="utf-8")
    runner = CliRunner()
    # a report in a folder that does not exist: one sentence, the old certificate is untouched
    result = runner.invoke(app, ["certify", "smib", "--out", str(cert), "--report",
                                 str(tmp_path / "missing" / "r.md")])
    assert isinstance(result.exception, InputError), result.exception
    assert "does not exist" in str(result.exception)
    assert cert.read_text(encoding="utf-8") == "old certificate"

    # the report fails while being produced: nothing written, no temporary file left
    def broken(certificate):
        raise OSError(27, "File too large")

    monkeypatch.setattr(report_module, "markdown_report", broken)
    result = runner.invoke(app, ["certify", "smib", "--out", str(cert), "--report",
                                 str(tmp_path / "r.md")])
    assert result.exit_code != 0
    assert cert.read_text(encoding="utf-8") == "old certificate"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["smib.json"]


def test_sdp_evidence_still_certifies_and_verifies(obligations):
    """--region-method sdp: dual multipliers checked by the trusted base; a changed one fails."""
    options = CertifyOptions(theta_deg=40.0, auto=True, k_max_pu=5.0, epsilon=0.001,
                             region_method="sdp")
    certificate = certify(load_case("wscc9"), options, obligations=obligations)
    assert certificate.holds, certificate.failures
    assert all(m.bound.evidence.method == "sdp" for m in certificate.machines)
    assert verify(parse_certificate(dump_certificate(certificate))).holds
    window = certify(load_case("wscc9"), CertifyOptions(theta_deg=40.0, auto=True, k_max_pu=5.0,
                                                        epsilon=0.001), obligations=obligations)
    for a, b in zip(window.machines, certificate.machines, strict=True):
        assert a.bound.C <= b.bound.C + Fraction(1, 10**9)  # the window bound is never looser
    data = json.loads(dump_certificate(certificate), parse_float=Decimal)
    multipliers = data["machines"][0]["bound"]["evidence"]["upper"]["multipliers"]
    k = max(range(len(multipliers)), key=lambda j: Fraction(str(multipliers[j])))
    multipliers[k] = "0"
    assert not verify(parse_certificate(_encode(data))).holds
