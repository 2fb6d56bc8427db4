"""The findings of the hostile probe (issue 10): each bad input is one sentence and exit code 2,
or a correct answer; never a traceback, never a silent wrong answer."""

from __future__ import annotations

import copy
import dataclasses
import errno
import re
import sys
from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest
from test_importers import CASE9_M

from toolkit.cases import load_case
from toolkit.errors import InputError
from toolkit.importers import from_matpower
from toolkit.network import operating_point

WSCC9_MACHINES = str(files("toolkit.cases") / "data" / "wscc9_machines.csv")
BRANCH_45 = "\t4\t5\t0.017\t0.092\t0.158"

ONE_MACHINE_M = """function mpc = one
mpc.version = '2';
mpc.baseMVA = 100;
mpc.bus = [
\t1\t3\t0\t0\t0\t0\t1\t1.04\t0\t345\t1\t1.1\t0.9;
\t2\t1\t90\t30\t0\t0\t1\t1\t0\t345\t1\t1.1\t0.9;
];
mpc.gen = [
\t1\t90\t30\t300\t-300\t1.04\t100\t1\t250\t10;
];
mpc.branch = [
\t1\t2\t0.01\t0.085\t0.176\t250\t250\t250\t0\t0\t1\t-360\t360;
];
"""


def grac_exit(monkeypatch, capsys, *args: str) -> tuple[int, str]:
    """Run the real entry point in-process; the exit code and stderr."""
    from toolkit.cli.main import run

    monkeypatch.setattr(sys, "argv", ["grac", *args])
    with pytest.raises(SystemExit) as exit_:
        run()
    return exit_.value.code, capsys.readouterr().err


def assert_one_sentence(code: int, err: str, fragment: str) -> None:
    assert code == 2, err
    assert "Traceback" not in err
    assert err.strip().count("\n") == 0, err
    assert fragment in err, err


def case9_file(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / f"{name}.m"
    path.write_text(text)
    return path


def negate_reactances(text: str) -> str:
    """Every branch reactance (column BR_X) of a MATPOWER text made negative."""
    head, rest = text.split("mpc.branch = [\n")
    rows, tail = rest.split("];")
    out = []
    for line in rows.strip("\n").split("\n"):
        cells = line.split("\t")  # cells[0] is the empty string before the leading tab
        cells[4] = "-" + cells[4]
        out.append("\t".join(cells))
    return head + "mpc.branch = [\n" + "\n".join(out) + "\n];" + tail


def ne39_with(mutate) -> object:  # noqa: ANN001
    case = load_case("ne39")
    net = copy.deepcopy(case.net)
    mutate(net)
    return dataclasses.replace(case, net=net)


# --- 1. NaN, inf or zero branch impedance ------------------------------------------------------

@pytest.mark.parametrize(
    ("replacement", "fragment"),
    [
        ("\t4\t5\t0.017\tNaN\t0.158", "the branch from bus 4 to bus 5 has a non-finite BR_X (nan)"),
        ("\t4\t5\t0.017\tInf\t0.158", "the branch from bus 4 to bus 5 has a non-finite BR_X (inf)"),
        ("\t4\t5\tNaN\t0.092\t0.158", "the branch from bus 4 to bus 5 has a non-finite BR_R (nan)"),
    ],
)
def test_non_finite_branch_impedance_in_a_matpower_file(tmp_path, replacement, fragment):
    path = case9_file(tmp_path, "bad", CASE9_M.replace(BRANCH_45, replacement))
    with pytest.raises(InputError, match=re.escape(fragment)):
        from_matpower(path, WSCC9_MACHINES)


def test_zero_impedance_branch_names_the_branch(tmp_path):
    path = case9_file(tmp_path, "zero", CASE9_M.replace(BRANCH_45, "\t4\t5\t0\t0\t0.158"))
    with pytest.raises(InputError, match="branch from bus 4 to bus 5 has zero impedance"):
        operating_point(from_matpower(path, WSCC9_MACHINES))


def test_bad_branch_impedance_of_a_pandapower_net_names_the_branch():
    def nan_line(net):  # noqa: ANN001, ANN202
        net.line.loc[3, "x_ohm_per_km"] = np.nan  # the line 2-25

    def zero_trafo(net):  # noqa: ANN001, ANN202
        net.trafo.loc[0, ["vk_percent", "vkr_percent"]] = 0.0  # the transformer 2-30

    with pytest.raises(InputError, match=r"branch from bus 2 to bus 25 has a non-finite reactance"):
        operating_point(ne39_with(nan_line))
    with pytest.raises(InputError, match="branch from bus 2 to bus 30 has zero impedance"):
        operating_point(ne39_with(zero_trafo))


def test_bad_branch_through_the_cli_is_exit_2(tmp_path, monkeypatch, capsys):
    path = case9_file(tmp_path, "zero", CASE9_M.replace(BRANCH_45, "\t4\t5\t0\t0\t0.158"))
    code, err = grac_exit(monkeypatch, capsys, "network", str(path), "--machines", WSCC9_MACHINES)
    assert_one_sentence(code, err, "the branch from bus 4 to bus 5 has zero impedance")


# --- 3. non-finite load, generation and bus data -----------------------------------------------

def test_nan_load_of_a_pandapower_net_is_rejected():
    def nan_load(net):  # noqa: ANN001, ANN202
        net.load.loc[3, "p_mw"] = np.nan

    from toolkit.cases.case import bus_numbers

    net = load_case("ne39").net
    bus = bus_numbers(net)[int(net.load.at[3, "bus"])]
    with pytest.raises(InputError, match=f"the load at bus {bus} has a non-finite p_mw"):
        operating_point(ne39_with(nan_load))


@pytest.mark.parametrize(
    ("old", "new", "fragment"),
    [
        ("\t5\t1\t90\t30", "\t5\t1\tNaN\t30", "bus 5 has a non-finite PD (nan)"),
        ("\t5\t1\t90\t30", "\t5\t1\t90\tInf", "bus 5 has a non-finite QD (inf)"),
        ("\t2\t163\t6.54", "\t2\tNaN\t6.54", "the generator at bus 2 has a non-finite PG (nan)"),
    ],
)
def test_non_finite_matpower_bus_and_generator_data(tmp_path, monkeypatch, capsys, old, new,
                                                    fragment):
    path = case9_file(tmp_path, "nan", CASE9_M.replace(old, new))
    with pytest.raises(InputError, match=re.escape(fragment)):
        from_matpower(path, WSCC9_MACHINES)
    code, err = grac_exit(monkeypatch, capsys, "network", str(path), "--machines", WSCC9_MACHINES)
    assert_one_sentence(code, err, fragment)


# --- 6. islanding by a branch out of service ---------------------------------------------------

def test_a_branch_out_of_service_that_islands_a_machine(tmp_path, monkeypatch, capsys):
    text = CASE9_M.replace("\t8\t2\t0\t0.0625\t0\t250\t250\t250\t0\t0\t1",
                           "\t8\t2\t0\t0.0625\t0\t250\t250\t250\t0\t0\t0")
    path = case9_file(tmp_path, "island", text)
    message = "bus 2 (with the machine at bus 2) is cut off from the slack bus 1"
    with pytest.raises(InputError, match=re.escape(message)):
        operating_point(from_matpower(path, WSCC9_MACHINES))
    code, err = grac_exit(monkeypatch, capsys, "bounds", str(path), "--machines", WSCC9_MACHINES)
    assert_one_sentence(code, err, message)
    assert "EMF intervals" not in err


def pandapower_index(net, bus: int) -> int:  # noqa: ANN001
    from toolkit.cases.case import bus_numbers

    return next(index for index, number in bus_numbers(net).items() if number == bus)


def test_a_load_cut_off_by_branches_out_of_service():
    def cut_bus_7(net):  # noqa: ANN001, ANN202
        index = pandapower_index(net, 7)  # a load bus with the lines 6-7 and 7-8
        lines = net.line[(net.line.from_bus == index) | (net.line.to_bus == index)]
        assert len(lines) == 2
        net.line.loc[lines.index, "in_service"] = False

    with pytest.raises(InputError, match=r"2 islands and bus 7 is cut off from the slack bus"):
        operating_point(ne39_with(cut_bus_7))


def test_a_machine_transformer_out_of_service_islands_the_machine():
    def open_trafo(net):  # noqa: ANN001, ANN202
        net.trafo.loc[0, "in_service"] = False  # 2-30, the machine at bus 30

    with pytest.raises(InputError, match=r"bus 30 \(with the machine at bus 30\) is cut off"):
        operating_point(ne39_with(open_trafo))


# --- 7. every reactance negative -----------------------------------------------------------------

def test_all_negative_reactances_are_rejected(tmp_path, monkeypatch, capsys):
    path = case9_file(tmp_path, "negative", negate_reactances(CASE9_M))
    code, err = grac_exit(monkeypatch, capsys, "network", str(path), "--machines", WSCC9_MACHINES)
    assert_one_sentence(code, err, "every in-service branch has a reactance x <= 0")


def test_a_single_negative_reactance_is_a_series_capacitor_and_solves():
    def capacitor(net):  # noqa: ANN001, ANN202
        net.line.loc[3, "x_ohm_per_km"] *= -0.1

    op = operating_point(ne39_with(capacitor))
    assert np.all(np.isfinite(op.E)) and np.all(np.isfinite(op.reduced.Y))


# --- 5. one machine: the interconnection term is constant ----------------------------------------

@pytest.fixture(scope="module")
def one_machine_op(tmp_path_factory):
    folder = tmp_path_factory.mktemp("one")
    path = folder / "one.m"
    path.write_text(ONE_MACHINE_M)
    header, first = (files("toolkit.cases") / "data" / "wscc9_machines.csv").read_text() \
        .splitlines()[:2]
    machines = folder / "one.csv"
    machines.write_text(f"{header}\n{first}\n")
    return operating_point(from_matpower(path, str(machines), damping_pu=1.0))


def test_one_machine_with_a_fixed_emf_has_a_zero_bound(one_machine_op):
    from toolkit.bounds.problem import bound_problem
    from toolkit.bounds.report import machine_bounds

    (record,) = machine_bounds(bound_problem(one_machine_op))
    assert record["C_exact"] == 0.0 and record["C_paper"] == 0.0
    assert record["verified"], record["reason"]
    (regional,) = machine_bounds(bound_problem(one_machine_op), theta_deg=30.0)
    assert regional["verified"], regional["reason"]


def test_one_machine_with_an_emf_band_has_the_closed_form_bound(one_machine_op):
    from toolkit.bounds.problem import bound_problem
    from toolkit.bounds.report import machine_bounds

    (record,) = machine_bounds(bound_problem(one_machine_op, emf_band=0.1))
    g, e = float(one_machine_op.reduced.G[0, 0]), float(one_machine_op.E[0])
    # P_e = E^2 G_11 with E in [0.9 E_r, 1.1 E_r]: sup |P_e^r - P_e| = G_11 E_r^2 (1.1^2 - 1)
    assert record["C_exact"] == pytest.approx(g * e**2 * (1.1**2 - 1), rel=1e-12)
    assert record["C_paper"] == pytest.approx(g * e**2 * (1.1**2 - 0.9**2), rel=1e-12)
    assert record["verified"], record["reason"]


def test_one_machine_bounds_through_the_cli(tmp_path):
    import json

    from typer.testing import CliRunner

    from toolkit.cli.main import app

    path = tmp_path / "one.m"
    path.write_text(ONE_MACHINE_M)
    header, first = (files("toolkit.cases") / "data" / "wscc9_machines.csv").read_text() \
        .splitlines()[:2]
    machines = tmp_path / "one.csv"
    machines.write_text(f"{header}\n{first}\n")
    result = CliRunner().invoke(app, ["bounds", str(path), "--machines", str(machines),
                                      "--damping", "1", "--json"])
    assert result.exit_code == 0, result.output
    (m,) = json.loads(result.stdout)["machines"]
    assert m["verified"] is True and m["C_exact"] == 0.0


def test_smib_has_its_coupled_bound():
    from toolkit.bounds.problem import bound_problem
    from toolkit.bounds.report import machine_bounds

    (record,) = machine_bounds(bound_problem(operating_point(load_case("smib"))))
    assert record["verified"] and 0 < record["C_exact"] < record["C_paper"]


# --- 2. overflowing gain options, 4. non-finite options --------------------------------------

@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("gains", "ne39", "--d-range", "0", "1e308"), "--d-range must lie within +-1e+06 pu"),
        (("gains", "ne39", "--d-range", "0", "1", "--k-max", "1e308"),
         "--k-max must lie in [1e-06, 1e+06] pu"),
        (("gains", "ne39", "--d-range", "0", "1", "--k-max", "1e-300"), "--k-max must lie in"),
        (("gains", "ne39", "--d-range", "0", "1", "--k-max", "nan"), "--k-max must lie in"),
        (("gains", "ne39", "--d-range", "nan", "1"), "--d-range must be two finite numbers"),
        (("gains", "ne39", "--d-range", "-inf", "1"), "--d-range must be two finite numbers"),
        (("gains", "ne39", "--d-range", "0", "1", "--damping", "nan"), "damping must be a finite"),
        (("eig", "ne39", "--c-hat", "nan"), "--c-hat must be a finite number >= 0"),
        (("eig", "ne39", "--control", "adaptive", "--c-hat", "inf"), "--c-hat must be a finite"),
        (("eig", "ne39", "--control", "adaptive", "--eta", "nan"), "--eta must be a finite"),
        (("eig", "ne39", "--c-hat", "1"), "--c-hat and --eta go with --control adaptive"),
        (("eig", "ne39", "--damping", "inf"), "damping must be a finite"),
        (("simulate", "ne39", "--scenario", "d1", "--control", "none", "--dt", "nan"), "--dt"),
        (("simulate", "ne39", "--scenario", "d1", "--control", "none", "--t-end", "inf"),
         "--t-end"),
        (("simulate", "ne39", "--control", "none", "--fault-bus", "2", "--fault-at", "nan",
          "--clear-at", "0.2"), "fault time"),
        (("simulate", "ne39", "--control", "none", "--fault-bus", "2", "--fault-at", "0.1",
          "--clear-at", "inf"), "must be a finite time after the fault time"),
        (("simulate", "ne39", "--control", "none", "--fault-bus", "2", "--fault-at", "0.1",
          "--clear-at", "0.2", "--fault-impedance", "nanj"), "--fault-impedance must be finite"),
        (("sensitivity", "ne39", "--scenario", "d1", "--t-end", "nan"), "--t-end"),
        (("sensitivity", "ne39", "--scenario", "d1", "--damping", "nan"), "damping must be"),
        (("bounds", "ne39", "--theta", "nan"), "--theta"),
        (("bounds", "ne39", "--emf-band", "nan"), "--emf-band"),
        (("bounds", "ne39", "--damping", "-inf"), "damping must be a finite"),
    ],
)
def test_non_finite_and_overflowing_options_are_one_sentence(args, fragment, monkeypatch,
                                                             capsys):
    code, err = grac_exit(monkeypatch, capsys, *args)
    assert_one_sentence(code, err, fragment)


def test_gain_problem_rejects_overflowing_values_without_naming_flags():
    from toolkit.gains.region import gain_problem

    case = load_case("ne39")
    for d_range, k_max, fragment in [((0.0, 1e308), 1.0, "within +-1e+06 pu"),
                                     ((0.0, 1.0), 1e308, "gain bound k_max must lie in"),
                                     ((0.0, 1.0), 1e-300, "gain bound k_max must lie in")]:
        with pytest.raises(InputError, match=re.escape(fragment)) as error:
            gain_problem(case, d_range, k_max)
        assert "--" not in str(error.value)


def test_gains_at_the_limits_of_the_accepted_range_are_finite():
    from toolkit.gains.region import gain_problem
    from toolkit.gains.report import gain_report

    case = load_case("ne39")
    for record in gain_report(gain_problem(case, (0.0, 1e6), 1e6)):
        assert record["verified"] and 0 < record["alpha"] < record["alpha_cap"]
    for record in gain_report(gain_problem(case, (-0.5, 0.5), 1e-6)):
        assert np.isfinite(record["alpha_float"])
    # a huge deviation with small gains: no admissible gain, said so
    (first, *_) = gain_report(gain_problem(case, (0.0, 1e6), 1.0))
    assert not first["verified"] and "no gains within the gain bound" in first["reason"]


def test_linearise_rejects_a_non_finite_frozen_gain(smib_op):
    from toolkit.linear import linearise

    with pytest.raises(InputError, match="C_hat must be a finite number >= 0") as error:
        linearise(smib_op, "adaptive", c_hat=float("nan"))
    assert "--" not in str(error.value)
    with pytest.raises(InputError, match="smoothing level eta must be a finite"):
        linearise(smib_op, "adaptive", eta=float("inf"))


# --- 8. unbounded sample counts ------------------------------------------------------------------

@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("simulate", "ne39", "--scenario", "d1", "--control", "none", "--dt", "1e-9"),
         "--t-end 20 s with --dt 1e-09 s needs 20,000,000,001 samples, more than the limit of "
         "1,000,000"),
        (("simulate", "ne39", "--scenario", "d1", "--control", "none", "--t-end", "1e300"),
         "more than the limit of 1,000,000"),
        (("simulate", "ne39", "--scenario", "d1", "--control", "primitive", "--t-end", "5000"),
         "the primitive control's fixed step 0.001 s needs 5,000,001 samples"),
        (("sensitivity", "ne39", "--scenario", "d1", "--t-end", "1e9"),
         "needs 100,000,000,001 samples, more than the limit"),
    ],
)
def test_too_many_samples_are_refused_before_anything_is_allocated(args, fragment, monkeypatch,
                                                                   capsys):
    code, err = grac_exit(monkeypatch, capsys, *args)
    assert_one_sentence(code, err, fragment)


def test_the_library_refuses_too_many_samples(smib_op):
    from toolkit.model.closed_loop import closed_loop
    from toolkit.simulation.integrate import MAX_SAMPLES, Simulator, check_sample_count

    assert check_sample_count(20.0, 0.01) == 2001
    with pytest.raises(InputError, match="more than the limit") as error:
        check_sample_count(20.0, 20.0 / MAX_SAMPLES / 2)
    assert "--" not in str(error.value)
    loop = closed_loop(smib_op, control="none")
    with pytest.raises(InputError, match="the sample step dt = 1e-09 s needs"):
        Simulator(loop, smib_op.case.scenario("f1"), t_end=20.0, dt=1e-9)
    with pytest.raises(InputError, match="end time t_end must be a finite"):
        Simulator(loop, smib_op.case.scenario("f1"), t_end=float("nan"))


def test_sensitivities_refuse_an_oversized_jacobian(smib_op, monkeypatch):
    import toolkit.simulation.sensitivity as sensitivity_module
    from toolkit.model.closed_loop import closed_loop
    from toolkit.simulation.integrate import Simulator

    sim = Simulator(closed_loop(smib_op, control="adaptive"), smib_op.case.scenario("f1"),
                    t_end=1.0)
    monkeypatch.setattr(sensitivity_module, "MAX_JACOBIAN_ENTRIES", 100)
    with pytest.raises(InputError, match="Jacobian entries, more than the limit of 100"):
        sensitivity_module.sensitivities(sim, "k1,k2")


# --- 9. atomic output files ----------------------------------------------------------------------

def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


class _FailingWriter:
    """A csv writer that writes two rows, then half a row, then fails like a full disk."""

    def __init__(self, handle) -> None:  # noqa: ANN001
        self.handle, self.rows = handle, 0

    def writerow(self, row) -> None:  # noqa: ANN001
        self.rows += 1
        if self.rows > 2:
            self.handle.write(",".join(row[: len(row) // 2]))
            raise OSError(errno.ENOSPC, "No space left on device")
        self.handle.write(",".join(map(str, row)) + "\n")


def _small_trajectory():  # noqa: ANN202
    from toolkit.simulation.trajectory import Trajectory

    t = np.linspace(0.0, 1.0, 11)
    ones = np.ones((t.size, 2))
    return Trajectory(t=t, buses=(1, 2), delta=ones, omega=0 * ones, pm=ones, states={},
                      algebraic={}, quadratures={}, events=(), model="classical",
                      control="none", reference_bus=1, pm0=np.ones(2),
                      dynamic=np.array([True, True]))


def test_trajectory_csv_is_atomic(tmp_path, monkeypatch):
    import toolkit.simulation.trajectory as trajectory_module

    out = tmp_path / "run.csv"
    out.write_text("old,content\n")
    monkeypatch.setattr(trajectory_module.csv, "writer", _FailingWriter)
    with pytest.raises(InputError, match="No space left on device"):
        _small_trajectory().to_csv(out)
    assert out.read_text() == "old,content\n"
    assert leftovers(tmp_path) == []
    monkeypatch.undo()
    _small_trajectory().to_csv(out)
    assert trajectory_module.read_csv(out)["t"].size == 11 and leftovers(tmp_path) == []


def test_simulate_out_is_atomic_through_the_cli(tmp_path, monkeypatch, capsys):
    import toolkit.simulation.trajectory as trajectory_module

    out = tmp_path / "run.csv"
    out.write_text("old,content\n")
    monkeypatch.setattr(trajectory_module.csv, "writer", _FailingWriter)
    code, err = grac_exit(monkeypatch, capsys, "simulate", "smib", "--scenario", "f1",
                          "--control", "none", "--t-end", "1", "--out", str(out))
    assert_one_sentence(code, err, "No space left on device")
    assert out.read_text() == "old,content\n" and leftovers(tmp_path) == []


def test_figures_are_written_atomically(tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from toolkit.simulation.figures import plot_trajectory

    png = tmp_path / "run.png"
    png.write_bytes(b"old")
    original = Figure.savefig

    def half_then_fail(self, fname, **kwargs):  # noqa: ANN001, ANN202
        assert kwargs.get("format") == "png"  # the temporary path has no image suffix
        Path(fname).write_bytes(b"\x89PNG half")
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(Figure, "savefig", half_then_fail)
    with pytest.raises(InputError, match="Input/output error"):
        plot_trajectory(_small_trajectory(), png)
    assert png.read_bytes() == b"old" and leftovers(tmp_path) == []
    monkeypatch.setattr(Figure, "savefig", original)
    plot_trajectory(_small_trajectory(), png)
    assert png.read_bytes().startswith(b"\x89PNG") and leftovers(tmp_path) == []


def test_state_space_export_is_atomic(tmp_path, monkeypatch):
    import control

    from toolkit.modal.export import export_state_space, load_state_space

    system = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], states=["x"], inputs=["u"],
                        outputs=["y"])
    for name in ("model.npz", "model.mat"):
        target = tmp_path / name
        export_state_space(system, target)
        assert load_state_space(target).A[0, 0] == -1.0
        assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(name)) == [name]
    before = (tmp_path / "model.npz").read_bytes()

    def fail(handle, **_):  # noqa: ANN001, ANN202
        handle.write(b"PK half")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(np, "savez", fail)
    with pytest.raises(InputError, match="No space left"):
        export_state_space(system, tmp_path / "model.npz")
    assert (tmp_path / "model.npz").read_bytes() == before and leftovers(tmp_path) == []


def test_proofs_report_is_atomic(tmp_path, monkeypatch, capsys):
    import toolkit.cli.proofs as proofs_module

    monkeypatch.setattr(proofs_module, "cached_results", lambda **_: [], raising=False)
    report = tmp_path / "proofs.md"
    report.write_text("old report\n")
    real_write_text = Path.write_text

    def half_then_fail(self, text, *args, **kwargs):  # noqa: ANN001, ANN202
        if self.name.endswith(".tmp"):
            real_write_text(self, text[: len(text) // 2], *args, **kwargs)
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_write_text(self, text, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", half_then_fail)
    code, err = grac_exit(monkeypatch, capsys, "proofs", "--report", str(report))
    assert_one_sentence(code, err, "No space left on device")
    assert report.read_text() == "old report\n" and leftovers(tmp_path) == []
