"""Controller options and ``--certificate`` of ``grac simulate``, ``sensitivity`` and ``eig``.

Issue 13, part 5 ("simulate what was certified"): the options reach the model, a certificate's
constants become the simulated controller's, a certificate of another case is refused, explicit
options take precedence over the certificate's, and the bound-ratio report agrees with ratios
computed here from the trajectory and the certificate's numbers.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

from toolkit.cases import load_case
from toolkit.cli.main import app, run
from toolkit.simulation.trajectory import read_csv
from toolkit.verifier.reading import read_certificate

runner = CliRunner()

CERTIFIED = {"k1": ("k1",), "k2": ("k2",), "epsilon": ("epsilon",), "beta": ("beta",),
             "c_max": ("C_max",), "c_hat0": ("transient", "C_hat_start"),
             "dp_hat0": ("transient", "dP_hat_start")}


def _value(machine, path):
    for name in path:
        machine = getattr(machine, name)
    return float(machine)


@pytest.fixture(scope="module")
def d1_certificate(tmp_path_factory, obligations):
    """``certify ne39 --scenario d1 --auto`` written to a file."""
    from toolkit.certificates.build import CertifyOptions, certify
    from toolkit.verifier.schema import dump_certificate

    certificate = certify(load_case("ne39"), CertifyOptions(scenario="d1", auto=True),
                          obligations=obligations)
    path = tmp_path_factory.mktemp("certificates") / "ne39-d1.json"
    path.write_text(dump_certificate(certificate), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def smib_certificate(tmp_path_factory, obligations):
    from toolkit.certificates.build import certify
    from toolkit.verifier.schema import dump_certificate

    path = tmp_path_factory.mktemp("certificates") / "smib.json"
    path.write_text(dump_certificate(certify(load_case("smib"), obligations=obligations)),
                    encoding="utf-8")
    return path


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


def _ratings(case):
    """S_m / S_b of every controlled machine: a machine-base gain times it is the system base's."""
    return [m.mva_base / case.base_mva for m, d in zip(case.machines, case.dynamic, strict=True)
            if d]


def test_an_option_reaches_the_model(tmp_path, ne39_op):
    from toolkit.simulation.integrate import simulate

    out = tmp_path / "k1.csv"
    doc = _json(["simulate", "ne39", "--scenario", "d1", "--control", "adaptive", "--k1", "2",
                 "--t-end", "2", "--dt", "0.02", "--out", str(out)])
    # --k1 is on each machine's own base (1000 MVA on ne39): the library gets 2 S_m / S_b
    system = [2.0 * r for r in _ratings(ne39_op.case)]
    assert system == [20.0] * 10
    assert doc["controller"]["k1"] == system
    assert doc["controller"]["k2"] == [1.0] * 10  # the library's default, system base
    assert doc["certificate"] is None and doc["certified_bounds"] is None
    cols = read_csv(out)
    scenario = ne39_op.case.scenario("d1")
    same = simulate(ne39_op, scenario, control="adaptive", t_end=2.0, dt=0.02, k1=20.0)
    default = simulate(ne39_op, scenario, control="adaptive", t_end=2.0, dt=0.02)
    k = same.column(30)
    assert np.array_equal(cols["delta_30"], same.delta[:, k])
    assert np.array_equal(cols["Pm_30"], same.pm[:, k])
    assert np.max(np.abs(same.delta - default.delta)) > 1e-3


def test_per_machine_lists(monkeypatch, capsys):
    c_max = [float(12 + k) for k in range(10)]
    doc = _json(["simulate", "ne39", "--scenario", "d1", "--control", "adaptive", "--t-end",
                 "0.7", "--c-max", ",".join(map(str, c_max)), "--k2", "0.5"])
    assert doc["controller"]["buses"] == list(range(30, 40))
    assert doc["controller"]["c_max"] == c_max
    assert doc["controller"]["k2"] == [0.5 * r for r in _ratings(load_case("ne39"))]
    code, err = _exit(monkeypatch, capsys, "simulate", "ne39", "--scenario", "d1",
                      "--control", "adaptive", "--c-max", "12,13")
    assert code == 2 and "--c-max takes one value or 10" in err


@pytest.mark.parametrize(("args", "message"), [
    (["--k1", "0"], "--k1 must be > 0 pu/rad"),
    (["--beta", "-1"], "--beta must be >= 0 1/s"),
    (["--epsilon", "nan"], "--epsilon must be finite"),
    (["--k2", "fast"], "--k2 takes a number"),
    (["--c-hat0", "11"], "c_hat0 must be below c_max"),
])
def test_bad_values_are_one_sentence(args, message, monkeypatch, capsys):
    code, err = _exit(monkeypatch, capsys, "simulate", "ne39", "--scenario", "d1",
                      "--control", "adaptive", *args)
    assert code == 2 and message in err


def test_the_certificate_is_what_is_simulated(d1_certificate):
    certificate = read_certificate(d1_certificate)
    doc = _json(["simulate", "ne39", "--certificate", str(d1_certificate), "--t-end", "1"])
    assert doc["scenario"] == "d1" and doc["control"] == "adaptive"
    assert doc["certificate"] == str(d1_certificate) and doc["overridden"] == []
    assert doc["controller"]["buses"] == [m.bus for m in certificate.machines]
    for name, path in CERTIFIED.items():
        assert doc["controller"][name] == [_value(m, path) for m in certificate.machines], name
    assert len({*doc["controller"]["c_max"]}) > 1  # per machine, not one number
    bounds = doc["certified_bounds"]
    assert bounds["limits"] is True and bounds["covered"] is False
    assert any("limits" in reason for reason in bounds["reasons"])


def test_explicit_options_take_precedence(d1_certificate):
    certificate = read_certificate(d1_certificate)
    doc = _json(["simulate", "ne39", "--certificate", str(d1_certificate), "--t-end", "1",
                 "--k1", "2", "--epsilon", "0.1", "--no-limits"])
    assert doc["controller"]["k1"] == [2.0 * r for r in _ratings(load_case("ne39"))]
    assert doc["controller"]["c_max"] == [float(m.C_max) for m in certificate.machines]
    assert doc["overridden"] == ["k1"]  # epsilon 0.1 is the certificate's own value
    bounds = doc["certified_bounds"]
    reasons = [r for r in bounds["reasons"] if "holds flag" not in r]
    assert not bounds["covered"] and reasons == ["controller options replace the certificate's k1"]


def test_a_certificate_of_another_case_is_refused(smib_certificate, d1_certificate,
                                                  monkeypatch, capsys):
    code, err = _exit(monkeypatch, capsys, "simulate", "ne39", "--certificate",
                      str(smib_certificate), "--scenario", "d1")
    assert code == 2 and "certifies case 'smib', not case 'ne39'" in err
    code, err = _exit(monkeypatch, capsys, "simulate", "ne39", "--certificate",
                      str(d1_certificate), "--damping", "3")
    assert code == 2 and "other data of case 'ne39'" in err
    code, err = _exit(monkeypatch, capsys, "eig", "ne39", "--certificate", str(smib_certificate))
    assert code == 2 and "certifies case 'smib'" in err
    code, err = _exit(monkeypatch, capsys, "simulate", "smib", "--certificate",
                      str(smib_certificate))
    assert code == 2 and "undisturbed network" in err


def test_bound_ratios_match_an_independent_computation(d1_certificate, tmp_path, ne39_op):
    certificate = read_certificate(d1_certificate)
    out = tmp_path / "run.csv"
    doc = _json(["simulate", "ne39", "--certificate", str(d1_certificate), "--no-limits",
                 "--t-end", "4", "--out", str(out)])
    cols = read_csv(out)
    t0 = float(certificate.machines[0].transient.t0)
    after = cols["t"] >= t0 - 1e-9
    expected = {}
    for k, m in enumerate(certificate.machines):
        x1 = ne39_op.delta0[m.index] - cols[f"delta_{m.bus}"][after]
        x2 = -cols[f"omega_{m.bus}"][after]
        dpm = cols[f"Pm_{m.bus}"][after] - ne39_op.Pm0[m.index]
        expected[m.bus] = {
            "x1": np.max(np.abs(x1)) / float(m.transient.x1_max),
            "x2": np.max(np.abs(x2)) / float(m.transient.x2_max),
            "pm_deviation": np.max(np.abs(dpm)) / float(m.transient.pm_deviation_max),
        }
        assert doc["certified_bounds"]["machines"][k]["bus"] == m.bus
    report = doc["certified_bounds"]
    for row in report["machines"]:
        for name in ("x1", "x2", "pm_deviation"):
            assert row[name] == pytest.approx(expected[row["bus"]][name], rel=1e-9, abs=1e-12)
    for name in ("x1", "x2", "pm_deviation"):
        bus = max(expected, key=lambda b: expected[b][name])
        assert report["bounds"][name]["bus"] == bus
        assert report["bounds"][name]["ratio"] == pytest.approx(expected[bus][name], rel=1e-9)
    # the certified run: the certificate's scenario, controller and no limits
    assert report["covered"] is certificate.holds and report["limits"] is False
    assert report["within"] is True and report["exceeded"] == []
    assert "pair_excursion" not in report["bounds"]


def test_leaving_a_bound_is_said(d1_certificate):
    result = runner.invoke(app, ["simulate", "ne39", "--certificate", str(d1_certificate),
                                 "--control", "none", "--t-end", "5"])
    assert result.exit_code == 0, result.output
    text = " ".join(result.stdout.split())
    assert "LEFT the certified bound of x1" in text
    assert "not the certified run: " in text
    assert "the run's control is none, the certificate's the adaptive control" in text


def test_eig_and_sensitivity_take_the_certificate(d1_certificate, ne39_op):
    from toolkit.certificates.controller import load_certified_controller
    from toolkit.linear.linearise import linearise
    from toolkit.model.closed_loop import closed_loop
    from toolkit.simulation.integrate import Simulator

    parameters = dict(load_certified_controller(d1_certificate).parameters)
    doc = _json(["eig", "ne39", "--certificate", str(d1_certificate)])
    assert doc["control"] == "adaptive" and doc["certificate"] == str(d1_certificate)
    assert doc["controller"]["c_max"] == list(parameters["c_max"])
    modes = linearise(ne39_op, control="adaptive", **parameters).modes().modes
    assert [m["real"] for m in doc["modes"]] == pytest.approx(
        [m.eigenvalue.real for m in modes], rel=1e-9)
    default = _json(["eig", "ne39", "--control", "adaptive"])
    assert [m["real"] for m in default["modes"]] != pytest.approx([m["real"]
                                                                   for m in doc["modes"]])
    doc = _json(["sensitivity", "ne39", "--certificate", str(d1_certificate), "--wrt", "beta",
                 "--t-end", "2"])
    assert doc["scenario"] == "d1" and doc["controller"]["k2"] == list(parameters["k2"])
    # grac sensitivity differentiates the paper's law (no anti-windup) by default
    loop = closed_loop(ne39_op, control="adaptive", anti_windup=False, **parameters)
    traj = Simulator(loop, ne39_op.case.scenario("d1"), t_end=2.0, dt=0.01).run()
    assert doc["metrics"]["angle_error"]["value"] == pytest.approx(
        traj.quadratures["angle_error"], rel=1e-6)


def test_a_robust_certificate_needs_a_member_scenario(tmp_path, obligations, monkeypatch,
                                                      capsys):
    from toolkit.certificates.build import CertifyOptions
    from toolkit.certificates.robust import certify_robust
    from toolkit.verifier.schema import dump_certificate

    names = ["trip 26-27#1 at 1.0 s", "trip 16-17#1 at 1.0 s"]
    robust = certify_robust(load_case("ne39"), CertifyOptions(), names, obligations=obligations)
    path = tmp_path / "robust.json"
    path.write_text(dump_certificate(robust), encoding="utf-8")
    code, err = _exit(monkeypatch, capsys, "simulate", "ne39", "--certificate", str(path))
    assert code == 2 and "certifies 2 contingencies" in err
    doc = _json(["simulate", "ne39", "--certificate", str(path), "--scenario", names[1],
                 "--t-end", "2", "--no-limits"])
    report = doc["certified_bounds"]
    assert report["member"] == names[1] and report["scenario"] == names[1]
    assert doc["controller"]["c_max"] == [float(m.C_max) for m in robust.machines]
    assert report["within"] is True


def test_the_options_are_declared_once_and_help_stays_light():
    from toolkit.certificates.controller import CERTIFIED_PARAMETERS
    from toolkit.cli import controller_options
    from toolkit.model.parameters import CONTROLLER_PARAMETERS

    assert controller_options._CERTIFIED == CERTIFIED_PARAMETERS
    for command in ("simulate", "sensitivity", "eig"):
        text = runner.invoke(app, [command, "--help"]).stdout
        for param in CONTROLLER_PARAMETERS:
            assert controller_options.option_name(param) + " " in text, (command, param.name)
        assert "--certificate CERT.json" in text
    code = ("import sys\nsys.argv = ['grac', 'simulate', '--help']\nimport toolkit.cli.main as m\n"
            "try:\n    m.run()\nexcept SystemExit:\n    pass\n"
            "print(sorted({n.split('.')[0] for n in sys.modules} & {'numpy', 'casadi', "
            "'pandapower', 'scipy'}), file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=True)
    assert done.stderr.strip().splitlines()[-1] == "[]"


def test_the_pair_excursion_of_a_regional_certificate(tmp_path, obligations, ne39_op):
    from toolkit.certificates.build import CertifyOptions, certify
    from toolkit.verifier.schema import dump_certificate

    certificate = certify(load_case("ne39"), CertifyOptions(scenario="d1", auto=True,
                                                            theta_deg=60.0),
                          obligations=obligations)
    path = tmp_path / "regional.json"
    path.write_text(dump_certificate(certificate), encoding="utf-8")
    out = tmp_path / "run.csv"
    doc = _json(["simulate", "ne39", "--certificate", str(path), "--no-limits", "--t-end", "2",
                 "--out", str(out)])
    cols = read_csv(out)
    after = cols["t"] >= 0.6 - 1e-9
    buses = ne39_op.case.buses
    excursion = np.column_stack([cols[f"delta_{b}"][after] - ne39_op.delta0[k]
                                 for k, b in enumerate(buses)])
    spread = excursion.max(axis=1) - excursion.min(axis=1)
    k = int(np.argmax(spread))
    pair = doc["certified_bounds"]["bounds"]["pair_excursion"]
    assert pair["ratio"] == pytest.approx(spread[k] / np.deg2rad(60.0), rel=1e-9)
    assert set(pair["pair"]) == {buses[int(np.argmax(excursion[k]))],
                                 buses[int(np.argmin(excursion[k]))]}
    assert pair["bound"] == pytest.approx(np.pi / 3) and pair["unit"] == "rad"
