"""Cases: loading by name, damping, base conversions, scenarios and bad machine data."""

from __future__ import annotations

import copy
import dataclasses
import math
from importlib.resources import files

import numpy as np
import pytest

from toolkit.cases import Fault, Scenario, load_case
from toolkit.cases.records import MachineRecord, read_records
from toolkit.errors import InputError
from toolkit.network import operating_point


def test_ne39_machines_sit_at_buses_30_to_39_and_convert_to_the_system_base():
    case = load_case("ne39")
    assert case.buses == tuple(range(30, 40))
    omega = 2 * math.pi * 60
    # machine 10: H = 50 s on 1000 MVA -> 500 s on 100 MVA, x'd 0.06 -> 0.006 pu
    assert case.H_system[9] == pytest.approx(500.0)
    assert case.M[9] == pytest.approx(2 * 500.0 / omega)
    op = operating_point(case)
    assert op.machine_impedance[9] == pytest.approx(complex(0.0001, 0.006))
    # D = 1 pu on 1000 MVA -> 10 pu on 100 MVA -> 10 / omega pu s/rad
    assert case.D[0] == pytest.approx(10 / omega)
    np.testing.assert_allclose(case.M_over_D(), [2 * m.H_s / 1.0 for m in case.machines])


def test_damping_option_sets_every_machine_on_its_own_base():
    case = load_case("ne39", damping=2.5)
    assert case.damping_pu == (2.5,) * 10
    assert "2.5" in case.damping_note
    assert load_case("ne39", damping=0.0).D.max() == 0.0
    with pytest.raises(InputError, match="D > 0"):
        load_case("ne39", damping=0.0).M_over_D()
    with pytest.raises(InputError, match=">= 0"):
        load_case("ne39", damping=-1.0)


def test_every_case_states_its_damping():
    for name in ("ne39", "wscc9", "smib"):
        case = load_case(name)
        assert len(case.damping_note) > 40
        pairs = zip(case.damping_pu, case.machines, strict=True)
        assert all(d > 0 for d, m in pairs if not m.infinite_bus)


def test_paper_scenarios_as_data():
    case = load_case("ne39")
    d1 = case.scenario("d1")
    assert d1.fault_on.faults == (Fault(bus=2, at=0.5),)
    assert d1.state_at(0.4).description == "intact"
    assert [t.label for t in d1.post_fault.trips] == ["1-2"]
    assert d1.post_fault.faults == ()
    assert d1.breakpoints == (0.5, 0.6)
    d2 = case.scenario("d2")
    assert d2.fault_on.faults[0].bus == 26
    assert d2.breakpoints[1] == pytest.approx(0.5 + 6 / 60)
    assert [t.label for t in d2.post_fault.trips] == ["25-26"]
    assert all(f.impedance == 0 for f in d1.fault_on.faults + d2.fault_on.faults)


def test_unknown_case_and_scenario_names():
    with pytest.raises(InputError, match="unknown case 'ieee9000'"):
        load_case("ieee9000")
    with pytest.raises(InputError, match="no scenario 'd3'.*d1, d2"):
        load_case("ne39").scenario("d3")


def test_inconsistent_scenarios_are_rejected():
    from toolkit.cases import ClearFault

    with pytest.raises(InputError, match="not applied"):
        Scenario("bad", "", (ClearFault(bus=3, at=1.0),))
    with pytest.raises(InputError, match=">= 0 s"):
        Scenario("bad", "", (Fault(bus=3, at=-1.0),))


def test_generator_bus_without_machine_data():
    case = load_case("ne39")
    with pytest.raises(InputError, match="generator at bus 39 has no machine data"):
        dataclasses.replace(case, machines=case.machines[:9], damping_pu=case.damping_pu[:9])


def test_machine_at_a_bus_without_generator():
    case = load_case("ne39")
    net = copy.deepcopy(case.net)
    net.gen.loc[net.gen["bus"] == 29, "in_service"] = False
    with pytest.raises(InputError, match="machine 1 at bus 30 has no in-service generator"):
        dataclasses.replace(case, net=net)


@pytest.mark.parametrize(
    ("column", "value", "message"),
    [
        ("H_s", "-4.2", "row 2: H_s: Input should be greater than 0"),
        ("H_s", "0", "row 2: H_s: Input should be greater than 0"),
        ("xdp_pu", "0", "row 2: xdp_pu must be > 0"),
        ("xdp_pu", "-0.1", "row 2: xdp_pu: Input should be greater than or equal to 0"),
        ("mva_base", "0", "row 2: mva_base: Input should be greater than 0"),
        ("H_s", "abc", "row 2: H_s: Input should be a valid number"),
        ("H_s", "inf", "row 2: H_s must be finite"),
    ],
)
def test_bad_machine_rows_name_the_file_and_the_row(tmp_path, column, value, message):
    lines = (files("toolkit.cases") / "data" / "ne39_machines.csv").read_text().splitlines()
    header = lines[0].split(",")
    cells = lines[2].split(",")
    cells[header.index(column)] = value
    lines[2] = ",".join(cells)
    path = tmp_path / "machines.csv"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as error:
        read_records(path, MachineRecord)
    assert str(path) in str(error.value)
    assert message in str(error.value)


def test_malformed_files(tmp_path):
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    with pytest.raises(InputError, match="empty"):
        read_records(empty, MachineRecord)
    missing = tmp_path / "missing.csv"
    missing.write_text("machine,bus,mva_base,H_s\n1,30,1000,4.2\n")
    with pytest.raises(InputError, match=r"missing.csv row 1: xdp_pu: Field required"):
        read_records(missing, MachineRecord)
    extra = tmp_path / "extra.csv"
    extra.write_text("machine,bus,mva_base,H_s,xdp_pu\n1,30,1000,4.2,0.3,7\n")
    with pytest.raises(InputError, match="row 1: more cells than header"):
        read_records(extra, MachineRecord)
    unknown = tmp_path / "unknown.csv"
    unknown.write_text("machine,bus,mva_base,H_s,xdp_pu,colour\n1,30,1000,4.2,0.3,red\n")
    with pytest.raises(InputError, match="colour: Extra inputs are not permitted"):
        read_records(unknown, MachineRecord)
    with pytest.raises(InputError, match="cannot read"):
        read_records(tmp_path / "nope.csv", MachineRecord)


def test_exciter_data_is_plausible():
    case = load_case("ne39")
    assert [e.machine for e in case.exciters] == list(range(1, 10))
    assert case.exciter(10) is None
    for exciter in case.exciters:
        assert exciter.VRmin_pu < 0 < exciter.VRmax_pu
        assert 0 < exciter.TA_s < 0.1 and exciter.KA_pu >= 5
