"""The ``grac cases`` and ``grac network`` commands: JSON contract, exit codes, error sentences."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from reference_network import independent_reduction

from toolkit.cases import load_case


def grac(*args: str) -> subprocess.CompletedProcess:
    """Run the real entry point in a subprocess, as a user would."""
    return subprocess.run(
        [sys.executable, "-c", "from toolkit.cli.main import run; run()", *args],
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_network_json_contract_and_independent_reduction():
    result = grac("network", "ne39", "--json")
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["case"] == "ne39" and data["base_mva"] == 100.0 and data["f_hz"] == 60.0
    assert [m["bus"] for m in data["machines"]] == list(range(30, 40))
    for machine in data["machines"]:
        assert {"bus", "H_s", "M", "D", "E", "delta0", "Pm0"} <= set(machine)
        assert machine["M"] == pytest.approx(2 * machine["H_s"] / (2 * math.pi * 60))
    assert data["machines"][9]["H_s"] == pytest.approx(500.0)
    case = load_case("ne39")
    Y_ref, E_ref, Pm_ref = independent_reduction(case)
    np.testing.assert_allclose(data["G"], Y_ref.real, atol=1e-7)
    np.testing.assert_allclose(data["B"], Y_ref.imag, atol=1e-7)
    np.testing.assert_allclose([m["E"] for m in data["machines"]], np.abs(E_ref), atol=1e-8)
    np.testing.assert_allclose([m["delta0"] for m in data["machines"]], np.angle(E_ref), atol=1e-8)
    np.testing.assert_allclose([m["Pm0"] for m in data["machines"]], Pm_ref, atol=1e-8)
    np.testing.assert_allclose(
        [m["D"] for m in data["machines"]], case.D, rtol=1e-12
    )


def test_network_damping_option_and_table():
    result = grac("network", "smib", "--damping", "4")
    assert result.returncode == 0, result.stderr
    assert "operating point" in result.stdout and "|Y_ij|" in result.stdout
    data = json.loads(grac("network", "smib", "--damping", "4", "--json").stdout)
    assert data["machines"][0]["D"] == pytest.approx(4 / (2 * math.pi * 60))
    assert data["machines"][1]["H_s"] is None and data["machines"][1]["infinite_bus"] is True


def test_cases_lists_cases_and_scenarios():
    data = json.loads(grac("cases", "--json").stdout)
    names = {c["name"]: c for c in data["cases"]}
    assert set(names) == {"ne39", "wscc9", "smib"}
    assert [s["name"] for s in names["ne39"]["scenarios"]] == ["d1", "d2"]


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("network", "nowhere"), "unknown case 'nowhere'"),
        (("network", "ne39", "--damping", "-2"), "damping must be a finite number >= 0"),
        (("network", "case.m"), "needs machine data"),
    ],
)
def test_bad_input_exits_2_with_one_sentence(args, fragment):
    result = grac(*args)
    assert result.returncode == 2
    assert fragment in result.stderr
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_usage_errors_exit_2_without_traceback():
    result = grac("network")
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
