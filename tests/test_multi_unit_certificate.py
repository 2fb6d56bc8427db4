"""Certificates of cases with several units on one bus: machines named by (bus, unit).

The twin case is pandapower's case9 with the machine of bus 2 split into two identical units
(as in :mod:`test_multi_unit`). A machine's ``unit`` and the case and network sections' ``units``
are optional in the file (1 when absent, left out when 1), so single-unit certificates are
unchanged byte for byte.
"""

from __future__ import annotations

import json

import pandapower.networks as pn
import pandas as pd
import pytest

from toolkit.cases import load_case
from toolkit.cases.records import MachineRecord
from toolkit.certificates import CertifyOptions, certify, dump_certificate, parse_certificate
from toolkit.certificates.verification import verify
from toolkit.importers import from_pandapower
from toolkit.verifier.core import verify as verify_file
from toolkit.verifier.schema import CaseInfo, MachineCertificate, NetworkData, RegionMachine

H, XDP, S_UNIT, D_PU = 5.0, 0.25, 150.0, 2.0


def _record(k: int, bus: int, unit: int = 1) -> MachineRecord:
    return MachineRecord(machine=k, bus=bus, unit=unit, mva_base=S_UNIT, H_s=H, ra_pu=0.0,
                         xdp_pu=XDP, D_pu=D_PU)


def _twins():
    net = pn.case9()
    gen = int(net.gen.index[net.gen.bus == 1][0])  # pandapower bus 1 = case bus 2
    net.gen.at[gen, "p_mw"] = float(net.gen.at[gen, "p_mw"]) / 2
    twin = net.gen.loc[[gen]].copy()
    twin.index = [int(net.gen.index.max()) + 1]
    net.gen = pd.concat([net.gen, twin])
    machines = [_record(1, 1), _record(2, 2, 1), _record(3, 2, 2), _record(4, 3)]
    return from_pandapower(net, machines, name="twins")


@pytest.fixture(scope="module")
def twins():
    return _twins()


@pytest.fixture(scope="module")
def twin_certificate(twins, obligations):
    return certify(twins, obligations=obligations)


def _edited(certificate, edit) -> object:
    data = json.loads(dump_certificate(certificate))
    edit(data)
    return parse_certificate(json.dumps(data))


def test_a_two_unit_case_is_certified_and_verified(twin_certificate, twins):
    assert twins.multi_unit
    assert twin_certificate.holds, twin_certificate.failures
    assert [(m.bus, m.unit) for m in twin_certificate.machines] == [(1, 1), (2, 1), (2, 2),
                                                                     (3, 1)]
    assert [m.label for m in twin_certificate.machines] == ["1", "2", "2#2", "3"]
    data = json.loads(dump_certificate(twin_certificate))
    assert data["case"]["units"] == data["network"]["units"] == [1, 1, 2, 1]
    # only the second unit states its unit number
    assert [m.get("unit") for m in data["machines"]] == [None, None, 2, None]
    reread = parse_certificate(dump_certificate(twin_certificate))
    assert reread == twin_certificate
    result = verify(reread, twins)  # the trusted checks and the exact comparison with the case
    assert result.holds, result.failures


def test_two_machines_with_the_same_bus_and_unit_are_rejected(twin_certificate):
    def same_unit(data):
        del data["machines"][2]["unit"]  # 2#2 becomes a second unit 1 of bus 2

    result = verify_file(_edited(twin_certificate, same_unit))
    assert not result.holds
    assert any("not exactly one entry per controlled node" in f for f in result.failures)

    def no_units(data):  # and the network and case sections without their unit numbers
        same_unit(data)
        del data["case"]["units"]
        del data["network"]["units"]

    result = verify_file(_edited(twin_certificate, no_units))
    assert not result.holds
    assert any("nodes are the case's machines" in f for f in result.failures)
    assert any("not exactly one entry per controlled node" in f for f in result.failures)


def test_an_edited_unit_is_rejected(twin_certificate, twins):
    def machine_only(data):
        data["machines"][2]["unit"] = 3

    result = verify_file(_edited(twin_certificate, machine_only))
    assert not result.holds
    assert any("bus 2#3: machine located in the network" in f for f in result.failures)

    def everywhere(data):  # consistent in the file: only the case tells
        data["machines"][2]["unit"] = 3
        data["case"]["units"][2] = data["network"]["units"][2] = 3
        data["machines"][2]["conditions"][0]["detail"] = "machine 3 is node 2, bus 2#3"

    edited = _edited(twin_certificate, everywhere)
    assert verify_file(edited).holds
    result = verify(edited, twins)
    assert not result.holds
    assert any("case.units differs" in f for f in result.failures)
    assert any("network.units differs" in f for f in result.failures)
    assert any("machines are not the controlled machines" in f and "bus 2#3" in f
               for f in result.failures)

    def units_list(data):  # a unit number below 1 is malformed
        data["case"]["units"][2] = 0

    with pytest.raises(Exception, match="greater than or equal to 1"):
        _edited(twin_certificate, units_list)


def test_a_single_unit_certificate_has_no_unit_key(obligations):
    assert MachineCertificate.model_fields["unit"].default == 1
    assert RegionMachine.model_fields["unit"].default == 1
    assert CaseInfo.model_fields["units"].default_factory() == []
    assert NetworkData.model_fields["units"].default_factory() == []
    case = load_case("wscc9")
    assert not case.multi_unit
    certificate = certify(case, obligations=obligations)
    text = dump_certificate(certificate)
    data = json.loads(text)
    assert "units" not in data["case"] and "units" not in data["network"]
    assert all("unit" not in m for m in data["machines"])
    assert all(m.unit == 1 for m in certificate.machines)
    reread = parse_certificate(text)
    assert dump_certificate(reread) == text
    assert verify(reread, case).holds


def test_a_two_unit_region_certificate(twins, obligations):
    """The region section names its machines by (bus, unit) too (options of
    test_region_certificate's rated certificate)."""
    options = CertifyOptions(theta_deg=0.25, pm_limits=(0.0, 1.05), c_max="rating",
                             c_hat0="bound", epsilon=1e-6, beta=1.0)
    certificate = certify(twins, options, obligations=obligations)
    assert certificate.holds and certificate.region.holds, certificate.failures
    assert [(e.bus, e.unit) for e in certificate.region.machines] == [(1, 1), (2, 1), (2, 2),
                                                                      (3, 1)]
    assert any(c.name.startswith("region: bus 2#2: ") for c in certificate.region.conditions)
    reread = parse_certificate(dump_certificate(certificate))
    assert verify(reread, twins).holds

    def swapped(data):  # the region's entry for 2#2 said to be unit 1
        del data["region"]["machines"][2]["unit"]

    result = verify_file(_edited(certificate, swapped))
    assert not result.holds
    assert any("region: one entry per machine" in f for f in result.failures)


def test_a_fault_on_period_is_refused_with_a_sentence(twins, obligations):
    """Certificates with a scenario, and so robust ones, simulate the fault-on period, which the
    time-domain simulation does not do for several units on one bus yet: one sentence."""
    from toolkit.certificates.robust import certify_robust
    from toolkit.errors import InputError

    names = ["fault 7 at 1.0 s cleared at 1.05 s by tripping 7-8#1"]
    with pytest.raises(InputError, match="several units on one bus"):
        certify_robust(twins, CertifyOptions(), names, obligations=obligations)
    with pytest.raises(InputError, match="several units on one bus"):
        certify(twins, CertifyOptions(scenario=names[0]), obligations=obligations)
