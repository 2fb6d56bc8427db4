"""Islanding, non-convergence and unknown branches: one clear sentence each."""

from __future__ import annotations

import copy
import dataclasses

import pytest

from toolkit.cases import Fault, NetworkState, TripBranch, load_case
from toolkit.errors import InputError
from toolkit.network import operating_point


def test_a_trip_that_islands_names_the_islands(ne39_op):
    state = NetworkState(trips=(TripBranch(1, 2, 0.0), TripBranch(1, 39, 0.0)))
    with pytest.raises(InputError) as error:
        ne39_op.reduce(state)
    message = str(error.value)
    assert "tripping 1-2, 1-39 splits the network into 2 islands" in message
    assert "{1}" in message


def test_islanding_a_machine(ne39_op):
    with pytest.raises(InputError, match=r"2 islands: \{30\} and"):
        ne39_op.reduce(NetworkState(trips=(TripBranch(2, 30, 0.0),)))


def test_unknown_branch_and_circuit(ne39_op, smib_op):
    with pytest.raises(InputError, match="no in-service branch between buses 1 and 5"):
        ne39_op.reduce(NetworkState(trips=(TripBranch(1, 5, 0.0),)))
    with pytest.raises(InputError, match="has 2 circuit"):
        smib_op.reduce(NetworkState(trips=(TripBranch(1, 2, 0.0, circuit=3),)))
    with pytest.raises(InputError, match="no bus 99"):
        ne39_op.reduce(NetworkState(faults=(Fault(bus=99, at=0.0),)))


def test_tripping_both_smib_lines_islands(smib_op):
    with pytest.raises(InputError, match="islands"):
        smib_op.reduce(NetworkState(trips=(TripBranch(1, 2, 0.0),)))


def test_infinite_bus_cannot_be_faulted(smib_op):
    with pytest.raises(InputError, match="infinite bus"):
        smib_op.reduce(NetworkState(faults=(Fault(bus=2, at=0.0),)))


def test_power_flow_that_does_not_converge():
    case = load_case("ne39")
    net = copy.deepcopy(case.net)
    net.load["p_mw"] *= 8
    net.load["q_mvar"] *= 8
    with pytest.raises(InputError, match="did not converge"):
        operating_point(dataclasses.replace(case, net=net))


def test_short_row_and_missing_reference_bus(tmp_path):
    from importlib.resources import files

    from toolkit.cases.records import MachineRecord, read_records
    from toolkit.importers import from_matpower

    lines = (files("toolkit.cases") / "data" / "wscc9_machines.csv").read_text().splitlines()
    short = tmp_path / "short.csv"
    short.write_text("\n".join([lines[0], lines[1], "2,2,100.0"]) + "\n")
    with pytest.raises(InputError, match="short.csv row 2: fewer cells than header columns"):
        read_records(short, MachineRecord)
    from test_importers import CASE9_M

    no_slack = tmp_path / "noref.m"
    no_slack.write_text(CASE9_M.replace("\t1\t3\t0\t0", "\t1\t2\t0\t0", 1))
    case = from_matpower(no_slack, str(files("toolkit.cases") / "data" / "wscc9_machines.csv"))
    with pytest.raises(InputError, match="power flow of case 'noref' cannot run"):
        operating_point(case)


def test_fault_impedance_must_be_physical():
    with pytest.raises(InputError, match="resistance >= 0"):
        Fault(bus=3, at=0.0, impedance=-1 + 0j)
