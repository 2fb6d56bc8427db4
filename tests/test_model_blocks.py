"""The closed loop as component blocks: declarations with units, and a new machine model."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from toolkit.model.blocks import Var
from toolkit.model.closed_loop import build_model, closed_loop
from toolkit.model.machines import Classical


@pytest.mark.parametrize("model", ["classical", "two-axis"])
@pytest.mark.parametrize("control", ["none", "adaptive"])
def test_every_variable_is_declared_once_with_a_unit(ne39_op, model, control):
    m = build_model(ne39_op.case, model, control)
    layout = m.components.layout
    declared: dict[str, list[Var]] = {"x": [], "z": [], "p": []}
    for block in m.components.blocks():
        for vector, items in block.declarations(layout).items():
            for item in items:
                declared[vector] += [item] if isinstance(item, Var) else list(item)
    for vector, blocks in (("x", m.x_blocks), ("z", m.z_blocks), ("p", m.p_blocks)):
        names = [v.name for v in declared[vector]]
        assert sorted(names) == sorted(blocks)
        assert all(v.unit and v.meaning for v in declared[vector])


class _RenamedClassical(Classical):
    """A new machine model: one block, nothing else edited."""

    name = "classical-copy"


def test_a_new_machine_model_is_one_block(ne39_op):
    new = closed_loop(ne39_op, model=_RenamedClassical(), control="adaptive", network="reduced")
    ref = closed_loop(ne39_op, model="classical", control="adaptive", network="reduced")
    assert new.model.kind == "classical-copy"
    assert new.model.x_names == ref.model.x_names and new.model.p_names == ref.model.p_names
    args = (0.3, ref.x0 + 0.01, ref.z0, ref.parameters(ne39_op.case.scenario("d1").fault_on))
    for a, b in zip(new.model.function()(*args), ref.model.function()(*args), strict=True):
        assert np.array_equal(np.asarray(ca.DM(a)), np.asarray(ca.DM(b)))
