"""``grac bounds`` and ``grac gains``: JSON contract, exit codes, errors; generated docs current."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def grac(*args: str) -> subprocess.CompletedProcess:
    """Run the real entry point in a subprocess, as a user would."""
    return subprocess.run(
        [sys.executable, "-c", "from toolkit.cli.main import run; run()", *args],
        capture_output=True, text=True, timeout=180,
    )


def test_bounds_json_contract_with_theta():
    result = grac("bounds", "ne39", "--theta", "30", "--json")
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    machines = data["machines"]
    assert [m["bus"] for m in machines] == list(range(30, 40))
    for m in machines:
        assert {"bus", "C_paper", "C_exact", "C_region", "C_region_lower", "verified"} <= set(m)
        assert m["verified"] is True
        assert m["C_region_lower"] <= m["C_region"] < m["C_exact"] < m["C_paper"]
        assert m["gap"] == pytest.approx(m["C_region"] - m["C_region_lower"])


def test_bounds_json_without_theta_and_with_infinite_bus():
    result = grac("bounds", "smib", "--emf-band", "0.1", "--json")
    assert result.returncode == 0, result.stderr
    (m,) = json.loads(result.stdout)["machines"]  # the infinite bus has no controller
    assert m["bus"] == 1 and m["C_region"] is None and m["C_region_lower"] is None
    assert m["verified"] is True


def test_bounds_table_and_scenario():
    result = grac("bounds", "wscc9", "--scenario", "f8", "--theta", "45")
    assert result.returncode == 0, result.stderr
    assert "post-fault" in result.stdout and "C_exact" in result.stdout


def test_gains_json_and_plot(tmp_path):
    png = tmp_path / "regions.png"
    result = grac("gains", "wscc9", "--d-range", "-0.5", "0.5", "--json", "--plot", str(png))
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert [m["bus"] for m in data["machines"]] == [1, 2, 3]
    for m in data["machines"]:
        assert m["verified"] and 0 < m["alpha"] < m["alpha_cap"]
        assert m["d_lo_pu"] == -0.5 and m["d_lo"] < 0
        assert m["region"]["paper"]["k2_min"] == pytest.approx(abs(m["d_lo"]))
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(
    "args,fragment",
    [
        (("bounds", "ne39", "--theta", "0"), "--theta"),
        (("bounds", "ne39", "--theta", "180"), "--theta"),
        (("bounds", "ne39", "--emf-band", "-0.1"), "--emf-band"),
        (("bounds", "ne39", "--emf-band", "1"), "--emf-band"),
        (("gains", "ne39", "--d-range", "0.5", "-0.5"), "inverted"),
        (("gains", "ne39", "--d-range", "-0.1", "0.1", "--damping", "0"), "D > 0"),
        (("gains", "ne39", "--d-range", "-0.1", "0.1", "--k-max", "-1"), "--k-max"),
    ],
)
def test_bad_input_is_one_line_exit_2(args, fragment, monkeypatch, capsys):
    from toolkit.cli.main import run

    monkeypatch.setattr(sys, "argv", ["grac", *args])
    with pytest.raises(SystemExit) as exit_:
        run()
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0] and "Traceback" not in err


def test_bad_input_through_the_real_entry_point():
    result = grac("bounds", "ne39", "--theta", "-10")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines() == [
        "error: --theta must satisfy 0 < Theta < 180 degrees (got -10.0)."]


def test_generated_tables_are_current():
    from toolkit.bounds.report import generated_pages

    for name, text in generated_pages().items():
        path = ROOT / "docs" / "generated" / name
        assert path.read_text(encoding="utf-8") == text, (
            f"{path} is stale: run `python -m toolkit.bounds.report`")
