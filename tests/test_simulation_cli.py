"""``grac simulate``: the CSV and JSON contract and one-sentence errors."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

from toolkit.cli.main import app, run
from toolkit.simulation.trajectory import read_csv, units_path

runner = CliRunner()


def test_simulate_json_and_csv(tmp_path):
    out = tmp_path / "run.csv"
    plot = tmp_path / "run.png"
    result = runner.invoke(app, ["simulate", "ne39", "--scenario", "d1", "--control", "adaptive",
                                 "--t-end", "3", "--dt", "0.02", "--out", str(out),
                                 "--plot", str(plot), "--json"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert isinstance(doc["stable"], bool)
    assert {"peak_swing_deg", "settling_time_s", "pm_sign_changes", "first_dip_pu"} <= set(doc)
    cols = read_csv(out)
    assert list(cols)[:4] == ["t", "delta_30", "omega_30", "Pm_30"]
    # t, delta, omega, Pm per machine, then c_hat, dp_hat and Pe per machine
    assert len(cols) == 1 + 6 * 10
    assert list(cols)[31:] == [f"{q}_{b}" for q in ("c_hat", "dp_hat", "Pe")
                               for b in range(30, 40)]
    assert out.read_text().startswith("t,delta_30,omega_30,Pm_30,")  # plain CSV
    units = json.loads(units_path(out).read_text())["columns"]
    assert list(units) == list(cols)
    assert (units["t"], units["delta_30"], units["omega_39"], units["c_hat_35"]) == (
        "s", "rad", "rad/s", "pu")
    assert np.allclose(np.diff(cols["t"]), 0.02)
    assert cols["t"][-1] == pytest.approx(3.0)
    assert plot.stat().st_size > 1000


def test_simulate_custom_fault_two_axis():
    result = runner.invoke(app, ["simulate", "wscc9", "--fault-bus", "8", "--fault-at", "0.1",
                                 "--clear-at", "0.18", "--trip", "8-9", "--control", "adaptive",
                                 "--model", "two-axis", "--t-end", "2", "--json"])
    assert result.exit_code == 0, result.output
    # named by its contingency name, which every case and command knows
    assert json.loads(result.stdout)["scenario"] == \
        "fault 8 at 0.1 s cleared at 0.18 s by tripping 8-9"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--scenario", "d9", "--control", "none"], "no scenario"),
        (["--scenario", "d1", "--fault-bus", "2", "--control", "none"], "not both"),
        (["--fault-bus", "2", "--fault-at", "0.5", "--clear-at", "0.4", "--control", "none"],
         "after the fault"),
        (["--fault-bus", "2", "--control", "none"], "--fault-at"),
        (["--scenario", "d1", "--control", "none", "--dt", "0"], "--dt"),
        (["--scenario", "d1", "--control", "adaptive", "--damping", "0"], "D > 0"),
        (["--scenario", "d1", "--control", "fuzzy"], "unknown control"),
        (["--scenario", "d1", "--control", "none", "--model", "six"], "unknown model"),
        (["--fault-bus", "2", "--fault-at", "0.1", "--clear-at", "0.2", "--trip", "1to2",
          "--control", "none"], "F-T"),
        (["--fault-bus", "2", "--fault-at", "0.1", "--clear-at", "0.2", "--trip", "1-30",
          "--control", "none"], "no in-service branch"),
        (["--control", "none"], "give a disturbance"),
    ],
)
def test_bad_input_is_one_sentence_with_exit_code_2(args, message, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["grac", "simulate", "ne39", *args])
    with pytest.raises(SystemExit) as exit_:
        run()
    err = capsys.readouterr().err
    assert exit_.value.code == 2, err
    assert message in err
    assert "Traceback" not in err
    assert err.strip().count("\n") == 0
