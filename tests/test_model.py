"""The closed-loop model: parameters, networks, equilibrium, locality of the controllers."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from toolkit.cases import load_case
from toolkit.errors import InputError
from toolkit.model.closed_loop import QUADRATURES, build_model, closed_loop
from toolkit.model.machines import two_axis_data
from toolkit.model.network import (
    branch_rows,
    internal_network,
    internal_network_derivative,
    terminal_network,
)
from toolkit.model.parameters import CONTROLLER_PARAMETERS, controller_values, parameter_table
from toolkit.network import operating_point

DOCS = Path(__file__).resolve().parents[1] / "docs" / "generated"


def test_parameter_table_in_docs_is_current():
    """docs/generated/simulation_parameters.md is generated from the declaration."""
    assert (DOCS / "simulation_parameters.md").read_text() == parameter_table()


def test_controller_values_defaults_overrides_and_validation():
    values = controller_values(4, k1=[1, 2, 3, 4], beta=0.5)
    assert values["k1"].tolist() == [1, 2, 3, 4]
    assert values["beta"].tolist() == [0.5] * 4
    for p in CONTROLLER_PARAMETERS:
        assert p.name in values
    with pytest.raises(InputError, match="k1"):
        controller_values(2, k1=0.0)
    with pytest.raises(InputError, match="unknown"):
        controller_values(2, k3=1.0)
    with pytest.raises(InputError, match="values"):
        controller_values(2, k2=[1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="c_hat0"):
        controller_values(2, c_hat0=20.0, c_max=10.0)


@pytest.mark.parametrize("scenario", ["d1", "d2"])
def test_internal_network_equals_the_kron_reduction(ne39_op, scenario):
    sc = ne39_op.case.scenario(scenario)
    for state in (None, sc.fault_on, sc.post_fault):
        assert np.abs(internal_network(ne39_op, state) - ne39_op.reduce(state).Y).max() < 1e-10


def test_reactance_derivative_matches_central_difference(ne39_op):
    state = ne39_op.case.scenario("d2").post_fault
    rows = branch_rows(ne39_op, 16, 17)
    x0 = ne39_op.power_flow.branch_table[rows[0], 3].real
    h = 1e-6
    fd = (internal_network(ne39_op, state, {rows[0]: x0 + h})
          - internal_network(ne39_op, state, {rows[0]: x0 - h})) / (2 * h)
    exact = internal_network_derivative(ne39_op, state, rows)
    assert np.abs(exact - fd).max() < 1e-6 * np.abs(exact).max()
    tripped = ne39_op.case.scenario("d2").post_fault
    assert np.abs(internal_network_derivative(ne39_op, tripped, branch_rows(ne39_op, 25, 26))
                  ).max() == 0.0


def test_terminal_network_reproduces_the_power_flow(ne39_op):
    Y, grounded = terminal_network(ne39_op)
    assert not grounded.any()
    v = ne39_op.terminal_voltage
    assert np.abs(Y @ v - ne39_op.current).max() < 1e-7


@pytest.mark.parametrize("model", ["classical", "two-axis"])
@pytest.mark.parametrize("control", ["none", "primitive", "adaptive"])
def test_pre_fault_point_is_an_equilibrium(ne39_op, model, control):
    loop = closed_loop(ne39_op, model=model, control=control)
    ode, alg, *_ = loop.model.function()(0.0, loop.x0, loop.z0, loop.p_base)
    assert float(ca.norm_inf(ode)) < 1e-10
    if loop.model.z.numel():
        assert float(ca.norm_inf(alg)) < 1e-10


def test_smib_and_wscc9_equilibria(smib_op, wscc9_op):
    for op, model in ((smib_op, "classical"), (wscc9_op, "classical"), (wscc9_op, "two-axis")):
        loop = closed_loop(op, model=model, control="adaptive")
        ode, alg, *_ = loop.model.function()(0.0, loop.x0, loop.z0, loop.p_base)
        m = loop.model
        # accelerating power M domega/dt within the power flow's tolerance (1e-8 MVA ~ 1e-10 pu)
        accelerating = np.asarray(ode).ravel()[m.x_blocks["omega"]] * op.case.M[op.case.dynamic]
        assert np.abs(accelerating).max() < 1e-8
        assert float(ca.norm_inf(ode)) < 1e-6
    assert closed_loop(smib_op).model.dynamic_buses == (1,)
    with pytest.raises(InputError, match="infinite bus"):
        closed_loop(smib_op, model="two-axis")


def test_two_axis_initialisation_is_consistent(ne39_op):
    data = two_axis_data(ne39_op)
    assert np.allclose(data.pm0, ne39_op.Pm0, atol=1e-9)
    # with x'_q = x'_d (ne39) E'_d + j E'_q rotated to the network frame is the classical EMF
    emf = (data.edp0 + 1j * data.eqp0) * np.exp(1j * (data.delta0 - np.pi / 2))
    assert np.allclose(np.abs(emf), ne39_op.E, atol=1e-9)


def test_exciter_data_plausibility(ne39_op):
    """Negative K_E (self-excited): the regulator's steady output K_E E_fd0 is inside its limits."""
    loop = closed_loop(ne39_op, model="two-axis", control="none")
    m = loop.model
    vr0 = loop.x0[m.x_blocks["vr"]]
    vrmax = loop.p_base[m.p_blocks["VRmax"]]
    vrmin = loop.p_base[m.p_blocks["VRmin"]]
    assert np.all((vrmin < vr0) & (vr0 < vrmax))
    ke = loop.p_base[m.p_blocks["KE"]]
    assert set(np.flatnonzero(ke < 0) + 1) == {1, 3, 4, 5, 8}
    assert m.exciter_buses == tuple(range(30, 39))


@pytest.mark.parametrize("model", ["classical", "two-axis"])
@pytest.mark.parametrize("control", ["primitive", "adaptive"])
def test_each_controller_reads_only_its_own_machine(model, control):
    """The Jacobian of P_m with respect to the states is block diagonal by machine."""
    case = load_case("ne39")
    m = build_model(case, model, control)
    jac = ca.jacobian(m.outputs["Pm"], m.x)
    pattern = np.array(ca.DM(jac.sparsity(), 1))
    owner = np.array([name.rsplit("_", 1)[1] for name in m.x_names])
    for row, bus in enumerate(m.buses):
        reads = set(owner[np.flatnonzero(pattern[row])])
        assert reads == {str(bus)}
        names = {m.x_names[k].rsplit("_", 1)[0] for k in np.flatnonzero(pattern[row])}
        assert names == {"delta", "omega", "c_hat", "dp_hat"}


def test_adaptive_switching_term_has_the_sign_of_s():
    """g(s) s >= 0 (eqn 23 with the positive sign: the printed minus would make dV/dt > 0)."""
    case = load_case("smib")
    loop = closed_loop(operating_point(case), control="adaptive", limits=False)
    m = loop.model
    f = ca.Function("pm", [m.t, m.x, m.p], [m.outputs["Pm"][0], m.outputs["s"][0]])
    for delta_shift in (-0.3, -0.01, 0.01, 0.3):
        x = loop.x0.copy()
        x[m.x_blocks["delta"]] += delta_shift
        x[m.x_blocks["c_hat"]] = 2.0
        pm_c, s = (float(v) for v in f(1.0, x, loop.p_base))
        x[m.x_blocks["c_hat"]] = 0.0
        pm_0, _ = (float(v) for v in f(1.0, x, loop.p_base))
        assert (pm_c - pm_0) * s > 0


def test_projection_stops_the_gain_at_c_max(smib_op):
    """The gain applied is min(c, C_max): beyond C_max the state has no effect on P_m."""
    loop = closed_loop(smib_op, control="adaptive", c_max=1.0, limits=False)
    m = loop.model
    f = ca.Function("f", [m.t, m.x, m.p], [m.ode, m.outputs["Pm"]])
    x = loop.x0.copy()
    x[m.x_blocks["delta"]] += 0.2
    ode, _ = f(0.0, x, loop.p_base)
    ode = np.asarray(ode).ravel()
    assert ode[m.x_blocks["c_hat"].start] == pytest.approx(0.2)  # |s| with omega = 0
    assert ode[m.x_blocks["dp_hat"].start] == pytest.approx(-0.2)  # s = x1 = -0.2
    pm = []
    for c in (0.5, 1.0, 3.0):
        x[m.x_blocks["c_hat"]] = c
        pm.append(float(f(0.0, x, loop.p_base)[1][0]))
    assert pm[0] != pytest.approx(pm[1])
    assert pm[1] == pytest.approx(pm[2], abs=1e-12)


def test_controller_needs_damping():
    op = operating_point(load_case("ne39", damping=0.0))
    with pytest.raises(InputError, match="D > 0"):
        closed_loop(op, control="adaptive")
    assert closed_loop(op, control="none").model.control == "none"


def test_linearisation_view_names_everything(ne39_op):
    view = closed_loop(ne39_op, model="two-axis").model.linearisation_view()
    assert len(view["x_names"]) == view["x"].numel()
    assert len(view["z_names"]) == view["z"].numel()
    assert len(view["p_names"]) == view["p"].numel()
    assert {"delta", "omega", "Pm"} <= set(view["outputs"])


def test_quadratures_are_chosen_and_keep_their_integrands(ne39_op):
    """``quadratures`` selects rows of the same integrands (in the order of QUADRATURES): at a
    random state each selected integrand equals the full model's; unknown, repeated or no
    names are refused."""
    full = closed_loop(ne39_op, control="adaptive", quadratures=QUADRATURES)
    some = closed_loop(ne39_op, control="adaptive", quadratures=("pm_excess", "angle_error"))
    assert some.model.quad_names == ("angle_error", "pm_excess")
    rng = np.random.default_rng(3)
    x = full.x0 + 0.3 * rng.standard_normal(full.x0.size)
    values = {}
    for loop in (full, some):
        m = loop.model
        f = ca.Function("q", [m.t, m.x, m.p], [m.quad])
        values[m.quad_names] = np.asarray(f(0.2, x, loop.p_base)).ravel()
    for k, name in enumerate(some.model.quad_names):
        assert values[some.model.quad_names][k] == values[QUADRATURES][QUADRATURES.index(name)]
    assert values[QUADRATURES][QUADRATURES.index("pm_excess")] > 0  # the state is far out
    for bad in (("pm_effort", "pm_effort"), ("power",), ()):
        with pytest.raises(InputError, match="quadratures"):
            closed_loop(ne39_op, control="adaptive", quadratures=bad)
    with pytest.raises(InputError, match="quadratures asked for"):
        closed_loop(ne39_op, control="adaptive", built=some.model, quadratures=QUADRATURES)
