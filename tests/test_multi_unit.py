"""Several machines on one bus: each unit behind its own x'_d, checked against independent models.

Two identical units sharing a bus's dispatch must behave, in the mode where they swing together,
like one equivalent machine (M and D summed, x'_d in parallel: the same per-unit values on twice
the base); in the mode where they swing against each other the terminal voltage does not move
(by symmetry), so each unit is a machine against a fixed voltage with synchronising coefficient
``K = E V cos(delta - theta) / x'_d`` (r_a = 0): ``M s^2 + D s + K = 0``.
"""

from __future__ import annotations

import numpy as np
import pandapower.networks as pn
import pandas as pd
import pytest

from toolkit.cases.records import MachineRecord, read_records
from toolkit.errors import InputError
from toolkit.importers import from_pandapower
from toolkit.linear import linearise
from toolkit.network import operating_point

H, XDP, S_UNIT, D_PU = 5.0, 0.25, 150.0, 2.0


def _record(k: int, bus: int, unit: int = 1, base: float = S_UNIT) -> MachineRecord:
    return MachineRecord(machine=k, bus=bus, unit=unit, mva_base=base, H_s=H, ra_pu=0.0,
                         xdp_pu=XDP, D_pu=D_PU)


def _two_unit_case():
    net = pn.case9()
    gen = int(net.gen.index[net.gen.bus == 1][0])  # pandapower bus 1 = case bus 2
    half = float(net.gen.at[gen, "p_mw"]) / 2
    net.gen.at[gen, "p_mw"] = half
    twin = net.gen.loc[[gen]].copy()
    twin.index = [int(net.gen.index.max()) + 1]
    net.gen = pd.concat([net.gen, twin])
    machines = [_record(1, 1), _record(2, 2, 1), _record(3, 2, 2), _record(4, 3)]
    return from_pandapower(net, machines, name="twins")


def _equivalent_case():
    net = pn.case9()
    machines = [_record(1, 1), _record(2, 2, base=2 * S_UNIT), _record(3, 3)]
    return from_pandapower(net, machines, name="equivalent")


def test_two_units_on_one_bus_equal_their_equivalent_machine():
    twins, single = operating_point(_two_unit_case()), operating_point(_equivalent_case())
    assert twins.case.labels == ("1", "2", "2#2", "3")
    # the same power flow: bus voltages of the two cases agree
    np.testing.assert_allclose(twins.power_flow.voltage, single.power_flow.voltage, atol=1e-9)
    # each unit carries half the equivalent's current at the equivalent's EMF
    np.testing.assert_allclose(twins.E[[1, 2]], single.E[1], atol=1e-9)
    np.testing.assert_allclose(twins.delta0[[1, 2]], single.delta0[1], atol=1e-9)
    np.testing.assert_allclose(twins.Pm0[[1, 2]], single.Pm0[1] / 2, atol=1e-9)
    np.testing.assert_allclose(twins.Pm0[[0, 3]], single.Pm0[[0, 2]], atol=1e-9)
    # spectrum: the equivalent's eigenvalues, plus the pair of the units swinging apart
    ours = linearise(twins, "none").modes().eigenvalues
    theirs = linearise(single, "none").modes().eigenvalues
    assert ours.size == theirs.size + 2
    for value in theirs:
        assert np.min(np.abs(ours - value)) < 1e-7
    case = twins.case
    v = twins.terminal_voltage[1]
    x = XDP * case.base_mva / S_UNIT
    k_sync = twins.E[1] * abs(v) * np.cos(twins.delta0[1] - np.angle(v)) / x
    m, d = case.M[1], case.D[1]
    intra = np.roots([m, d, k_sync])
    for value in intra:
        assert np.min(np.abs(ours - value)) < 1e-7


def test_unit_numbers_must_match_the_generators_of_the_bus():
    net = pn.case9()
    with pytest.raises(InputError, match="bus 2 has 2 machines but 1 in-service generators"):
        from_pandapower(net, [_record(1, 1), _record(2, 2), _record(3, 2, 2), _record(4, 3)])
    with pytest.raises(InputError, match=r"must be units 1, 2, \.\.\. \(got units \[1, 3\]\)"):
        from_pandapower(net, [_record(1, 1), _record(2, 2), _record(3, 2, 3), _record(4, 3)])


def test_single_unit_records_serialise_as_before(tmp_path):
    record = _record(1, 7)
    assert "unit" not in record.model_dump() and record.label == "7"
    assert _record(1, 7, 2).model_dump()["unit"] == 2 and _record(1, 7, 2).label == "7#2"
    csv = tmp_path / "m.csv"
    csv.write_text("machine,bus,unit,mva_base,H_s,xdp_pu,source\n1,0,1,100,4,0.3,typical\n"
                   "2,5,2,100,4,0.3,\n")
    rows = read_records(csv, MachineRecord)
    assert [(r.bus, r.unit) for r in rows] == [(0, 1), (5, 2)]


def test_simulation_refuses_several_units_on_a_bus_rather_than_mixing_them_up():
    from toolkit.cases import Scenario
    from toolkit.simulation import simulate

    op = operating_point(_two_unit_case())
    with pytest.raises(InputError, match="several units on one bus"):
        simulate(op, Scenario("none", "", ()), control="none", t_end=0.1)


def test_certify_names_the_units_of_a_bus():
    """Certificates name each machine by (bus, unit): tests/test_multi_unit_certificate.py."""
    from toolkit.certificates.build import certify

    certificate = certify(_two_unit_case())
    assert [m.label for m in certificate.machines] == ["1", "2", "2#2", "3"]
