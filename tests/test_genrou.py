"""GENROU, EXDC2 and TGOV1: equilibrium, reductions to the two-axis model, ANDES cross-check."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from toolkit.errors import InputError
from toolkit.model.blocks import Layout
from toolkit.model.closed_loop import build_model, closed_loop
from toolkit.model.dynamics import case_dynamics, quadratic_saturation
from toolkit.model.machines import MODELS, machine_model
from toolkit.network import operating_point
from toolkit.simulation.integrate import Simulator

andes = pytest.importorskip("andes", reason="the GENROU cases are read through the andes extra")


@pytest.fixture(scope="module")
def kundur_file() -> str:
    return andes.get_case("kundur/kundur_full.xlsx")


@pytest.fixture(scope="module")
def kundur(kundur_file):  # noqa: ANN001, ANN201
    from toolkit.importers.andes_case import from_andes

    return from_andes(kundur_file)


@pytest.fixture(scope="module")
def ieee14():  # noqa: ANN201
    from toolkit.importers.andes_case import from_andes

    return from_andes(andes.get_case("ieee14/ieee14.raw"),
                      addfile=andes.get_case("ieee14/ieee14.dyr"))


def _with(case, **changes):  # noqa: ANN001, ANN003, ANN202
    """A copy of the case whose GENROU records have the given fields changed."""
    dynamics = case_dynamics(case)
    genrou = tuple(dataclasses.replace(r, **changes) for r in dynamics.genrou)
    return dataclasses.replace(case, dynamics=dataclasses.replace(dynamics, genrou=genrou))


def _residuals(loop) -> tuple[float, float]:  # noqa: ANN001
    out = loop.model.function()(t=0.0, x=loop.x0, z=loop.z0, p=loop.p_base)
    return float(ca.mmax(ca.fabs(out["ode"]))), float(ca.mmax(ca.fabs(out["alg"])))


def test_copies_keep_the_dynamics(kundur) -> None:  # noqa: ANN001
    assert case_dynamics(kundur.with_damping(2.0)) is case_dynamics(kundur)


def test_models_are_registered() -> None:
    assert {"genrou", "detailed"} <= set(MODELS)
    assert machine_model("detailed").name == "detailed"
    assert machine_model("genrou").port == "current"


def test_genrou_needs_its_data() -> None:
    from toolkit.cases import load_case

    op = operating_point(load_case("ne39"))
    with pytest.raises(InputError, match="needs GENROU data") as error:
        closed_loop(op, model="genrou", control="none")
    assert str(error.value).count(". ") == 0


def test_importer_reads_the_files_models(kundur, ieee14) -> None:  # noqa: ANN001
    dynamics = case_dynamics(kundur)
    assert (len(dynamics.genrou), len(dynamics.exciters), len(dynamics.governors)) == (4, 4, 4)
    assert dynamics.left_out == ()
    assert dynamics.genrou_of(1).xd2 == pytest.approx(0.25)
    # ieee14: ESST3A x4, EXST1, TGOV1 x3, IEEEG1 x2; the stabilisers are left out, and said so
    from toolkit.model.dynamics import Esst3aRecord, Ieeeg1Record

    dynamics = case_dynamics(ieee14)
    assert sorted(dynamics.left_out) == ["IEEEST IEEEST_1", "ST2CUT ST2CUT_2", "ST2CUT ST2CUT_3"]
    assert sum(isinstance(r, Esst3aRecord) for r in dynamics.exciters) == 4
    assert len(dynamics.exciters) == 5
    assert sum(isinstance(r, Ieeeg1Record) for r in dynamics.governors) == 2
    assert len(dynamics.governors) == 5


@pytest.mark.parametrize("model", ["genrou", "detailed"])
@pytest.mark.parametrize("control", ["none", "adaptive"])
def test_equilibrium_is_an_equilibrium(kundur, model, control) -> None:  # noqa: ANN001
    kundur = kundur.with_damping(1.0) if control == "adaptive" else kundur
    loop = closed_loop(operating_point(kundur), model=model, control=control)
    ode, alg = _residuals(loop)
    assert ode < 1e-10 and alg < 1e-10
    if model == "detailed":
        names = loop.model.x_names
        assert {"vr_1", "efd_4", "valve_2", "reheat_3"} <= set(names)


def test_saturated_equilibrium_matches_andes(ieee14) -> None:  # noqa: ANN001
    """ieee14's GENROU data saturate (S(1.0) = 0.09, S(1.2) = 0.38): the initialisation solves the
    saturated q-axis equilibrium; ANDES's own (closed-form) initialisation gives the same angles
    and field voltages."""
    from toolkit.model.genrou import genrou_data

    op = operating_point(ieee14)
    loop = closed_loop(op, model="genrou", control="none")
    ode, alg = _residuals(loop)
    assert ode < 1e-10 and alg < 1e-10
    data = genrou_data(op, Layout.of(ieee14))
    ss = andes.load(andes.get_case("ieee14/ieee14.raw"),
                    addfile=andes.get_case("ieee14/ieee14.dyr"), setup=True, no_output=True,
                    default_config=True)
    ss.PFlow.run()
    ss.TDS.init()
    assert np.all(ss.GENROU.Se0.v > 0.05)  # saturation is active at this point
    bus_angle = ss.Bus.a.v[ss.Bus.idx2uid(ss.GENROU.bus.v)]
    order = [list(ss.GENROU.bus.v).index(m.bus) for m in ieee14.machines]
    theirs = (ss.GENROU.delta.v - bus_angle)[order]
    ours = data.delta0 - np.angle(op.terminal_voltage)
    np.testing.assert_allclose(ours, theirs, atol=1e-6)
    np.testing.assert_allclose(data.efd0, ss.GENROU.vf.v[order], atol=1e-6)


def test_quadratic_saturation_passes_through_its_points() -> None:
    a, b = quadratic_saturation(1.0, 0.09, 1.2, 0.38)
    assert b * (1.0 - a) ** 2 / 1.0 == pytest.approx(0.09)
    assert b * (1.2 - a) ** 2 / 1.2 == pytest.approx(0.38)
    assert quadratic_saturation(0.0, 0.0, 1.0, 1.0)[1] == 0.0  # EXDC2's "no saturation"


def _angles(case, model: str, t_end: float = 4.0) -> np.ndarray:  # noqa: ANN001
    loop = closed_loop(operating_point(case), model=model, control="none")
    scenario = case.scenarios["andes"]
    traj = Simulator(loop, scenario, t_end, 0.01, rtol=1e-10, atol=1e-10).run()
    return traj.delta - traj.delta[:, [0]]


def test_equal_reactances_give_the_two_axis_model(kundur) -> None:  # noqa: ANN001
    """With x''_d = x'_d and x''_q = x'_q, GENROU's e'_q and e'_d equations are the two-axis
    ones exactly (the subtransient states decouple): the same trajectories."""
    record = case_dynamics(kundur).genrou[0]
    case = _with(kundur, xd2=record.xd1, xq2=record.xq1)
    diff = np.abs(_angles(case, "genrou") - _angles(kundur, "two-axis")).max()
    assert diff < 1e-7
    # and with the file's subtransient data the models do differ
    assert np.abs(_angles(kundur, "genrou") - _angles(kundur, "two-axis")).max() > 1e-3


def test_vanishing_subtransient_times_give_the_two_axis_model(kundur) -> None:  # noqa: ANN001
    """As T''_d0, T''_q0 -> 0 the subtransient states become algebraic and GENROU reduces to the
    two-axis model: the difference shrinks in proportion to the time constants."""
    two_axis = _angles(kundur, "two-axis")
    diffs = [np.abs(_angles(_with(kundur, Td20=t, Tq20=t), "genrou") - two_axis).max()
             for t in (1e-2, 1e-3)]
    assert diffs[1] < 0.2 * diffs[0]
    assert diffs[1] < 1e-3


def test_governor_transfer_function(kundur) -> None:  # noqa: ANN001
    """TGOV1 from the P_m command to the shaft is (1 + s T2) / ((1 + s T1)(1 + s T3)), and from
    the speed the droop S_n / (S_b R) per pu speed, compared with the linearised block."""
    from toolkit.model.blocks import Vectors
    from toolkit.model.governors import Tgov1Governors

    layout = Layout.of(kundur)
    block = Tgov1Governors(layout)
    sym: dict = {}
    xb, pb = Vectors("x"), Vectors("p")
    xb.declare(block.states(layout), layout, sym)
    pb.declare(block.parameters(layout), layout, sym)
    n = len(layout.dynamic_index)
    pm, omega = ca.SX.sym("pm", n), ca.SX.sym("w", n)
    shaft, ode = block.equations(sym, pm, omega, layout)
    op = operating_point(kundur)
    from toolkit.model.genrou import genrou_data

    eq = genrou_data(op, layout)
    init = block.initialise(op, layout, type("Eq", (), {"pm0": eq.pm0})())
    x0 = np.concatenate([init.x["valve"], init.x["reheat"]])
    p0 = np.concatenate([np.atleast_1d(init.p[v.name]) for v in block.parameters(layout)])
    x, p, u = xb.vector(), pb.vector(), ca.vertcat(pm, omega)
    f = ca.Function("lin", [x, p, u], [ca.jacobian(ca.vertcat(*ode), x),
                                       ca.jacobian(ca.vertcat(*ode), u),
                                       ca.jacobian(shaft, x), ca.jacobian(shaft, u)])
    A, B, C, D = (np.array(m) for m in f(x0, p0, np.concatenate([eq.pm0, np.zeros(n)])))
    record = case_dynamics(kundur).governors[0]
    for w in (0.3, 2.0):
        s = 1j * w
        G = C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D
        lag = (1 + s * record.T2) / ((1 + s * record.T1) * (1 + s * record.T3))
        assert G[0, 0] == pytest.approx(lag, rel=1e-12)
        droop = kundur.machines[0].mva_base / kundur.base_mva / record.R / (2 * np.pi * kundur.f_hz)
        assert G[0, n] == pytest.approx(-droop * lag, rel=1e-12)
        assert abs(G[0, 1]) < 1e-14


def test_detailed_model_matches_andes(kundur, kundur_file) -> None:  # noqa: ANN001
    """The file's GENROU + EXDC2 + TGOV1 and its own line trip, 10 s: within 0.05 degree of
    ANDES (its trapezoidal method at a 0.005 s step)."""
    from toolkit.simulation.andes_bridge import andes_file_run, relative_difference_deg

    loop = closed_loop(operating_point(kundur), model="detailed", control="none")
    traj = Simulator(loop, kundur.scenarios["andes"], 10.0, 0.01, rtol=1e-8, atol=1e-8).run()
    run = andes_file_run(kundur_file, 10.0, 0.005)
    diff = relative_difference_deg(run.t, run.delta, traj.t, traj.delta, 0)
    assert diff < 0.05
    swing = np.rad2deg(np.ptp(traj.delta - traj.delta[:, [0]], axis=0).max())
    assert swing > 10  # a real disturbance, not a flat line
    # the governors and exciters matter at this accuracy: without them grac is far off
    bare = closed_loop(operating_point(kundur), model="genrou", control="none")
    plain = Simulator(bare, kundur.scenarios["andes"], 10.0, 0.01).run()
    assert relative_difference_deg(run.t, run.delta, plain.t, plain.delta, 0) > 1.0


def test_build_without_governor_records_passes_pm_through(kundur) -> None:  # noqa: ANN001
    dynamics = case_dynamics(kundur)
    case = dataclasses.replace(kundur, dynamics=dataclasses.replace(dynamics, governors=(),
                                                                    exciters=()))
    model = build_model(case, "detailed", "none")
    assert not any(name.startswith(("valve", "reheat", "vr_")) for name in model.x_names)


def test_detailed_eigenvalues_match_andes_eig(kundur, kundur_file) -> None:  # noqa: ANN001
    """Every eigenvalue of the linearised detailed model (52: 13 states per machine) is within
    1e-4 1/s of one of ANDES EIG's, matched one to one."""
    import contextlib
    import io

    from scipy.optimize import linear_sum_assignment

    from toolkit.linear import linearise

    with contextlib.redirect_stdout(io.StringIO()):
        ss = andes.load(kundur_file, setup=True, no_output=True, default_config=True)
        ss.PFlow.run()
        ss.EIG.run()
    theirs = np.asarray(ss.EIG.mu)
    ours = np.linalg.eigvals(linearise(operating_point(kundur), model="detailed").system.A)
    assert ours.size == theirs.size == 52
    distance = np.abs(theirs[:, None] - ours[None, :])
    rows, cols = linear_sum_assignment(distance)
    assert distance[rows, cols].max() < 1e-4


def _ieee14_andes():  # noqa: ANN202
    """ANDES's ieee14 (raw + dyr) with its stabilisers off, set up and initialised."""
    ss = andes.load(andes.get_case("ieee14/ieee14.raw"),
                    addfile=andes.get_case("ieee14/ieee14.dyr"), setup=False, no_output=True,
                    default_config=True)
    for name in ("IEEEST", "ST2CUT"):
        getattr(ss, name).u.v[:] = [0] * len(getattr(ss, name).u.v)
    ss.setup()
    return ss


def test_ieee14_detailed_equilibrium_matches_andes(ieee14) -> None:  # noqa: ANN001
    """ieee14's ESST3A, EXST1, TGOV1 and IEEEG1 start at the power-flow equilibrium, with the
    same voltage references and ESST3A inner loop outputs as ANDES's initialisation."""
    loop = closed_loop(operating_point(ieee14), model="detailed", control="none")
    ode, alg = _residuals(loop)
    assert ode < 1e-10 and alg < 1e-10
    ss = _ieee14_andes()
    ss.PFlow.run()
    ss.TDS.init()
    p, x = loop.p_base, loop.x0
    blocks, states = loop.model.p_blocks, loop.model.x_blocks
    np.testing.assert_allclose(p[blocks["st3_vref"]], ss.ESST3A.vref.v, atol=1e-5)
    np.testing.assert_allclose(x[states["st3_vmi"]], ss.ESST3A.LAW2_y.v, atol=1e-5)
    np.testing.assert_allclose(p[blocks["st1_vref"]], ss.EXST1.vref.v, atol=1e-5)


def test_ieee14_detailed_model_matches_andes(ieee14) -> None:  # noqa: ANN001
    """ieee14 raw + dyr with its own events (line 1-2 opened at 1 s, reclosed at 1.1 s), 10 s,
    stabilisers off in ANDES: within 0.05 degree of ANDES at a 0.01 s step; without the exciters
    and governors far off."""
    from toolkit.simulation.andes_bridge import andes_file_run, relative_difference_deg

    def off(ss) -> None:  # noqa: ANN001
        for name in ("IEEEST", "ST2CUT"):
            getattr(ss, name).u.v[:] = [0] * len(getattr(ss, name).u.v)

    run = andes_file_run(andes.get_case("ieee14/ieee14.raw"), 10.0, 0.01,
                         addfile=andes.get_case("ieee14/ieee14.dyr"), edit=off)
    op = operating_point(ieee14)
    scenario = ieee14.scenarios["andes"]
    traj = Simulator(closed_loop(op, model="detailed", control="none"), scenario, 10.0,
                     0.01).run()
    assert relative_difference_deg(run.t, run.delta, traj.t, traj.delta, 0) < 0.05
    bare = Simulator(closed_loop(op, model="genrou", control="none"), scenario, 10.0, 0.01).run()
    assert relative_difference_deg(run.t, run.delta, bare.t, bare.delta, 0) > 0.2


def test_adaptive_control_through_the_governor(kundur) -> None:  # noqa: ANN001
    """With the detailed model the controller's P_m command goes through TGOV1: right after the
    disturbance the command moves while the shaft power lags it."""
    case = kundur.with_damping(1.0)
    loop = closed_loop(operating_point(case), model="detailed", control="adaptive")
    traj = Simulator(loop, case.scenarios["andes"], 3.0, 0.01).run()
    after = (traj.t > 2.0) & (traj.t < 2.1)
    command = traj.pm[after] - traj.pm[0]
    valve = np.column_stack([traj.states[f"valve_{b}"] for b in traj.buses])[after]
    assert np.abs(command).max() > 1e-3
    # the valve (first lag, T1 = 0.49 s) has moved less than the command in the first 0.1 s
    assert np.abs(valve - valve[0]).max() < np.abs(command).max()
