"""Single-branch outages: enumeration, islanding by bridges, and the rank-2 reduced networks."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from pandapower.pypower.idx_brch import BR_STATUS, SHIFT

from toolkit.cases import Fault, NetworkState, TripBranch
from toolkit.errors import InputError
from toolkit.network import outages as outages_module
from toolkit.network.outages import BranchOutage, OutageReduction, branch_outages
from toolkit.network.reduction import check_connected, kron_reduce, tripped_rows

RELATIVE = 1e-10


def _full(op, state: NetworkState) -> np.ndarray:
    """The reduction the bounds use, for a state: kron_reduce with the operating point's data."""
    return kron_reduce(op.power_flow, op.machine_bus_index, op.machine_impedance,
                       op.load_admittance, state, op.case.buses).Y


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _check_every_outage(op, base: NetworkState | None = None) -> OutageReduction:
    fast = OutageReduction(op, base)
    base = base or NetworkState()
    connected = [o for o in fast.outages if not o.islands]
    assert connected
    batched = list(fast.reduced_many(connected))
    for outage, Y_batched in zip(connected, batched, strict=True):
        state = NetworkState(faults=base.faults, trips=(*base.trips, outage.trip))
        full = _full(op, state)
        Y = fast.reduced(outage)
        assert _relative(Y, full) < RELATIVE, outage.label
        np.testing.assert_allclose(Y_batched, Y, rtol=0, atol=1e-13 * np.max(np.abs(Y)))
    return fast


def _with_table(op, table: np.ndarray, **changes):  # noqa: ANN202 - OperatingPoint
    names = op.power_flow.branch_names
    names = names + ("extra",) * (table.shape[0] - len(names))
    return replace(op, power_flow=replace(op.power_flow, branch_table=table, branch_names=names,
                                          **changes))


def test_ne39_every_outage_matches_the_full_reduction(ne39_op):
    fast = _check_every_outage(ne39_op)
    assert fast.symmetric and fast.fallbacks == 0
    np.testing.assert_allclose(fast.Y, ne39_op.reduced.Y, rtol=0,
                               atol=1e-12 * np.max(np.abs(fast.Y)))


def test_numbering_round_trips_through_tripped_rows(ne39_op, smib_op):
    for op in (ne39_op, smib_op):
        outages = branch_outages(op.power_flow, op.case.buses)
        in_service = np.flatnonzero(op.power_flow.branch_table[:, BR_STATUS].real > 0)
        assert [o.row for o in outages] == list(in_service)
        for outage in outages:
            assert "#" in outage.label and outage.label == outage.trip.label
            assert outage.trip.at == 0.0
            assert tripped_rows(op.power_flow, (outage.trip,)) == [outage.row]
            f, t = op.power_flow.branch_names[outage.row].split("-")
            assert (outage.trip.from_bus, outage.trip.to_bus) == (int(f), int(t))


def test_islanding_outages_of_ne39_are_the_brute_force_ones(ne39_op):
    pf = ne39_op.power_flow
    outages = branch_outages(pf, ne39_op.case.buses)
    plain = branch_outages(pf)
    brute = {}
    for outage in outages:
        status = pf.branch_table[:, BR_STATUS].real.copy()
        status[outage.row] = 0
        try:
            check_connected(pf, status, f"tripping {outage.label}")
        except InputError as error:
            brute[outage.row] = str(error)
    assert {o.row for o in outages if o.islands} == set(brute)
    # the generator step-up transformers and the radial 19-20-33-34 pocket
    islanding = {o.label for o in outages if o.islands}
    assert {"2-30#1", "6-31#1", "10-32#1", "19-33#1", "20-34#1", "22-35#1", "23-36#1",
            "25-37#1", "29-38#1", "16-19#1", "19-20#1"} == islanding
    for outage, bare in zip(outages, plain, strict=True):
        if not outage.islands:
            assert outage.island_reason is None and bare.island_reason is None
            continue
        message = brute[outage.row]
        assert bare.island_reason == message  # without machines: exactly check_connected's
        assert outage.island_reason.startswith(message + ", and cuts off the machine(s) at bus")
        assert ". " not in outage.island_reason and not outage.island_reason.endswith(".")
    by_label = {o.label: o for o in outages}
    assert by_label["2-30#1"].island_reason.startswith(
        "tripping 2-30#1 splits the network into 2 islands: {30} and {1, 2,")
    assert by_label["2-30#1"].island_reason.endswith("cuts off the machine(s) at bus(es) 30")
    assert by_label["16-19#1"].island_reason.endswith("at bus(es) 33, 34")


def test_islanding_outage_raises_as_the_full_reduction_does(ne39_op):
    fast = OutageReduction(ne39_op)
    outage = next(o for o in fast.outages if o.label == "25-37#1")
    with pytest.raises(InputError) as full:
        _full(ne39_op, NetworkState(trips=(outage.trip,)))
    with pytest.raises(InputError, match="cuts off the machine") as quick:
        fast.reduced(outage)
    assert str(quick.value).startswith(str(full.value))
    fine = fast.outages[0]
    with pytest.raises(InputError):  # checked before anything is yielded
        fast.reduced_many([fine, outage])


def test_parallel_circuits_with_an_infinite_bus(smib_op):
    outages = branch_outages(smib_op.power_flow, smib_op.case.buses)
    assert [o.label for o in outages] == ["1-2#1", "1-2#2"]
    assert not any(o.islands for o in outages)
    # bus 2 is an infinite bus, a kept node of the reduction: an endpoint that is not eliminated
    fast = _check_every_outage(smib_op)
    assert fast.fallbacks == 0


def test_a_duplicated_step_up_transformer_is_no_bridge(ne39_op):
    pf = ne39_op.power_flow
    row = pf.branch_names.index("2-30")
    table = np.vstack([pf.branch_table, pf.branch_table[row]])
    op = _with_table(ne39_op, table)
    outages = branch_outages(op.power_flow, op.case.buses)
    pair = [o for o in outages if o.trip.from_bus == 2 and o.trip.to_bus == 30]
    assert [o.label for o in pair] == ["2-30#1", "2-30#2"]
    assert [o.row for o in pair] == [row, table.shape[0] - 1]
    assert not any(o.islands for o in pair)
    for outage in pair:
        assert tripped_rows(op.power_flow, (outage.trip,)) == [outage.row]
    _check_every_outage(op)


@pytest.mark.parametrize("label", ["16-17", "12-11", "2-30"])
def test_a_phase_shifter_still_matches_the_full_reduction(ne39_op, label):
    pf = ne39_op.power_flow
    table = pf.branch_table.copy()
    table[pf.branch_names.index(label), SHIFT] = 12.5  # degrees
    op = _with_table(ne39_op, table)
    fast = _check_every_outage(op)
    assert not fast.symmetric  # a phase shifter makes the matrix non-symmetric


def test_outages_from_a_base_state_with_a_trip(ne39_op):
    base = NetworkState(trips=(TripBranch(1, 39, at=0.0),))
    fast = _check_every_outage(ne39_op, base)
    assert "1-39#1" not in {o.label for o in fast.outages}
    outage = next(o for o in fast.outages if o.label == "9-39#1")  # now a bridge to bus 39
    with pytest.raises(InputError) as full:
        _full(ne39_op, fast.state(outage))
    assert str(full.value).startswith("tripping 1-39, 9-39#1 splits the network")
    # the full reduction names the machines cut off too: the same sentence
    assert outage.island_reason == str(full.value)
    assert outage.island_reason.endswith(", and cuts off the machine(s) at bus(es) 39")


@pytest.mark.parametrize("fault", [Fault(bus=16, at=0.0), Fault(bus=2, at=0.0, impedance=0.02j)])
def test_outages_from_a_faulted_base_state(ne39_op, fault):
    # a bolted fault grounds bus 16: the outages of its branches have an endpoint that is no node
    _check_every_outage(ne39_op, NetworkState(faults=(fault,)))


def test_a_branch_to_a_dead_bus(ne39_op):
    pf = ne39_op.power_flow
    in_service = pf.in_service.copy()
    in_service[pf.index_of(30)] = False
    op = _with_table(ne39_op, pf.branch_table.copy(), in_service=in_service)
    outages = {o.label: o for o in branch_outages(op.power_flow, op.case.buses)}
    assert not outages["2-30#1"].islands  # the island {30} is not energised
    _check_every_outage(op)


def test_ill_conditioned_updates_fall_back_to_the_full_reduction(ne39_op, monkeypatch):
    monkeypatch.setattr(outages_module, "CONDITION_LIMIT", 0.0)
    fast = OutageReduction(ne39_op)
    outage = fast.outages[0]
    assert _relative(fast.reduced(outage), _full(ne39_op, fast.state(outage))) == 0.0
    assert fast.fallbacks == 1


def test_an_outage_of_another_network_is_refused(ne39_op):
    fast = OutageReduction(ne39_op)
    wrong = BranchOutage(row=0, trip=TripBranch(1, 2, at=0.0, circuit=2))
    with pytest.raises(InputError, match="not an in-service branch"):
        fast.reduced(wrong)
    base = OutageReduction(ne39_op, NetworkState(trips=(TripBranch(1, 2, at=0.0),)))
    with pytest.raises(InputError, match="not an in-service branch"):
        base.reduced(fast.outages[0])
