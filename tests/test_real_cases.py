"""Cases nobody here wrote: a subset of ``benchmarks/real_cases.py`` that runs fast.

NPCC (several units on one bus) against ANDES EIG, pjm5bus (a bus numbered 0), a pandapower
json net, typical machine defaults and the machine template, an inverter-based unit as a load
or left out, and the one-sentence errors (baseKV = 0, library errors naming no CLI flag).
"""

from __future__ import annotations

import csv
import io
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pandapower as pp
import pandapower.networks as pn
import pytest
from benchmark_modules import load_benchmark

from toolkit.errors import InputError
from toolkit.importers import resolve_case
from toolkit.importers.generic_machines import generic_case
from toolkit.network import operating_point

ROOT = Path(__file__).resolve().parent.parent


def grac(*args: str) -> subprocess.CompletedProcess:
    """Run the real entry point in a subprocess, as a user would."""
    return subprocess.run([sys.executable, "-c", "from toolkit.cli.main import run; run()", *args],
                          capture_output=True, text=True, timeout=300)


def _one_sentence(text: str) -> bool:
    line = text.strip()
    return line.startswith("error: ") and "\n" not in line and "Traceback" not in line


@pytest.fixture(scope="module")
def case9_json(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("nets") / "nine.json"
    pp.to_json(pn.case9(), str(path))
    return path


def test_pandapower_json_goes_to_the_pandapower_reader(case9_json):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        case = resolve_case(str(case9_json), machine_defaults="typical")
        reference = generic_case(pn.case9(), "case9", warn=False)
    ours, theirs = operating_point(case), operating_point(reference)
    np.testing.assert_allclose(ours.E, theirs.E, atol=1e-10)
    np.testing.assert_allclose(ours.delta0, theirs.delta0, atol=1e-10)
    with pytest.raises(InputError, match="needs machine data"):
        resolve_case(str(case9_json))


def test_machine_defaults_warn_listing_every_defaulted_unit(case9_json):
    net = pn.case9()
    expected = sorted({int(b) + 1 for b in net.gen.bus} | {int(b) + 1 for b in net.ext_grid.bus})
    with pytest.warns(UserWarning, match="generic classical data") as caught:
        case = resolve_case(str(case9_json), machine_defaults="typical")
    listed = re.search(r"buses ([\d, ]+)$", str(caught[0].message)).group(1)
    assert [int(b) for b in listed.split(",")] == expected == list(case.buses)
    assert any("generic classical data" in note for note in case.notes)


def test_machines_template_round_trip(case9_json, tmp_path):
    result = grac("machines-template", str(case9_json))
    assert result.returncode == 0, result.stderr
    rows = list(csv.DictReader(io.StringIO(result.stdout)))
    assert [r["source"] for r in rows] == ["typical"] * 3
    template = tmp_path / "machines.csv"
    template.write_text(result.stdout)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from_template = operating_point(resolve_case(str(case9_json), machines=template))
        defaulted = operating_point(resolve_case(str(case9_json), machine_defaults="typical"))
    np.testing.assert_allclose(from_template.E, defaulted.E, rtol=1e-9)
    np.testing.assert_allclose(from_template.case.H_system, defaulted.case.H_system, rtol=1e-9)
    np.testing.assert_allclose(from_template.case.D, defaulted.case.D, rtol=1e-9)
    assert all(d > 0 for d in defaulted.case.D)


def test_base_kv_zero_is_one_sentence_exit_2(tmp_path):
    from test_importers import CASE9_M

    text = CASE9_M.replace("\t1\t1.04\t0\t345\t", "\t1\t1.04\t0\t0\t", 1)
    path = tmp_path / "kv0.m"
    path.write_text(text)
    result = grac("network", str(path), "--machine-defaults", "typical")
    assert result.returncode == 2 and _one_sentence(result.stderr), result.stderr
    assert "BASE_KV = 0" in result.stderr


def test_library_errors_name_no_cli_flag(case9_json):
    from toolkit.cases import load_case

    messages = []
    for call in (lambda: load_case("wscc9").with_damping(0.0).M_over_D(),
                 lambda: resolve_case(str(case9_json)),
                 lambda: resolve_case(str(case9_json), machine_defaults="guess"),
                 lambda: resolve_case(str(ROOT / "nope.m"))):
        with pytest.raises(InputError) as caught:
            call()
        messages.append(str(caught.value))
    assert all("--" not in m for m in messages), messages


def test_matpower_generator_left_out_of_the_machine_data_becomes_a_load(tmp_path):
    from test_importers import CASE9_M, WSCC9_MACHINES

    from toolkit.importers import from_matpower

    path = tmp_path / "case9.m"
    path.write_text(CASE9_M)
    rows = WSCC9_MACHINES.read_text().splitlines()
    partial = tmp_path / "two.csv"
    partial.write_text("\n".join(rows[:3]) + "\n")  # machines 1 and 2 only: bus 3 has none
    with pytest.raises(InputError, match="generator at bus 3 has no synchronous-machine data"):
        from_matpower(path, partial)
    full = operating_point(from_matpower(path, str(WSCC9_MACHINES)))
    as_load = operating_point(from_matpower(path, partial, ibr_as="load"))
    # the same power flow: the unit's output is now a fixed injection at its bus
    np.testing.assert_allclose(as_load.power_flow.voltage, full.power_flow.voltage, atol=1e-8)
    np.testing.assert_allclose(as_load.E, full.E[:2], atol=1e-8)
    assert as_load.case.buses == (1, 2) and "bus 3" in as_load.case.notes[0]


andes = pytest.importorskip("andes", reason="the andes extra is not installed")


@pytest.mark.andes
def test_npcc_several_units_per_bus_against_andes_eig():
    andes_eigenvalue_difference = load_benchmark("real_cases").andes_eigenvalue_difference

    op = operating_point(resolve_case("andes:npcc/npcc.xlsx"))
    labels = op.case.labels
    assert "23#2" in labels and "54#2" in labels and len(set(labels)) == len(labels)
    # the two units of bus 23 keep their own dispatch (ANDES's PV p0 of 2.7665 and 2.2635 pu)
    k1, k2 = labels.index("23"), labels.index("23#2")
    output = op.terminal_voltage * np.conj(op.current)
    np.testing.assert_allclose(output[[k1, k2]].real, [2.7665, 2.2635], atol=1e-9)
    assert andes_eigenvalue_difference(op) < 1e-5


@pytest.mark.andes
def test_pjm5bus_with_a_bus_numbered_zero_runs_end_to_end():
    result = grac("network", "andes:5bus/pjm5bus.xlsx", "--json")
    assert result.returncode == 0, result.stderr
    import json

    assert 0 in [m["bus"] for m in json.loads(result.stdout)["machines"]]


@pytest.mark.andes
def test_inverter_based_unit_as_load_or_skipped():
    with pytest.raises(InputError, match="PVD1 unit at bus 4 has no synchronous-machine data"):
        resolve_case("andes:ieee14/ieee14_pvd1.xlsx")
    as_load = resolve_case("andes:ieee14/ieee14_pvd1.xlsx", ibr_as="load")
    skipped = resolve_case("andes:ieee14/ieee14_pvd1.xlsx", ibr_as="skip")
    assert "ibr_as='load'" in as_load.notes[0] and "PVD1 at bus 4" in as_load.notes[0]
    # independent: ANDES's own power flow of the file, with the PVD1's PV generator in place
    system = andes.load(andes.get_case("ieee14/ieee14_pvd1.xlsx"), setup=True, no_output=True,
                        default_config=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        system.PFlow.run()
    op = operating_point(as_load)
    pf = op.power_flow
    for idx, v, a in zip(system.Bus.idx.v, system.Bus.v.v, system.Bus.a.v, strict=True):
        ours = pf.voltage[pf.index_of(int(idx))]
        assert abs(ours - v * np.exp(1j * a)) < 1e-6
    # left out: its active power comes from the slack instead
    pvd1_gen = system.PVD1.gen.v[0]
    p_pvd1 = float(system.PV.p.v[system.PV.idx.v.index(pvd1_gen)])
    slack_load = operating_point(as_load).power_flow.generation.real.sum()
    slack_skip = operating_point(skipped).power_flow.generation.real.sum()
    assert slack_skip - slack_load == pytest.approx(p_pvd1, abs=0.02)
    assert len(skipped.machines) == len(as_load.machines)


@pytest.mark.andes
def test_cli_states_the_ibr_choice():
    import json

    result = grac("network", "andes:ieee14/ieee14_pvd1.xlsx", "--ibr-as", "skip", "--json")
    assert result.returncode == 0, result.stderr
    notes = json.loads(result.stdout)["notes"]
    assert len(notes) == 1 and "ibr_as='skip'" in notes[0] and "PVD1 at bus 4" in notes[0]
