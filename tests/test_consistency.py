"""Issue 15, consistency: one base for the gains, H on the machine base, the same control names,
plausibility warnings (output and certificate), zero modes shown as such, tables never truncated.

The base conversions are recomputed here from the machines' records (``k S_m / S_b``), not taken
from the code under test.
"""

from __future__ import annotations

import copy
import json
import math
import os
import subprocess
import sys
from dataclasses import replace
from decimal import Decimal

import numpy as np
import pytest
from typer.testing import CliRunner

from toolkit.cases import load_case
from toolkit.cli.main import app, run
from toolkit.network.operating_point import operating_point

runner = CliRunner()


def _json(args):
    result = runner.invoke(app, [*args, "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def _exit(monkeypatch, capsys, *args):
    monkeypatch.setattr(sys, "argv", ["grac", *args])
    with pytest.raises(SystemExit) as exit_:
        run()
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.strip().count("\n") == 0, err
    return exit_.value.code, err


def _ratios(case):
    """S_m / S_b per controlled machine, from the records."""
    return np.array([m.mva_base / case.base_mva
                     for m in case.machines if not m.infinite_bus])


def _implausible_smib(xdp_pu):
    """smib with its machine's x'_d replaced (6 pu: E about 5.9 pu, an unstable open loop).

    A copy of the network, not smib's lazy one: results cached with that (its reduction) are
    smib's own machines'.
    """
    case = load_case("smib")
    machine = case.machines[0].model_copy(update={"xdp_pu": xdp_pu})
    return replace(case, net=copy.deepcopy(case.net), machines=(machine, *case.machines[1:]))


# -- 1. one base for every gain option ------------------------------------------------------


def test_machine_base_gains_convert_per_machine():
    from toolkit.cli.controller_options import certify_gains, system_base_gains

    ne39 = load_case("ne39")
    # a case with machines of different ratings: every conversion is its own
    ratings = [100.0, 250.0, 900.0, 1000.0, 555.0, 1000.0, 300.0, 1000.0, 1000.0, 2000.0]
    mixed = replace(ne39, net=copy.deepcopy(ne39.net), machines=tuple(
        m.model_copy(update={"mva_base": s}) for m, s in zip(ne39.machines, ratings,
                                                              strict=True)))
    expected = [1.5 * s / mixed.base_mva for s in ratings]
    assert system_base_gains(mixed, 1.5) == pytest.approx(expected, rel=1e-15)
    k1, k2 = certify_gains(mixed, (1.5, 0.25))
    assert k1 == pytest.approx(expected) and len(k2) == 10
    assert certify_gains(ne39, (1.5, 0.25)) == (pytest.approx(15.0), pytest.approx(2.5))
    assert certify_gains(ne39, None) is None


def test_certify_gains_on_the_machine_base_equal_the_library_on_the_system_base(
        tmp_path, obligations):
    from toolkit.certificates.build import CertifyOptions, certify
    from toolkit.verifier.reading import read_certificate

    case = load_case("ne39")
    out = tmp_path / "cli.json"
    result = runner.invoke(app, ["certify", "ne39", "--gains", "0.6,0.05", "--out", str(out)])
    assert result.exit_code in (0, 1), result.output
    cli = read_certificate(out)
    ratio = _ratios(case)
    library = certify(case, CertifyOptions(gains=(list(0.6 * ratio), list(0.05 * ratio))),
                      obligations=obligations)
    for a, b, r in zip(cli.machines, library.machines, ratio, strict=True):
        assert float(a.k1) == pytest.approx(0.6 * r, rel=1e-15)
        assert float(a.k2) == pytest.approx(0.05 * r, rel=1e-15)
        assert (a.k1, a.k2, a.v1_dissipation_rate, a.holds) == (b.k1, b.k2,
                                                                 b.v1_dissipation_rate, b.holds)
    assert cli.holds == library.holds


def test_eig_gains_on_the_machine_base_equal_the_library_on_the_system_base(ne39_op):
    from toolkit.linear.linearise import linearise

    doc = _json(["eig", "ne39", "--control", "linear", "--k1", "2", "--k2", "0.5"])
    ratio = _ratios(ne39_op.case)
    assert doc["controller"]["k1"] == pytest.approx(list(2.0 * ratio), rel=1e-15)
    assert "system base" in doc["gain_base"]
    modes = linearise(ne39_op, control="linear", k1=2.0 * ratio, k2=0.5 * ratio).modes().modes
    got = np.array([complex(m["real"], m["imag"]) for m in doc["modes"]])
    want = np.array([m.eigenvalue for m in modes])
    assert got.shape == want.shape
    assert np.max(np.abs(got - want)) < 1e-9


def test_gains_are_shown_on_the_machine_base():
    from toolkit.cli.gains import machine_base_region
    from toolkit.gains.region import admissible

    case = load_case("ne39")
    doc = _json(["gains", "ne39", "--d-range", "-0.5", "0.5", "--k-max", "2"])
    ratio = _ratios(case)
    omega = 2 * math.pi * case.f_hz
    for record, r in zip(doc["machines"], ratio, strict=True):
        assert record["k1"] == pytest.approx(record["k1_pu"] * r, rel=1e-12)
        assert record["k1_max"] == pytest.approx(2.0 * r, rel=1e-15)
        # d on the machine base (pu power per pu speed) -> system base pu s/rad
        assert record["d_hi"] == pytest.approx(0.5 * r / omega, rel=1e-12)
        text, _ = machine_base_region(record)
        ends = [(e["coefficient"] / r**2, e["offset"] / r)
                for e in record["region"]["boundary"]]
        # points on the machine base: inside the machine-base region iff the system-base point
        # (times S_m / S_b) is admissible
        for k1_pu, k2_pu in ((1.0, 1e-4), (1.0, 0.01), (1e-3, 0.0014), (0.1, 0.00133)):
            inside = k1_pu > 0 and all(k2_pu > c / k1_pu + o for c, o in ends)
            assert inside == bool(admissible(k1_pu * r, k2_pu * r, record["M"], record["D"],
                                             record["d_lo"], record["d_hi"]))
        assert text.startswith("k1 > 0 and k2 > max(")
    table = runner.invoke(app, ["gains", "ne39", "--d-range", "-0.5", "0.5"])
    assert table.exit_code == 0
    assert "k1 (pu/rad, machine base)" in " ".join(table.stdout.split())


def _option_help(command):
    """Option -> its help text (wrapped lines joined) from ``grac COMMAND --help``."""
    result = runner.invoke(app, [command, "--help"])
    assert result.exit_code == 0
    blocks: dict[str, str] = {}
    current = None
    for line in result.stdout.splitlines():
        text = line.strip().strip("│").strip()
        if text.startswith("--"):
            current = text.split()[0]
            blocks[current] = text
        elif current is not None and text:
            blocks[current] += " " + text
    return blocks


def test_every_gain_option_states_its_base():
    for command, options in (("certify", ("--gains", "--k-max", "--d-range", "--damping")),
                             ("gains", ("--k-max", "--d-range", "--damping")),
                             ("simulate", ("--k1", "--k2", "--damping")),
                             ("eig", ("--k1", "--k2", "--damping"))):
        blocks = _option_help(command)
        for option in options:
            assert "machine's own base" in blocks[option], (command, option, blocks[option])


# -- 2. H on the machine base ---------------------------------------------------------------


def test_network_shows_h_on_the_machine_base():
    case = load_case("ne39")
    doc = _json(["network", "ne39"])
    for row, machine in zip(doc["machines"], case.machines, strict=True):
        assert row["mva_base"] == machine.mva_base
        assert row["H_machine_s"] == machine.H_s
        assert row["H_s"] == pytest.approx(machine.H_s * machine.mva_base / case.base_mva)
    assert doc["machines"][0]["H_machine_s"] == 4.2 and doc["machines"][0]["H_s"] == 42.0
    table = runner.invoke(app, ["network", "ne39"], env={"COLUMNS": "200"})
    text = " ".join(table.stdout.split())
    assert "H (s, machine base)" in text and "S_m (MVA)" in text


def test_kundur_h_matches_andes():
    """Kundur's machines: H = 6.5 s (machines 1, 2) and 6.175 s on 900 MVA, as ANDES shows."""
    andes = pytest.importorskip("andes")
    path = andes.get_case("kundur/kundur_full.xlsx")
    doc = _json(["network", path])
    h = sorted({round(m["H_machine_s"], 6) for m in doc["machines"]})
    assert h == [6.175, 6.5]
    assert {m["mva_base"] for m in doc["machines"]} == {900.0}
    assert max(m["H_s"] for m in doc["machines"]) == pytest.approx(6.5 * 900 / 100)


# -- 3. the same control names --------------------------------------------------------------


def test_the_same_control_names_everywhere(monkeypatch, capsys):
    from toolkit.cli.controller_options import COMMAND_CONTROLS, CONTROL_NAMES
    from toolkit.linear.controls import CONTROLS as LINEAR
    from toolkit.model.controllers import CONTROLS as MODEL

    # every name a command runs is one of the shared names, and every shared name is run by
    # some command; the commands' own lists are the library's
    assert set(COMMAND_CONTROLS["eig"][0]) == set(LINEAR)
    assert set(COMMAND_CONTROLS["simulate"][0]) == set(MODEL)
    assert set(LINEAR) | set(MODEL) == set(CONTROL_NAMES)
    for command in ("simulate", "sensitivity", "eig"):
        help_text = "".join(_option_help(command)["--control"].split())  # rich wraps at "-"
        runs = COMMAND_CONTROLS[command][0]
        for name in runs:
            assert "".join(f"{name}: {CONTROL_NAMES[name]}".split()) in help_text, command
    code, err = _exit(monkeypatch, capsys, "eig", "ne39", "--control", "primitive")
    assert code == 2 and "no linearisation" in err and "--control adaptive" in err
    code, err = _exit(monkeypatch, capsys, "simulate", "ne39", "--scenario", "d1",
                      "--control", "linear")
    assert code == 2 and "grac simulate cannot take --control linear" in err
    code, err = _exit(monkeypatch, capsys, "eig", "ne39", "--control", "bogus")
    assert code == 2 and "unknown control 'bogus'" in err
    # the US spelling is accepted by both
    assert _json(["eig", "smib", "--control", "stabilizer"])["control"] == "stabiliser"


# -- 4. plausibility warnings ---------------------------------------------------------------


def test_implausible_data_are_warned_about():
    from toolkit.network.plausibility import open_loop_unstable, plausibility_warnings

    op = operating_point(_implausible_smib(6.0))
    warnings = plausibility_warnings(op)
    assert all(w.count(". ") == 0 and w.endswith(".") for w in warnings)  # one sentence each
    text = " ".join(warnings)
    assert f"|E| = {op.E[0]:.3g} pu" in text and op.E[0] > 2
    assert "x'_d = 6 pu" in text
    # the rotor angle against the infinite bus, beyond 90 degrees
    assert np.rad2deg(op.delta0[0] - op.delta0[1]) > 90 and "beyond the 90 degrees" in text
    # open loop: one machine against an infinite bus, M x'' = -K x - D x' with
    # K = dP_e/d delta (central difference on the reduced network): unstable iff K < 0
    h = 1e-6
    power = op.reduced.electrical_power
    K = (power(op.E, op.delta0 + [h, 0])[0] - power(op.E, op.delta0 - [h, 0])[0]) / (2 * h)
    M, D = op.case.M[0], op.case.D[0]
    expected = (-D + math.sqrt(D * D - 4 * M * K)) / (2 * M)
    assert K < 0
    assert [v.real for v in open_loop_unstable(op)] == pytest.approx([expected], rel=1e-6)
    assert "the open loop (classical model, no control, intact network) is unstable" in text
    assert plausibility_warnings(operating_point(_implausible_smib(0.3))) == []


def test_typical_ranges(ne39_op, wscc9_op):
    from toolkit.network.plausibility import plausibility_warnings

    ne39 = plausibility_warnings(ne39_op)
    # ne39's machine 10 (bus 39) is an equivalent of the rest of the system, H = 50 s on
    # 1000 MVA; machine 5 (bus 34) has x'_d = 1.32 pu on 1000 MVA in the source data
    assert [w.split(" has ")[0] for w in ne39] == ["the machine at bus 34",
                                                   "the machine at bus 39"]
    assert "H = 50 s" in ne39[1] and "x'_d = 1.32 pu" in ne39[0]
    # wscc9's machine 1 has H = 23.64 s on a 100 MVA base (9.55 s on its own 247.5 MVA)
    assert plausibility_warnings(wscc9_op) == [
        "the machine at bus 1 has H = 23.6 s on its 100 MVA base, outside the typical 1 to "
        "15 s of a single unit (an equivalent of a larger system, or H on another base?)."]


def test_warnings_in_the_output_and_the_certificate(ne39_op, obligations, tmp_path):
    from toolkit.certificates.build import certify
    from toolkit.network.plausibility import plausibility_warnings
    from toolkit.verifier.reading import read_certificate

    expected = plausibility_warnings(ne39_op)
    assert _json(["network", "ne39"])["warnings"] == expected
    assert _json(["gains", "ne39", "--d-range", "0", "0"])["warnings"] == expected
    assert _json(["eig", "ne39"])["warnings"] == expected
    result = runner.invoke(app, ["network", "ne39"])
    assert all(w.split(",")[0] in " ".join(result.stderr.split()) for w in expected)
    out = tmp_path / "ne39.json"
    cli = runner.invoke(app, ["certify", "ne39", "--out", str(out), "--json"])
    assert cli.exit_code == 0, cli.output
    assert json.loads(cli.stdout)["warnings"] == expected
    assert read_certificate(out).warnings == expected
    certificate = certify(load_case("ne39"), obligations=obligations)
    assert certificate.warnings == expected


def test_a_certificate_without_warnings_still_reads_and_verifies(ne39_certificate_file):
    from toolkit.certificates.verification import verify
    from toolkit.verifier.reading import parse_certificate

    data = json.loads(ne39_certificate_file.read_text(), parse_float=Decimal)
    assert data["warnings"]
    del data["warnings"]  # a version-4 file written before the field

    def default(value):
        return str(value)

    old = parse_certificate(json.dumps(data, default=default))
    assert old.warnings == [] and verify(old).holds
    data["warnings"] = ["anything at all"]  # informational: no claim rests on it
    assert verify(parse_certificate(json.dumps(data, default=default))).holds


def test_the_verifier_does_not_load_the_plausibility_checks(ne39_certificate_file):
    from independence import run_and_list_modules

    modules = run_and_list_modules(
        "from toolkit.verifier.reading import read_certificate\n"
        "from toolkit.verifier.core import verify\n"
        f"c = read_certificate({str(ne39_certificate_file)!r})\n"
        "print(len(c.warnings), verify(c).holds)")
    assert int(modules[0]) > 0 and modules[1] == "True"
    assert "toolkit.network.plausibility" not in modules
    assert not any(m.startswith("toolkit.network") for m in modules)


# -- 5. zero modes --------------------------------------------------------------------------


def test_zero_modes_are_shown_as_such():
    from toolkit.modal.modes import ZERO_MODE_RELATIVE, modal_analysis, zero_mode_tolerance

    # two machines, D = 0, no infinite bus: a defective double zero eigenvalue
    M, K = 0.1, 2.0
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-K / M, K / M, 0, 0], [K / M, -K / M, 0, 0]])
    analysis = modal_analysis(A, ["delta_1", "delta_2", "omega_1", "omega_2"], [1, 2, 1, 2])
    zeros = [m for m in analysis.modes if m.kind == "zero"]
    assert len(zeros) == 2
    assert all(math.isnan(m.damping_ratio) and m.freq_hz == 0 for m in zeros)
    assert all(m.as_json()["damping_ratio"] is None for m in zeros)
    assert analysis.modes[-2:] == tuple(zeros)  # listed last
    scale = max(abs(np.linalg.eigvals(A)))
    assert zero_mode_tolerance(np.linalg.eigvals(A)) == pytest.approx(ZERO_MODE_RELATIVE * scale)
    (swing,) = [m for m in analysis.modes if m.kind != "zero"]
    assert swing.freq_hz == pytest.approx(math.sqrt(2 * K / M) / (2 * math.pi))
    # a slow mode above the threshold is not a zero mode, one below is
    for value, kind in ((-2e-3, "real"), (-2e-7, "zero")):
        slow = modal_analysis(np.diag([value, -10.0]), ["a_1", "b_1"], [1, 1],
                              mechanical=[False, False])
        assert slow.modes[-1].kind == kind
        assert (slow.modes[-1].damping_ratio == 1.0) if kind == "real" else \
            math.isnan(slow.modes[-1].damping_ratio)


@pytest.mark.parametrize("case", ["ne39", "wscc9"])
def test_eig_at_zero_damping(case):
    from toolkit.modal.modes import ZERO_MODE_RELATIVE

    doc = _json(["eig", case, "--damping", "0"])
    values = np.array([complex(m["real"], m["imag"]) for m in doc["modes"]])
    tolerance = ZERO_MODE_RELATIVE * max(1.0, np.max(np.abs(values)))
    zeros = [m for m in doc["modes"] if m["kind"] == "zero"]
    assert len(zeros) == 2 and all(m["damping_ratio"] is None for m in zeros)
    assert all(abs(complex(m["real"], m["imag"])) <= tolerance for m in zeros)
    assert all(abs(complex(m["real"], m["imag"])) > tolerance for m in doc["modes"]
               if m["kind"] != "zero")
    table = runner.invoke(app, ["eig", case, "--damping", "0"], env={"COLUMNS": "200"})
    text = " ".join(table.stdout.split())
    assert text.count("- (zero mode)") == 2 and "2 zero modes: |λ| <=" in text
    assert "-1.0000" not in text


# -- 6. tables never truncate ---------------------------------------------------------------


def test_wide_tables_are_printed_whole():
    env = {**os.environ, "COLUMNS": "80"}
    result = subprocess.run([sys.executable, "-m", "toolkit.cli.main", "network", "ne39x2"],
                            capture_output=True, text=True, env=env, check=True)
    assert "…" not in result.stdout
    case = load_case("ne39x2")
    op = operating_point(case)
    lines = result.stdout.splitlines()
    header = next(line for line in lines if line.startswith("┃ bus ┃") and "30" in line
                  and "S_m" not in line)
    assert [c.strip() for c in header.strip("┃").split("┃")][1:] == [str(b) for b in case.buses]
    # every |Y_ij| printed with its six digits
    rows = [line for line in lines if line.startswith("│")]
    matrix = rows[-len(case.buses):]
    for row, values in zip(matrix, np.abs(op.reduced.Y), strict=True):
        cells = [c.strip() for c in row.strip("│").split("│")]
        assert [float(c) for c in cells[1:]] == pytest.approx(list(values), rel=1e-5)


def test_print_table_fits_or_widens(capsys):
    from toolkit.cli.output import print_table, stdout

    columns = [f"column {k}" for k in range(40)]
    print_table("wide", columns, [[1.2345678] * 40, [2.5] * 40])
    out = capsys.readouterr().out
    assert "…" not in out
    assert all(c in out for c in columns)
    assert out.count("1.23457") == 40 and stdout.width < len(max(out.splitlines(), key=len))
