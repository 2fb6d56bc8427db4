"""Certificates bound to their case, and the strict reader.

Each forgery below changes the *data* of a valid certificate and then re-derives every derived
field (reference powers, bounds, Lyapunov matrices, rates, transient bounds, conditions, verdict)
with the toolkit's own formulas, so the forged file is self-consistent: the trusted base alone
accepts it, and only the exact comparison with the case (``verify --case``) can catch it.
"""

from __future__ import annotations

import json
import subprocess
import sys
from fractions import Fraction

import pytest

from toolkit.bounds.exact_arithmetic import dyadic_down
from toolkit.cases import load_case
from toolkit.certificates.build import CertifyOptions, certify, closed_form_range
from toolkit.certificates.verification import NOT_COMPARED, verify
from toolkit.errors import InputError
from toolkit.gains.decay import decay_rate, paper_rate
from toolkit.verifier.conditions import rounded_reference_powers
from toolkit.verifier.core import finalise
from toolkit.verifier.formulas import (
    lyapunov_matrix,
    lyapunov_value,
    q_prime,
    transient_bounds,
)
from toolkit.verifier.reading import MAX_NODES, parse_certificate
from toolkit.verifier.schema import Bound, Certificate, ExactEvidence, dump_certificate


@pytest.fixture(scope="module")
def ne39():
    return load_case("ne39")


@pytest.fixture(scope="module")
def intact(ne39, obligations):
    return certify(ne39, obligations=obligations)


@pytest.fixture(scope="module")
def after_d1(ne39, obligations):
    return certify(ne39, CertifyOptions(scenario="d1"), obligations=obligations)


def rederive(cert: Certificate) -> Certificate:
    """Recompute every derived field of a (global-bound) certificate from its data."""
    network = cert.network
    P_ref, Q_ref, error = rounded_reference_powers(network)
    network = network.model_copy(update={"P_ref": P_ref, "Q_ref": Q_ref, "P_ref_error": error})
    machines = []
    for m in cert.machines:
        i = m.index
        P = lyapunov_matrix(m.k1, m.k2, m.M, m.D)
        lower, upper = closed_form_range(network, i)
        C = max(upper - P_ref[i], P_ref[i] - lower) + error[i]
        dP_m = P_ref[i] - m.pm_d
        rate = float(decay_rate(float(m.k1), float(m.k2), float(m.M), float(m.D),
                                float(m.d_lo), float(m.d_hi)))
        paper = float(paper_rate(float(m.k1), float(m.k2), float(m.M), float(m.D), 0.0, 0.0))
        t = m.transient
        V0 = lyapunov_value(P, t.x1_0, t.x2_0, t.C_hat0, C, t.dP_hat0, dP_m, error[i])
        V_bound = V0 + m.epsilon * m.C_max / m.beta
        x1_max, x2_max, demand = transient_bounds(P, m.k1, m.k2, V_bound, m.C_max,
                                                  abs(dP_m) + error[i])
        machines.append(m.model_copy(update={
            "M_over_D": m.M / m.D, "P": P, "Q_lo": q_prime(m.k1, m.k2, m.d_lo, m.M, m.D),
            "Q_hi": q_prime(m.k1, m.k2, m.d_hi, m.M, m.D), "P_ref": P_ref[i], "dP_m": dP_m,
            "bound": Bound(C=C, evidence=ExactEvidence(method="exact", P_min_lower=lower,
                                                       P_max_upper=upper)),
            "v1_dissipation_rate": dyadic_down(rate * (1 - 1e-9), 60),
            "paper_rate": Fraction(paper),
            "transient": t.model_copy(update={
                "V0": V0, "V_bound": V_bound, "x1_max": x1_max, "x2_max": x2_max,
                "pm_deviation_max": demand}),
        }))
    return finalise(cert.model_copy(update={"network": network, "machines": machines}))


def _scale_machine(cert: Certificate, index: int, **factors: Fraction) -> Certificate:
    machines = list(cert.machines)
    m = machines[index]
    machines[index] = m.model_copy(update={k: getattr(m, k) * f for k, f in factors.items()})
    return cert.model_copy(update={"machines": machines})


def _forgeries(intact: Certificate, after_d1: Certificate) -> dict[str, tuple[Certificate, str]]:
    out: dict[str, tuple[Certificate, str]] = {}
    # machine 10 dropped, its node marked fixed (an infinite bus with no damping)
    nw = intact.network
    fixed = list(nw.fixed)
    fixed[9] = True
    E_min, E_max = list(nw.E_min), list(nw.E_max)
    E_min[9] = E_max[9] = nw.E_ref[9]
    damping = list(intact.case.damping_pu)
    damping[9] = Fraction(0)
    dropped = intact.model_copy(update={
        "network": nw.model_copy(update={"fixed": fixed, "E_min": E_min, "E_max": E_max}),
        "case": intact.case.model_copy(update={"damping_pu": damping}),
        "machines": intact.machines[:9]})
    out["machine dropped"] = (dropped, "machines are not the controlled machines")
    tiny = Fraction(1) + Fraction(5, 10**8)
    out["M scaled"] = (_scale_machine(intact, 2, M=tiny, H_s=tiny), "bus 32: M differs")
    d_scaled = _scale_machine(intact, 4, D=tiny)
    damping = list(intact.case.damping_pu)
    damping[4] *= tiny
    d_scaled = d_scaled.model_copy(update={
        "case": intact.case.model_copy(update={"damping_pu": damping})})
    out["D scaled"] = (d_scaled, "bus 34: D differs")
    factor = Fraction(1) + Fraction(9, 10**8)
    G = [[v if r == c else v * factor for c, v in enumerate(row)] for r, row in enumerate(nw.G)]
    B = [[v if r == c else v * factor for c, v in enumerate(row)] for r, row in enumerate(nw.B)]
    out["admittances scaled"] = (intact.model_copy(update={
        "network": nw.model_copy(update={"G": G, "B": B})}), "network.G differs")
    out["another case's name"] = (intact.model_copy(update={
        "case": intact.case.model_copy(update={"name": "wscc9"})}), "case.name differs")
    # scenario d1 named over the intact network's data, with d1's state at clearing
    named = intact.model_copy(update={
        "network": nw.model_copy(update={"scenario": "d1", "state": after_d1.network.state}),
        "machines": [m.model_copy(update={"transient": d.transient}) for m, d in
                     zip(intact.machines, after_d1.machines, strict=True)]})
    out["scenario over intact data"] = (named, "network.G differs")
    replaced = after_d1.model_copy(update={"machines": [
        m.model_copy(update={"transient": m.transient.model_copy(update={
            "x1_0": m.transient.x1_0 / 2})}) for m in after_d1.machines]})
    out["post-fault state replaced"] = (replaced, "initial state x1_0 differs")
    return out


def test_forged_certificates_are_self_consistent_but_rejected_against_the_case(
        ne39, intact, after_d1):
    assert verify(intact, ne39).holds and verify(after_d1, ne39).holds
    for label, (forged, expected) in _forgeries(intact, after_d1).items():
        forged = parse_certificate(dump_certificate(rederive(forged)))
        alone = verify(forged)
        assert alone.holds, (label, alone.failures[:3])  # only the comparison can catch it
        against = verify(forged, ne39)
        assert not against.holds, label
        assert any(expected in line for line in against.failures), (label, against.failures)
        assert all(line.startswith("case: ") for line in against.failures), label


def test_derived_data_cannot_be_shifted_even_without_a_case(intact):
    nw = intact.network
    P_ref = list(nw.P_ref)
    P_ref[3] += Fraction(1, 10**12)
    shifted = intact.model_copy(update={"network": nw.model_copy(update={"P_ref": P_ref})})
    machines = list(shifted.machines)
    machines[3] = machines[3].model_copy(update={"P_ref": P_ref[3]})
    result = verify(finalise(shifted.model_copy(update={"machines": machines})))
    assert not result.holds
    assert any("reference powers" in line for line in result.failures)
    E_min = list(nw.E_min)
    E_min[2] *= Fraction(1) - Fraction(1, 10**12)
    boxed = finalise(intact.model_copy(update={
        "network": nw.model_copy(update={"E_min": E_min})}))
    assert not verify(boxed).holds


def test_a_fault_on_certificate_is_reproduced_exactly(ne39, after_d1):
    from toolkit.certificates.binding import compare_with_case

    assert compare_with_case(after_d1, ne39) == []
    assert after_d1.machines[0].transient.t0 > 0


def grac(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", "from toolkit.cli.main import run; run()", *args],
                          capture_output=True, text=True, timeout=300)


def test_verify_says_what_it_did_and_did_not_compare(tmp_path, intact):
    path = tmp_path / "ne39.json"
    path.write_text(dump_certificate(intact), encoding="utf-8")
    alone = grac("verify", str(path))
    assert alone.returncode == 0 and NOT_COMPARED in " ".join(alone.stdout.split())
    bound = grac("verify", str(path), "--case", "ne39", "--json")
    assert bound.returncode == 0
    data = json.loads(bound.stdout)
    assert data["holds"] and data["case_compared"]
    forged = rederive(intact.model_copy(update={
        "case": intact.case.model_copy(update={"name": "wscc9"})}))
    path.write_text(dump_certificate(forged), encoding="utf-8")
    rejected = grac("verify", str(path), "--case", "ne39")
    assert rejected.returncode == 1
    assert "case: case.name differs" in rejected.stdout


# --- the strict, bounded reader ----------------------------------------------------------------

@pytest.fixture(scope="module")
def text(intact):
    return dump_certificate(intact)


@pytest.mark.parametrize(("edit", "message"), [
    (lambda t: t.replace('"bus": 30', '"bus": "30"', 1), "malformed"),
    (lambda t: t.replace('"index": 0', '"index": 0.0', 1), "malformed"),
    (lambda t: t.replace('"version": 4', '"version": true', 1), "malformed"),
    (lambda t: t.replace('"holds": true', '"holds": 1', 1), "malformed"),
    (lambda t: t.replace('"version": 4', '"version": 4, "version": 4', 1), "appears twice"),
    (lambda t: t.replace('"version": 4', '"version": 3', 1), "version 3 certificate"),
    (lambda t: t.replace('"bus": 30', '"bus": ' + "1" * 1_000_000, 1), "characters"),
    (lambda t: t.replace('"bus": 30', '"bus": 3' + "0" * 5000 + "e-5000", 1), "characters"),
    (lambda t: "[" * 100_000 + "]" * 100_000, "nested"),
    (lambda t: t.replace('"bus": 30', '"bus": NaN', 1), "NaN"),
])
def test_the_reader_rejects_coercions_duplicates_and_extremes(text, edit, message):
    with pytest.raises(InputError, match=message):
        parse_certificate(edit(text))


def test_the_reader_rejects_encodings_binary_and_size(text, tmp_path):
    from toolkit.verifier.reading import read_certificate

    for name, data in (("utf16.json", text.encode("utf-16")), ("binary.json", bytes(range(256))),
                       ("bom.json", b"\xef\xbb\xbf" + text.encode())):
        path = tmp_path / name
        path.write_bytes(data)
        with pytest.raises(InputError):
            read_certificate(path)
    many = json.dumps({"schema_name": "grac-certificate", "version": 4,
                       "machines": [{}] * (MAX_NODES + 1)})
    with pytest.raises(InputError, match="machines"):
        parse_certificate(many)
    with pytest.raises(InputError, match="cannot read"):
        read_certificate(tmp_path / "missing.json")


def test_malformed_shapes_and_oversized_multipliers_are_failures_not_crashes(intact, obligations):
    """A review found IndexError escaping verify and unbounded SDP multipliers; both fail now."""
    m = intact.machines[0]
    for update in ({"Q_lo": []}, {"P": [[Fraction(1)]]}):
        forged = intact.model_copy(update={"machines": [m.model_copy(update=update),
                                                        *intact.machines[1:]]})
        result = verify(parse_certificate(dump_certificate(forged)))
        assert not result.holds
    sdp = certify(load_case("smib"), CertifyOptions(theta_deg=60.0, region_method="sdp"),
                  obligations=obligations)
    assert verify(sdp).holds
    machine = sdp.machines[0]
    evidence = machine.bound.evidence
    lam = list(evidence.upper.multipliers)
    lam[0] += Fraction(1, 3**200)  # not dyadic, huge denominator
    forged = sdp.model_copy(update={"machines": [machine.model_copy(update={
        "bound": machine.bound.model_copy(update={"evidence": evidence.model_copy(update={
            "upper": evidence.upper.model_copy(update={"multipliers": lam})})})})]})
    result = verify(finalise(forged))
    assert not result.holds
    assert any("within its limits" in line for line in result.failures)
