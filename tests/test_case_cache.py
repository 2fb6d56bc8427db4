"""The built-in case cache: a warm run gives bit for bit the numbers of the cold run."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from toolkit import cache as cache_module
from toolkit.cases import cache as case_cache
from toolkit.cases import load_case
from toolkit.cases.fingerprint import fingerprint
from toolkit.network import operating_point, powerflow

OP_ARRAYS = ("E", "delta0", "Pm0", "Qg", "terminal_voltage", "current", "machine_impedance",
             "load_admittance")
PF_ARRAYS = ("bus_number", "in_service", "voltage", "generation", "load", "bus_table",
             "branch_table")


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    """An empty cache folder for one test."""
    monkeypatch.setenv(cache_module.CACHE_ENV, str(tmp_path))
    return tmp_path


@pytest.fixture
def power_flows(monkeypatch):
    """Count the power flows pandapower runs."""
    calls: list[str] = []
    solve = powerflow.solve_power_flow

    def counted(case, *args, **kwargs):
        calls.append(case.name)
        return solve(case, *args, **kwargs)

    monkeypatch.setattr(powerflow, "solve_power_flow", counted)
    return calls


def _same(a, b) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


def assert_identical(cold, warm) -> None:
    for name in OP_ARRAYS:
        assert _same(getattr(cold, name), getattr(warm, name)), name
    for name in PF_ARRAYS:
        assert _same(getattr(cold.power_flow, name), getattr(warm.power_flow, name)), name
    assert cold.power_flow.branch_names == warm.power_flow.branch_names
    assert cold.power_flow.base_mva == warm.power_flow.base_mva
    assert cold.power_flow.iterations == warm.power_flow.iterations
    assert _same(cold.reduced.Y, warm.reduced.Y)
    assert cold.reduced.buses == warm.reduced.buses
    assert cold.reduced.state == warm.reduced.state


def test_ne39_cold_and_warm_are_bitwise_identical(cache_dir, power_flows):
    cold_case = load_case("ne39")
    cold = operating_point(cold_case)
    assert power_flows == ["ne39"]
    assert (cache_dir / "cases" / "ne39.json").is_file()
    warm_case = load_case("ne39")
    warm = operating_point(warm_case)
    assert power_flows == ["ne39"]  # no second power flow
    assert not warm_case.lazy_net.built  # nor even the pandapower net
    assert_identical(cold, warm)
    for name in cold_case.scenarios:  # other states are reduced from the same power flow
        for key, network in cold.scenario_networks(name).items():
            assert _same(network.Y, warm.scenario_networks(name)[key].Y), (name, key)
    assert fingerprint(warm_case) == fingerprint(cold_case)
    assert fingerprint(warm_case) == fingerprint(dataclasses.replace(cold_case,
                                                                     net=cold_case.net))
    assert not warm_case.lazy_net.built
    assert warm_case.base_mva == cold_case.base_mva


def test_a_warm_process_imports_no_pandapower_and_agrees(cache_dir):
    cold = operating_point(load_case("ne39"))
    fingerprint(load_case("ne39"))
    code = (
        "import json, sys\n"
        "from toolkit.cache import encode_array\n"
        "from toolkit.cases import load_case\n"
        "from toolkit.cases.fingerprint import fingerprint\n"
        "from toolkit.network import operating_point\n"
        "case = load_case('ne39', damping=2.0)\n"
        "op = operating_point(case)\n"
        "heavy = sorted({m.split('.')[0] for m in sys.modules} & {'pandapower', 'pandas',\n"
        "               'scipy', 'sympy', 'cvxpy', 'casadi', 'matplotlib'})\n"
        "print(json.dumps({'heavy': heavy, 'fingerprint': fingerprint(case),\n"
        "                  'Y': encode_array(op.reduced.Y), 'E': encode_array(op.E)}))\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)
    out = json.loads(run.stdout)
    assert out["heavy"] == []
    assert out["fingerprint"] == fingerprint(load_case("ne39", damping=2.0))
    assert _same(cache_module.decode_array(out["Y"]), cold.reduced.Y)
    assert _same(cache_module.decode_array(out["E"]), cold.E)


def test_damping_keeps_the_cache(cache_dir, power_flows):
    operating_point(load_case("smib"))
    case = load_case("smib", damping=3.0)
    operating_point(case)
    assert power_flows == ["smib"]
    assert not case.lazy_net.built


def test_a_net_handed_out_is_computed_afresh_and_not_cached(cache_dir, power_flows):
    operating_point(load_case("wscc9"))
    case = load_case("wscc9")
    net = case.net  # the net may now be changed in place
    net.load["p_mw"] *= 1.5
    changed = operating_point(case)
    assert power_flows == ["wscc9", "wscc9"]
    assert fingerprint(case) != fingerprint(load_case("wscc9"))
    fresh = operating_point(load_case("wscc9"))  # the cache still holds the built-in data
    assert power_flows == ["wscc9", "wscc9"]
    assert not _same(changed.Pm0, fresh.Pm0)


def test_replacing_the_net_or_machines_bypasses_the_cache(cache_dir, power_flows):
    case = load_case("smib")
    operating_point(case)
    other = dataclasses.replace(case, machines=case.machines)
    assert other.lazy_net is None
    operating_point(other)
    assert power_flows == ["smib", "smib"]


def test_a_new_key_invalidates(cache_dir, power_flows, monkeypatch):
    operating_point(load_case("smib"))
    key = case_cache.cache_key()
    monkeypatch.setattr(case_cache, "cache_key", lambda: {**key, "sources": "sha256:edited"})
    operating_point(load_case("smib"))
    assert power_flows == ["smib", "smib"]
    entry = json.loads((cache_dir / "cases" / "smib.json").read_text(encoding="utf-8"))
    assert entry["key"]["sources"] == "sha256:edited"


def test_the_key_covers_the_data_files_and_the_network_code():
    sources = case_cache.case_sources()
    assert (sources["toolkit/cases"] / "data" / "ne39_machines.csv").is_file()
    assert (sources["toolkit/network"] / "powerflow.py").is_file()
    assert sources["toolkit/units.py"].is_file()


@pytest.mark.parametrize("content", [b"{broken", b"\x00\x01", b"[1, 2]"])
def test_a_corrupt_entry_is_ignored_and_rewritten(cache_dir, power_flows, content):
    cold = operating_point(load_case("smib"))
    path = cache_dir / "cases" / "smib.json"
    path.write_bytes(content)
    again = operating_point(load_case("smib"))
    assert_identical(cold, again)
    assert json.loads(path.read_text(encoding="utf-8"))["key"] == case_cache.cache_key()
    assert power_flows == ["smib", "smib"]


def test_a_damaged_section_is_recomputed(cache_dir, power_flows):
    cold = operating_point(load_case("smib"))
    path = cache_dir / "cases" / "smib.json"
    entry = json.loads(path.read_text(encoding="utf-8"))
    for name, section in entry["value"].items():
        if name.startswith("operating point"):
            section["reduced_Y"]["data"] = "not base64!"
        else:
            section["bus_numbers"] = "nonsense"
    path.write_text(json.dumps(entry), encoding="utf-8")
    case = load_case("smib")
    assert_identical(cold, operating_point(case))
    assert power_flows == ["smib", "smib"]
