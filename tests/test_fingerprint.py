"""The case fingerprint: stable for the same data, different for any changed number."""

from __future__ import annotations

import copy
import dataclasses

from toolkit.cases import load_case
from toolkit.cases.fingerprint import fingerprint


def test_same_data_same_fingerprint():
    assert fingerprint(load_case("ne39")) == fingerprint(load_case("ne39"))
    assert fingerprint(load_case("ne39")).startswith("sha256:")


def test_any_changed_number_changes_the_fingerprint():
    case = load_case("ne39")
    base = fingerprint(case)
    net = copy.deepcopy(case.net)
    net.line.loc[0, "x_ohm_per_km"] *= 1 + 1e-12
    assert fingerprint(dataclasses.replace(case, net=net)) != base
    machine = case.machines[3].model_copy(update={"H_s": case.machines[3].H_s + 1e-9})
    machines = (*case.machines[:3], machine, *case.machines[4:])
    assert fingerprint(dataclasses.replace(case, machines=machines)) != base
    assert fingerprint(case.with_damping(1.0000001)) != base
    net = copy.deepcopy(case.net)
    net.load.loc[2, "p_mw"] += 0.001
    assert fingerprint(dataclasses.replace(case, net=net)) != base
    assert fingerprint(dataclasses.replace(case, f_hz=50.0)) != base
