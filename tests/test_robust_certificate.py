"""Robust certificates: one controller certified on several post-contingency networks.

- ``certify_robust`` builds one member per contingency with common gains and a common C_max
  above C_robust (the largest C_i over the members), and each member is exactly the certificate
  ``certify`` gives for that contingency with that C_max;
- ``grac verify`` checks the file with no solver, and with ``--case`` recomputes every member;
- forgeries are rejected: a member's bound lowered, a member with other gains, the summary
  edited, duplicate contingencies, a renamed member (``--case``); a dropped member is accepted,
  since a file certifies exactly the contingencies it lists, and those are reported;
- the robust path of the verifier loads nothing of the solver side.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from fractions import Fraction

import pytest
from independence import CLI_DECLARATIONS, run_and_list_modules, solver_side

from toolkit.cases import load_case
from toolkit.cases.contingency import Contingency
from toolkit.cases.scenario import TripBranch
from toolkit.certificates.build import CertifyOptions, certify
from toolkit.certificates.robust import certify_robust, robust_bounds
from toolkit.certificates.verification import verify
from toolkit.errors import InputError
from toolkit.verifier.core import finalise
from toolkit.verifier.reading import (
    MAX_DEPTH,
    MAX_MEMBERS,
    _depth,
    parse_any_certificate,
    parse_certificate,
    read_any_certificate,
)
from toolkit.verifier.robust import finalise_robust, verify_robust
from toolkit.verifier.schema import (
    Certificate,
    RobustCertificate,
    RobustMember,
    dump_certificate,
    json_schema,
)


def _fault(bus: int, frm: int, to: int) -> str:
    return Contingency(fault_bus=bus, trip=TripBranch(frm, to, at=1.1, circuit=1),
                       fault_at=1.0, clear_at=1.1).name


NAMES = (_fault(16, 16, 17), _fault(17, 16, 17), _fault(4, 4, 5),
         Contingency(fault_bus=None, trip=TripBranch(26, 27, at=1.0, circuit=1),
                     fault_at=1.0).name)
#: a listed-elsewhere contingency, for the renamed member
OTHER = _fault(5, 5, 6)


@pytest.fixture(scope="module")
def ne39():
    return load_case("ne39")


@pytest.fixture(scope="module")
def robust(ne39, obligations) -> RobustCertificate:
    return certify_robust(ne39, CertifyOptions(), NAMES, obligations=obligations)


@pytest.fixture(scope="module")
def robust_file(robust, tmp_path_factory):
    path = tmp_path_factory.mktemp("robust") / "robust.json"
    path.write_text(dump_certificate(robust), encoding="utf-8")
    return path


def grac(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", "from toolkit.cli.main import run; run()", *args],
                          capture_output=True, text=True, timeout=300)


def _round_up_3(value: float) -> Fraction:
    """The decimal with three significant digits just above ``value``, exactly."""
    exponent = math.floor(math.log10(value)) - 2
    return math.ceil(value / 10.0**exponent) * Fraction(10) ** exponent


def _with_member(robust: RobustCertificate, k: int, certificate: Certificate,
                 contingency: str | None = None) -> RobustCertificate:
    members = list(robust.members)
    members[k] = RobustMember(contingency=contingency or members[k].contingency,
                              certificate=certificate)
    return robust.model_copy(update={"members": members})


def _reread(robust: RobustCertificate) -> RobustCertificate:
    parsed = parse_any_certificate(dump_certificate(robust))
    assert isinstance(parsed, RobustCertificate)
    return parsed


# --- building -----------------------------------------------------------------------------------

def test_robust_certificate_holds_with_a_common_controller(robust, ne39):
    assert robust.holds and robust.failures == []
    assert [m.contingency for m in robust.members] == list(NAMES)
    first = robust.members[0].certificate
    for member in robust.members:
        c = member.certificate
        assert c.holds and c.network.scenario == member.contingency
        assert [(m.k1, m.k2, m.C_max) for m in c.machines] == \
            [(m.k1, m.k2, m.C_max) for m in first.machines]
    assert [m.bus for m in robust.machines] == list(range(30, 40))
    for slot, summary in enumerate(robust.machines):
        bounds = {member.contingency: member.certificate.machines[slot].bound.C
                  for member in robust.members}
        assert summary.C_robust == max(bounds.values()) == bounds[summary.worst]
        assert summary.C_max > summary.C_robust and summary.holds
        assert summary.C_max == _round_up_3(1.05 * float(summary.C_robust))
    # the cheap first pass gives the same bounds
    rows = robust_bounds(ne39, CertifyOptions(), NAMES)
    assert [float(m.C_robust) for m in robust.machines] == list(rows.max(axis=0))


def test_each_member_is_the_certificate_of_its_contingency(robust, ne39, obligations):
    """Sharing work across members changes nothing: certify with the common C_max agrees."""
    c_max = tuple(float(m.C_max) for m in robust.machines)
    member = robust.members[1]
    alone = certify(ne39, CertifyOptions(scenario=member.contingency, c_max=c_max),
                    obligations=obligations)
    assert alone.options.c_max == "given"
    assert member.certificate.model_copy(update={"options": alone.options}) == alone


def test_options_are_checked(ne39, obligations):
    with pytest.raises(InputError, match="listed twice"):
        certify_robust(ne39, CertifyOptions(), [NAMES[0], NAMES[0]], obligations=obligations)
    with pytest.raises(InputError, match="at least one"):
        certify_robust(ne39, CertifyOptions(), [], obligations=obligations)
    with pytest.raises(InputError, match="not a scenario"):
        certify_robust(ne39, CertifyOptions(scenario="d1"), NAMES[:1], obligations=obligations)
    with pytest.raises(InputError, match="no scenario"):
        certify_robust(ne39, CertifyOptions(), ["no such contingency"], obligations=obligations)
    with pytest.raises(InputError, match="trip 30-2#1 at 1.0 s"):  # islands machine 30
        certify_robust(ne39, CertifyOptions(), ["trip 30-2#1 at 1.0 s"],
                       obligations=obligations)
    with pytest.raises(InputError, match="one per controlled machine"):
        certify(ne39, CertifyOptions(c_max=(20.0, 20.0)), obligations=obligations)


def test_c_max_per_machine(ne39, obligations):
    c_max = tuple(20.0 + k for k in range(10))
    single = certify(ne39, CertifyOptions(c_max=c_max), obligations=obligations)
    assert [float(m.C_max) for m in single.machines] == list(c_max) and single.holds


def test_a_regional_robust_certificate(obligations):
    """Regional bounds on every member, C_hat starting at C_robust everywhere (one controller)."""
    options = CertifyOptions(theta_deg=40.0, auto=True, k_max_pu=5.0, epsilon=0.001,
                             c_hat0="bound")
    names = ["f8", "fault 7 at 1.0 s cleared at 1.05 s by tripping 7-8#1",
             "fault 5 at 1.0 s cleared at 1.05 s by tripping 4-5#1"]
    robust = certify_robust(load_case("wscc9"), options, names, obligations=obligations)
    assert robust.holds, robust.failures
    for member in robust.members:
        assert member.certificate.regional.self_consistent
        for m, summary in zip(member.certificate.machines, robust.machines, strict=True):
            assert m.bound.evidence.method == "window"
            assert m.transient.C_hat_start == Fraction(float(summary.C_robust))
    text = dump_certificate(robust)
    # the deepest file: window evidence three levels inside a member; the limit leaves room
    assert _depth(json.loads(text), MAX_DEPTH) == 10
    assert verify_robust(parse_any_certificate(text)).holds


# --- verifying ----------------------------------------------------------------------------------

def test_round_trip_and_readers(robust, robust_file, ne39_certificate_file):
    text = robust_file.read_text(encoding="utf-8")
    parsed = read_any_certificate(robust_file)
    assert parsed == robust and dump_certificate(parsed) == text
    assert isinstance(read_any_certificate(ne39_certificate_file), Certificate)
    with pytest.raises(InputError, match="read_any_certificate"):
        parse_certificate(text)
    assert json_schema(robust=True)["title"] == "RobustCertificate"


def test_verify_checks_every_member(robust):
    result = verify_robust(robust)
    assert result.holds, result.failures
    assert result.members == NAMES
    assert result.checked > len(NAMES) * 200
    assert verify(robust).holds


def test_grac_verify_robust(robust_file):
    run = grac("verify", str(robust_file), "--json")
    assert run.returncode == 0, run.stdout + run.stderr
    report = json.loads(run.stdout)
    assert report["holds"] and not report["case_compared"] and report["members"] == list(NAMES)
    assert set(report) == {"holds", "failures", "checked", "case_compared", "note", "members"}
    run = grac("verify", str(robust_file), "--case", "ne39")
    assert run.returncode == 0, run.stdout + run.stderr
    assert "compared exactly with case 'ne39'" in run.stdout
    assert all(name in run.stdout for name in NAMES)


# --- forgeries ----------------------------------------------------------------------------------

def test_a_lowered_bound_is_rejected(robust):
    worst = robust.machines[0].worst
    k = next(k for k, m in enumerate(robust.members) if m.contingency == worst)
    member = robust.members[k].certificate
    lowered = member.machines[0].model_copy(update={"bound": member.machines[0].bound.model_copy(
        update={"C": member.machines[0].bound.C * Fraction(9, 10)})})
    forged_member = finalise(member.model_copy(update={"machines": [lowered,
                                                                     *member.machines[1:]]}))
    forged = _reread(_with_member(robust, k, forged_member))
    result = verify_robust(forged)
    assert not result.holds
    assert any(line.startswith(f"{worst}: bus 30: global bound") for line in result.failures)
    assert any("bus 30: the summary differs from its recomputation" in line
               for line in result.failures)
    # the summary re-derived too: still rejected (the member does not hold)
    assert not verify_robust(_reread(finalise_robust(forged))).holds


def test_a_member_with_other_gains_is_rejected(robust, ne39, obligations):
    c_max = tuple(float(m.C_max) for m in robust.machines)
    other = certify(ne39, CertifyOptions(scenario=NAMES[2], gains=(3.0, 3.0), c_max=c_max),
                    obligations=obligations)
    assert other.holds  # a valid certificate on its own
    forged = _reread(finalise_robust(_with_member(robust, 2, other)))
    assert not forged.holds
    result = verify_robust(forged)
    assert not result.holds
    assert any(line.startswith(f"{NAMES[2]}: bus 30: the controller differs") and "k1" in line
               for line in result.failures), result.failures


def test_an_edited_summary_is_rejected(robust):
    machines = list(robust.machines)
    machines[3] = machines[3].model_copy(update={"C_robust": machines[3].C_robust - 1})
    result = verify_robust(_reread(robust.model_copy(update={"machines": machines})))
    assert not result.holds
    assert any(line.startswith("bus 33: the summary differs") for line in result.failures)
    # a forged verdict is rejected too
    failing = robust.model_copy(update={"holds": False, "failures": ["made up"]})
    lines = verify_robust(failing).failures
    assert any(line.startswith("failures:") for line in lines)
    assert any(line.startswith("holds:") for line in lines)


def test_duplicate_and_missing_members_are_rejected(robust):
    doubled = finalise_robust(robust.model_copy(update={
        "members": [*robust.members, robust.members[0]]}))
    assert not doubled.holds
    result = verify_robust(_reread(doubled))
    assert not result.holds
    assert any("is listed 2 times" in line for line in result.failures)
    empty = finalise_robust(robust.model_copy(update={"members": []}))
    assert not empty.holds and not verify_robust(_reread(empty)).holds
    mislabelled = _with_member(robust, 0, robust.members[0].certificate, contingency=OTHER)
    assert any("not of its contingency" in line
               for line in verify_robust(finalise_robust(mislabelled)).failures)


def test_a_dropped_member_passes_and_the_listed_contingencies_are_reported(robust, tmp_path):
    """A file certifies exactly the contingencies it lists: dropping one is not detectable."""
    dropped = finalise_robust(robust.model_copy(update={"members": list(robust.members[:-1])}))
    result = verify_robust(_reread(dropped))
    assert result.holds and result.members == NAMES[:-1]
    path = tmp_path / "dropped.json"
    path.write_text(dump_certificate(dropped), encoding="utf-8")
    run = grac("verify", str(path), "--json")
    assert run.returncode == 0 and json.loads(run.stdout)["members"] == list(NAMES[:-1])


def test_a_renamed_member_is_caught_by_the_case(robust, ne39, tmp_path):
    """A member relabelled as another contingency is self-consistent; --case recomputes it."""
    member = robust.members[2].certificate
    renamed = finalise(member.model_copy(update={
        "network": member.network.model_copy(update={"scenario": OTHER})}))
    forged = _reread(finalise_robust(_with_member(robust, 2, renamed, contingency=OTHER)))
    assert verify_robust(forged).holds  # the file alone cannot tell
    result = verify(forged, ne39)
    assert not result.holds
    assert all(line.startswith(f"{OTHER}: case: ") for line in result.failures)
    path = tmp_path / "renamed.json"
    path.write_text(dump_certificate(forged), encoding="utf-8")
    run = grac("verify", str(path), "--case", "ne39")
    assert run.returncode == 1
    assert f"{OTHER}: case: network." in run.stdout


# --- reading limits -----------------------------------------------------------------------------

def test_reader_limits_apply_to_members(robust):
    data = json.loads(dump_certificate(robust))
    too_many = {**data, "members": [{}] * (MAX_MEMBERS + 1)}
    with pytest.raises(InputError, match="members"):
        parse_any_certificate(json.dumps(too_many))
    big = json.loads(dump_certificate(robust))
    big["members"][1]["certificate"]["network"]["buses"] = list(range(2001))
    with pytest.raises(InputError, match="2001 network nodes"):
        parse_any_certificate(json.dumps(big))
    for version, member_version, expected in ((1, 4, "version 1 robust certificate"),
                                              (2, 3, "member 0.*version 3 certificate")):
        old = json.loads(dump_certificate(robust))
        old["version"] = version
        old["members"][0]["certificate"]["version"] = member_version
        with pytest.raises(InputError, match=expected):
            parse_any_certificate(json.dumps(old))


# --- independence -------------------------------------------------------------------------------

def test_the_robust_verify_path_loads_nothing_of_the_solver_side(robust_file):
    out = run_and_list_modules(
        "from toolkit.verifier.reading import read_any_certificate\n"
        "from toolkit.verifier.robust import verify_robust\n"
        f"result = verify_robust(read_any_certificate({str(robust_file)!r}))\n"
        "assert result.holds, result.failures\n"
        "import toolkit.certificates.verification as v\n"
        f"assert v.verify(read_any_certificate({str(robust_file)!r})).holds\n"
        "from toolkit.cli.main import app\n"
        f"app(['verify', {str(robust_file)!r}], standalone_mode=False)\n"
    )
    assert any("holds" in line for line in out)
    assert solver_side(out, CLI_DECLARATIONS) == []
