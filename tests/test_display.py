"""Notebook views and data out: HTML tables, pandas frames, the long trajectory CSV, P_e.

Every value shown is compared with the object it shows, recomputed independently where it is
derived (inertia on the system base, angles in degrees, mode frequencies, the electrical power
from the reduced network's own formula).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from toolkit.bounds import bound_problem, machine_bounds
from toolkit.cases import load_case
from toolkit.display import (
    BoundRecords,
    case_frame,
    certificate_frame,
    html_table,
    operating_point_frame,
)
from toolkit.linear import linearise
from toolkit.model.closed_loop import closed_loop
from toolkit.network import operating_point
from toolkit.simulation.integrate import Simulator
from toolkit.simulation.trajectory import UNITS, electrical_powers, read_csv, units_path


def _body_rows(text: str) -> int:
    return len(re.findall(r"<tr>", text.split("<tbody>", 1)[1]))


@pytest.fixture(scope="module")
def ne39():
    case = load_case("ne39")
    return case, operating_point(case)


def test_html_table_escapes_and_keeps_every_row():
    rows = [[k, k / 3, None, float("nan"), "<b>"] for k in range(250)]
    text = html_table(["n", "x (pu)", "none", "nan", "tag"], rows, caption="a & b")
    assert _body_rows(text) == 250
    assert "&lt;b&gt;" in text and "<b>" not in text and "a &amp; b" in text
    assert "0.333333" in text and "..." not in text


def test_case_table_has_every_machine_beyond_ten():
    case = load_case("ne39x2")
    text = case._repr_html_()
    assert len(case.machines) == 20
    assert _body_rows(text) == 20
    for bus in case.buses:
        assert f">{bus}<" in text
    frame = case_frame(case)
    assert list(frame.index) == list(case.buses)
    omega_s = 2 * math.pi * case.f_hz
    for m, d in zip(case.machines, case.damping_pu, strict=True):
        h_sys = m.H_s * m.mva_base / case.base_mva
        row = frame.loc[m.bus]
        assert row["H (s, system base)"] == pytest.approx(h_sys, rel=1e-12)
        assert row["M (pu s^2/rad)"] == pytest.approx(2 * h_sys / omega_s, rel=1e-12)
        d_sys = d * m.mva_base / case.base_mva / omega_s
        assert row["D (pu s/rad)"] == pytest.approx(d_sys, rel=1e-12)
        assert row["M/D (s)"] == pytest.approx(2 * h_sys / (d * m.mva_base / case.base_mva),
                                               rel=1e-12)


def test_operating_point_table(ne39):
    case, op = ne39
    text = op._repr_html_()
    assert _body_rows(text) == len(case.machines)
    frame = operating_point_frame(op)
    assert np.allclose(frame["delta0 (deg)"], op.delta0 * 180 / math.pi, rtol=0, atol=1e-12)
    assert np.allclose(frame["Pm0 (pu)"], op.Pm0, rtol=0, atol=0)
    assert np.allclose(frame["|V_t| (pu)"], np.abs(op.terminal_voltage), rtol=0, atol=1e-15)
    # E behind ra + j x'd from the terminal quantities, independently
    emf = op.terminal_voltage + op.machine_impedance * op.current
    assert np.allclose(frame["E (pu)"], np.abs(emf), rtol=1e-9)


def test_bounds_records_are_a_list_with_a_table_and_a_frame(ne39):
    _, op = ne39
    records = machine_bounds(bound_problem(op), theta_deg=30.0)
    assert isinstance(records, list) and isinstance(records, BoundRecords)
    assert json.loads(json.dumps(records)) == json.loads(json.dumps(list(records)))
    frame = records.to_pandas()
    assert list(frame.index) == [r["bus"] for r in records]
    for r in records:
        assert frame.loc[r["bus"], "C_exact"] == r["C_exact"]
        assert frame.loc[r["bus"], "C_region"] == r["C_region"]
    assert frame.attrs["theta_deg"] == 30.0 and frame.attrs["units"]["C_exact"] == "pu"
    text = records._repr_html_()
    assert _body_rows(text) == len(records) and "Theta = 30 deg" in text


def test_modes_frame_matches_the_eigenvalues(ne39):
    _, op = ne39
    analysis = linearise(op, "none").modes()
    frame = analysis.to_pandas()
    assert len(frame) == len(analysis.modes)
    eig = np.array([m.eigenvalue for m in analysis.modes])
    assert np.array_equal(frame["real (1/s)"].to_numpy(), eig.real)
    assert np.allclose(frame["frequency (Hz)"], np.abs(eig.imag) / (2 * math.pi), atol=1e-12)
    finite = np.isfinite(frame["damping ratio"])
    assert np.allclose(frame["damping ratio"][finite], -eig.real[finite] / np.abs(eig[finite]))
    # every pair of the state matrix appears once (imag > 0) or as a real eigenvalue
    full = analysis.eigenvalues
    assert len(frame) == int(np.sum(full.imag > 1e-9) + np.sum(np.abs(full.imag) <= 1e-9))
    assert _body_rows(analysis._repr_html_()) == len(analysis.modes)


def test_certificate_table(ne39_certificate_file):
    from toolkit.verifier.reading import read_certificate

    certificate = read_certificate(ne39_certificate_file)
    raw = json.loads(ne39_certificate_file.read_text(encoding="utf-8"))
    text = certificate._repr_html_()
    assert _body_rows(text) == len(raw["machines"])
    assert ("holds" if raw["holds"] else "does not hold") in text
    frame = certificate_frame(certificate)
    for m in raw["machines"]:
        # exact rationals in the file (strings "p/q" or decimals) as floats in the frame
        from fractions import Fraction

        assert frame.loc[m["bus"], "k1 (pu/rad)"] == float(Fraction(str(m["k1"])))
        assert frame.loc[m["bus"], "C (pu)"] == float(Fraction(str(m["bound"]["C"])))


@pytest.fixture(scope="module")
def d1_runs(ne39):
    _, op = ne39
    runs = {}
    for model, control in (("classical", "none"), ("classical", "adaptive"),
                           ("two-axis", "none")):
        loop = closed_loop(op, model=model, control=control)
        sim = Simulator(loop, op.case.scenario("d1"), t_end=2.0, dt=0.002)
        traj = sim.run()
        runs[model, control] = (sim, traj, electrical_powers(sim, traj))
    return runs


def test_electrical_power_is_the_reduced_networks(ne39, d1_runs):
    """Classical P_e against P_ei = sum_j E_i E_j (G_ij cos + B_ij sin) on each stage's network."""
    _, op = ne39
    nets = op.scenario_networks("d1")
    for control in ("none", "adaptive"):
        _, traj, pe = d1_runs["classical", control]
        assert np.allclose(pe[0], op.Pm0, atol=1e-9)
        for t, stage in ((0.3, "pre"), (0.55, "fault_on"), (0.6, "post"), (1.7, "post")):
            k = traj.at(t)
            expected = nets[stage].electrical_power(op.E, traj.delta[k])
            assert np.allclose(pe[k], expected, atol=1e-9), (control, t)


@pytest.mark.parametrize("model", ["classical", "two-axis"])
def test_electrical_power_closes_the_swing_equation(ne39, d1_runs, model):
    """Without control P_m is constant: M domega/dt = P_m - P_e - D omega between events."""
    case, op = ne39
    _, traj, pe = d1_runs[model, "none"]
    assert np.allclose(pe[0], op.Pm0, atol=1e-8)
    domega = np.gradient(traj.omega, traj.t, axis=0)
    residual = case.M * domega + case.D * traj.omega + pe - traj.pm
    away = (np.abs(traj.t - 0.5) > 0.005) & (np.abs(traj.t - 0.6) > 0.005)
    away &= (traj.t > 0.005) & (traj.t < traj.t[-1] - 0.005)
    scale = np.abs(pe).max()
    assert np.abs(residual[away]).max() < 1e-3 * scale
    assert np.abs(pe[traj.at(0.55)] - op.Pm0).max() > 0.5  # the fault is in it


def test_trajectory_frame(d1_runs):
    _, traj, pe = d1_runs["classical", "adaptive"]
    frame = traj.to_pandas(pe=pe)
    assert frame.index.name == "t" and np.array_equal(frame.index.to_numpy(), traj.t)
    assert frame.columns.names == ["quantity", "bus"]
    for k, bus in enumerate(traj.buses):
        assert np.array_equal(frame["delta", bus].to_numpy(), traj.delta[:, k])
        assert np.array_equal(frame["Pm", bus].to_numpy(), traj.pm[:, k])
        assert np.array_equal(frame["c_hat", bus].to_numpy(), traj.states[f"c_hat_{bus}"])
        assert np.array_equal(frame["Pe", bus].to_numpy(), pe[:, k])
    units = frame.attrs["units"]
    assert units["delta"] == "rad" and units["omega"] == "rad/s" and units["Pe"] == "pu"
    assert set(frame.columns.get_level_values("quantity")) <= set(units)
    assert frame.attrs["control"] == "adaptive"


def test_two_axis_frame_has_the_algebraic_variables(d1_runs):
    _, traj, _ = d1_runs["two-axis", "none"]
    frame = traj.to_pandas(algebraic=True)
    assert {"eqp", "edp", "id (algebraic)", "vr (algebraic)", "vr"} <= set(
        frame.columns.get_level_values("quantity"))
    assert np.array_equal(frame["id (algebraic)", 30].to_numpy(), traj.algebraic["id_30"])


def test_long_csv_keeps_the_short_columns_first(tmp_path, d1_runs):
    _, traj, pe = d1_runs["classical", "adaptive"]
    path = traj.to_csv(tmp_path / "run.csv", traj.export_columns(pe), units=True)
    units = json.loads(units_path(path).read_text(encoding="utf-8"))
    cols = read_csv(path)
    short = list(traj.columns())
    assert list(cols)[:len(short)] == short
    n = len(traj.buses)
    assert list(cols)[len(short):] == [f"{q}_{b}" for q in ("c_hat", "dp_hat", "Pe")
                                       for b in traj.buses]
    assert len(cols) == 1 + 6 * n
    assert np.array_equal(cols["Pe_35"], pe[:, traj.column(35)])
    assert np.array_equal(cols["dp_hat_36"], traj.states["dp_hat_36"])
    read = pd.read_csv(path, float_precision="round_trip")
    assert list(read.columns) == list(cols)
    assert np.array_equal(read["c_hat_30"].to_numpy(), traj.states["c_hat_30"])
    assert list(units["columns"]) == list(cols)
    for name in cols:
        quantity = name if name == "t" else name.rsplit("_", 1)[0]
        assert units["columns"][name] == UNITS[quantity]
    assert units["model"] == traj.model and units["control"] == traj.control


def test_long_csv_without_an_adaptive_controller(tmp_path, d1_runs):
    _, traj, pe = d1_runs["classical", "none"]
    cols = traj.export_columns(pe)
    assert not any(name.startswith(("c_hat", "dp_hat")) for name in cols)
    assert len(cols) == 1 + 4 * len(traj.buses)
    with pytest.raises(ValueError, match="shape"):
        traj.export_columns(pe[:, :3])


# --- the Python tutorial's outputs are what its code prints -------------------------------------
TUTORIAL = Path(__file__).resolve().parents[1] / "docs" / "tutorial.md"
_RUN_TUTORIAL = r"""
import contextlib, io, json, re, sys
from pathlib import Path
text = Path(sys.argv[1]).read_text(encoding="utf-8")
namespace, outputs = {}, []
for code in re.findall(r"```python\n(.*?)```", text, re.S):
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        exec(compile(code, "tutorial", "exec"), namespace)
    outputs.append(buffer.getvalue())
if len(sys.argv) > 2:  # also write the figures fig_<name> to docs/images/tutorial-<name>.png
    for name, value in namespace.items():
        if name.startswith("fig_"):
            value.savefig(Path(sys.argv[2]) / f"tutorial-{name[4:]}.png", dpi=90)
print(json.dumps(outputs))
"""
_BLOCK = re.compile(r"(```python\n.*?```\n\n```text\n)(.*?)(```)", re.S)


def _run_tutorial(images: Path | None = None) -> list[str]:
    import os
    import subprocess
    import sys

    env = {**os.environ, "MPLBACKEND": "Agg"}
    args = [sys.executable, "-c", _RUN_TUTORIAL, str(TUTORIAL)]
    if images is not None:
        args.append(str(images))
    run = subprocess.run(args, capture_output=True, text=True, timeout=900, env=env,
                         check=True, cwd=TUTORIAL.parent)
    return json.loads(run.stdout.strip().splitlines()[-1])


def _same(shown: str, printed: str) -> bool:
    """Equal text, numbers equal to within one unit of their last printed digit."""
    a, b = shown.split(), printed.split()
    if len(a) != len(b):
        return False
    for x, y in zip(a, b, strict=True):
        if x == y:
            continue
        try:
            fx, fy = float(x.rstrip(",;")), float(y.rstrip(",;"))
        except ValueError:
            return False
        digits = x.rstrip(",;").split("e")[0]
        unit = 10.0 ** -(len(digits.split(".")[1]) if "." in digits else 0)
        if "e" in x:
            unit *= 10.0 ** int(x.rstrip(",;").split("e")[1])
        if abs(fx - fy) > unit * 1.01 and not (abs(fx) < 1e-9 and abs(fy) < 1e-9):
            return False
    return True


def test_the_tutorial_shows_what_its_code_prints():
    shown = [m.group(2) for m in _BLOCK.finditer(TUTORIAL.read_text(encoding="utf-8"))]
    printed = _run_tutorial()
    assert len(shown) == len(printed) >= 6
    for k, (a, b) in enumerate(zip(shown, printed, strict=True)):
        assert _same(a, b), f"tutorial block {k} prints:\n{b}\n(the page shows:\n{a})"


if __name__ == "__main__":  # python tests/test_display.py: rewrite the tutorial's outputs
    outputs = iter(_run_tutorial(TUTORIAL.parent / "images"))
    page = _BLOCK.sub(lambda m: m.group(1) + next(outputs) + m.group(3),
                      TUTORIAL.read_text(encoding="utf-8"))
    TUTORIAL.write_text(page, encoding="utf-8")
