"""Issue 13 (part 2): the certified region of the loop with its P_m limits."""

from __future__ import annotations

import json
from fractions import Fraction

import numpy as np
import pytest

from toolkit.certificates.build import CertifyOptions, certify
from toolkit.certificates.region import PmLimits, region_levels, with_region
from toolkit.verifier.core import finalise, verify
from toolkit.verifier.exact import PI_LOW
from toolkit.verifier.reading import parse_certificate
from toolkit.verifier.region import demand_deviation, region_section
from toolkit.verifier.schema import dump_certificate

#: C_max at each machine's rating (10 pu), a smoothing too small to matter against the levels
RATED = CertifyOptions(theta_deg=0.25, pm_limits=(0.0, 1.05), c_max="rating", c_hat0="bound",
                       epsilon=1e-6, beta=1.0)


@pytest.fixture(scope="module")
def ne39_case(ne39_op):
    return ne39_op.case


@pytest.fixture(scope="module")
def rated(ne39_case, obligations):
    return certify(ne39_case, RATED, obligations=obligations)


def test_a_rated_authority_certificate_holds_on_ne39_and_states_its_region(rated, ne39_case):
    ratings = [m.mva_base / ne39_case.base_mva for m in ne39_case.machines]
    assert [float(m.C_max) for m in rated.machines] == pytest.approx(ratings)
    assert all(m.C_max <= Fraction(10) for m in rated.machines)
    assert rated.holds and rated.region is not None and rated.region.holds
    assert verify(rated).holds
    theta = rated.network.theta_deg * PI_LOW / 180
    radii = sorted((m.x1_radius for m in rated.region.machines), reverse=True)
    assert radii[0] + radii[1] < theta
    for m, entry in zip(rated.machines, rated.region.machines, strict=True):
        assert entry.pm_min < entry.demand_low < m.P_ref < entry.demand_high < entry.pm_max
        assert entry.entry_level == entry.level - m.epsilon * m.C_max / m.beta > 0
        assert entry.initial_inside  # the intact network's equilibrium is inside


def test_the_region_survives_a_round_trip_through_the_file(rated, tmp_path):
    path = tmp_path / "region.json"
    path.write_text(dump_certificate(rated), encoding="utf-8")
    parsed = parse_certificate(path.read_text(encoding="utf-8"), str(path))
    assert parsed == rated and verify(parsed).holds


def test_an_enlarged_region_is_rejected(rated):
    """Levels raised by 20 % with every field re-derived: verify finds the demand or the
    angles outside, and a forged verdict on top is rejected too."""
    region = rated.region
    levels = [e.level * Fraction(6, 5) for e in region.machines]
    bigger = finalise(rated.model_copy(update={"region": region_section(
        rated, region.claim, region.pm_min, region.pm_max_ratio, region.obligation.status,
        levels)}))
    assert not bigger.holds and not verify(bigger).holds
    failed = {c.name.split(": ")[-1] for c in bigger.region.conditions if not c.passed}
    assert failed & {"demand inside the limits", "angles inside Theta"}
    forged_region = bigger.region.model_copy(update={
        "conditions": rated.region.conditions, "holds": True})
    forged = bigger.model_copy(update={"region": forged_region, "holds": True, "failures": []})
    result = verify(forged)
    assert not result.holds
    assert any("fails" in line for line in result.failures)


@pytest.mark.parametrize("field", ["x1_radius", "demand_high", "entry_level", "pm_max"])
def test_an_edited_region_field_is_rejected(rated, field):
    entries = list(rated.region.machines)
    entries[3] = entries[3].model_copy(update={field: getattr(entries[3], field) * 2})
    edited = rated.model_copy(update={"region": rated.region.model_copy(
        update={"machines": entries})})
    assert not verify(edited).holds


def test_the_levels_are_the_largest_the_demand_allows(rated):
    """Raising the binding machine's level by 1e-6 (relative) breaks its own constraint."""
    for m, entry in zip(rated.machines, rated.region.machines, strict=True):
        error = rated.network.P_ref_error[m.index]
        up = entry.level * (1 + Fraction(1, 10**6))
        deviation = demand_deviation(m.P, m.k1, m.k2, m.bound.C, m.C_max, up, error)
        theta = rated.network.theta_deg * PI_LOW / 180
        headroom_hit = not (entry.pm_min < m.P_ref - deviation
                            and m.P_ref + deviation < entry.pm_max)
        angle_hit = entry.x1_radius * (1 + Fraction(1, 10**6)) > theta / 2
        assert headroom_hit or angle_hit or entry.x1_radius == max(
            e.x1_radius for e in rated.region.machines)


def test_the_demand_bound_holds_on_random_states_of_the_level_set(rated):
    """Sampled states with V_i <= level: the demanded P_m of the controller's own formula
    stays inside [demand_low, demand_high] (an independent float evaluation)."""
    rng = np.random.default_rng(13)
    for m, entry in zip(rated.machines, rated.region.machines, strict=True):
        P = np.array([[float(v) for v in row] for row in m.P])
        L = np.linalg.cholesky(P)
        c = float(entry.level)
        for _ in range(400):
            z = rng.normal(size=4)
            z *= np.sqrt(2 * c) * rng.uniform() ** 0.25 / np.linalg.norm(z)
            x = np.linalg.solve(L.T, z[:2])  # x^T P x = |z[:2]|^2
            phi, psi = z[2], z[3]
            c_hat = min(float(m.bound.C) + phi, float(m.C_max))
            if c_hat < 0:
                continue
            g = rng.uniform(-1, 1)
            demand = float(m.P_ref) + float(m.k1) * x[0] + float(m.k2) * x[1] + c_hat * g + psi
            assert float(entry.demand_low) - 1e-12 <= demand <= float(entry.demand_high) + 1e-12


def test_d1_has_no_region_because_its_desired_point_needs_more_than_the_limit(ne39_case):
    """After d1 machine 10 (bus 39) must produce P_ei^r = 11.44 pu at the desired angles,
    above 1.05 P_m0 = 10.51 pu: no level of it keeps the demand inside the limits."""
    cert = certify(ne39_case, CertifyOptions(scenario="d1", theta_deg=0.25,
                                             pm_limits=(0.0, 1.05), c_hat0="bound",
                                             epsilon=1e-6, beta=1.0))
    m39 = next(m for m in cert.machines if m.bus == 39)
    assert float(m39.P_ref) > 1.05 * float(m39.pm_d)
    assert not cert.region.holds and not cert.holds
    entry = next(e for e in cert.region.machines if e.bus == 39)
    assert entry.level == 0
    assert any(line.startswith("region: bus 39: level") for line in cert.failures)


def test_a_region_needs_regional_bounds_and_sane_limits(ne39_case):
    from toolkit.errors import InputError

    with pytest.raises(InputError, match="regional bounds"):
        certify(ne39_case, CertifyOptions(pm_limits=(0.0, 1.05)))
    with pytest.raises(InputError, match="ratio must be positive"):
        PmLimits(0.0, -1.0)
    with pytest.raises(InputError, match="'rating'"):
        certify(ne39_case, CertifyOptions(c_max="ratings"))


def test_levels_are_recomputed_identically_from_the_certificate(rated):
    assert region_levels(rated, PmLimits(0.0, 1.05)) == [e.level for e in rated.region.machines]
    again = with_region(rated, PmLimits(0.0, 1.05), "proved")
    assert again == rated
    json.loads(dump_certificate(again))
