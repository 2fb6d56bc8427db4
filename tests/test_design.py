"""``grac design``: gradients against central differences, certificates, honest failures, inputs.

Kept fast: the designs here take a few SLSQP iterations on shared values (the benchmark,
``benchmarks/design.py``, runs the real ones).
"""

from __future__ import annotations

import json
import sys
from dataclasses import replace

import numpy as np
import pytest
from typer.testing import CliRunner

from toolkit.cases import load_case
from toolkit.certificates.build import CertifyOptions, certify
from toolkit.certificates.verification import read_any_certificate, verify
from toolkit.cli.main import app, run
from toolkit.design.baselines import round_values
from toolkit.design.design import design
from toolkit.design.problem import DesignOptions, DesignProblem
from toolkit.design.schema import read_design
from toolkit.design.variables import DesignSpace, group_labels, parse_gain_box
from toolkit.errors import InputError

runner = CliRunner()

#: a design quick enough for a test: shared values, a couple of iterations
QUICK = DesignOptions(groups="all", starts=2, screen_iterations=1, iterations=3)
SUMMARY_KEYS = ["case", "objective", "machines", "objective_default", "objective_designed",
                "held_out_default", "held_out_designed", "certificate", "certificate_holds"]


def _fourth_order(f, x, direction, h):
    values = {s: f(x + s * h * direction) for s in (-2, -1, 1, 2)}
    return (-values[2] + 8 * values[1] - 8 * values[-1] + values[-2]) / (12 * h)


@pytest.mark.parametrize("objective", ["effort", "cct"])
def test_gradient_matches_central_differences(ne39_op, objective):
    """The design problem's gradient (adjoint, through the log-variables and the groups) against
    fourth-order central differences, to 1e-5 relative, at a point that is not the defaults.

    ``effort`` is a quadrature of the design model; ``cct`` the smooth maximum of a stressed
    run's sampled swing. Tight tolerances (rtol 1e-11, atol 1e-13) keep the run-to-run noise of
    the objective near 1e-9 relative, so that a step of 5e-3 in log-space is near the balance of
    truncation and noise.
    """
    options = DesignOptions(objective=objective, groups="30,31,32,33,34;35,36,37,38,39",
                            t_end=3.0, rtol=1e-11, atol=1e-13, stress_duration=0.2,
                            max_excess=1e-2)
    case = ne39_op.case
    problem = DesignProblem(case, ne39_op, ["d1"], options)
    rng = np.random.default_rng(7)
    x = problem.space.pack(problem.start) + rng.uniform(-0.3, 0.3, problem.space.size)
    x = np.clip(x, [b[0] for b in problem.space.bounds()], [b[1] for b in problem.space.bounds()])
    grad, jac = problem.gradient(x)
    assert grad.shape == (problem.space.size,) and np.any(grad != 0)
    h = 5e-3
    directions = [rng.normal(size=problem.space.size), np.eye(problem.space.size)[2]]
    for direction in directions:
        fd = _fourth_order(lambda y: problem.evaluate(y).objective, x, direction, h)
        exact = float(grad @ direction)
        assert abs(exact - fd) <= 1e-5 * abs(fd), (exact, fd)
        # the clipping constraint (its quadrature) and the admissible-region margins
        fd_c = _fourth_order(lambda y: problem.evaluate(y).constraints, x, direction, h)
        exact_c = jac @ direction
        scale = np.maximum(np.abs(fd_c), 1e-8 * np.max(np.abs(fd_c)))
        assert np.all(np.abs(exact_c - fd_c) <= 1e-5 * scale), (exact_c, fd_c)


def test_a_design_is_certified_and_the_certificate_verifies(tmp_path, obligations):
    case = load_case("ne39")
    result = design(case, ["d1", "d2"], QUICK, held_out=False, modes=False,
                    obligations=obligations)
    file = result.file
    # the optimiser's result was checked before use
    assert file.checks.passed and file.checks.objective_agrees
    assert file.optimisation.final.feasible
    # C_max above every machine's bound: the certificate holds, by the trusted base
    assert all(m.C_max > m.C_bound for m in file.machines)
    assert file.certificate_holds and result.certificate.holds and result.certificate.claimed
    path = tmp_path / "cert.json"
    from toolkit.verifier.schema import dump_certificate

    path.write_text(dump_certificate(result.certificate.certificate), encoding="utf-8")
    checked = verify(read_any_certificate(path), case)
    assert checked.holds, checked.failures[:3]
    assert checked.members == ("d1", "d2")
    # the file round-trips through its schema and carries the contract's summary
    design_path = tmp_path / "design.json"
    design_path.write_text(file.model_dump_json(), encoding="utf-8")
    again = read_design(design_path)
    assert list(again.summary()) == SUMMARY_KEYS
    assert [m.bus for m in again.machines] == list(case.buses)
    # the designed values are what the certificate certifies, machine by machine
    member = result.certificate.certificate.members[0].certificate
    for m, entry in zip(file.machines, member.machines, strict=True):
        assert (float(entry.k1), float(entry.k2), float(entry.epsilon), float(entry.beta),
                float(entry.C_max)) == (m.k1, m.k2, m.epsilon, m.beta, m.C_max)
    # every controller was evaluated on the design scenarios, in the applied loop
    names = [e.name for e in file.evaluation]
    assert names == ["default", "paper's rule", "designed"]
    assert file.objective_default == pytest.approx(
        sum(r.effort for r in file.evaluation[0].design))
    # the design model's objective improved on the defaults' (its reference value 1)
    assert file.checks.objective < 1.0


def test_a_failing_certificate_is_reported_as_failing(tmp_path, obligations):
    """An authority of one rating is below every ne39 bound C_i (11.6 to 22.7 pu): the design
    keeps C_max at the rating, and its certificate fails, says so and exits 1 (the
    ``obligations`` fixture fills the session's proof cache the command reads)."""
    out, cert = tmp_path / "d.json", tmp_path / "c.json"
    result = runner.invoke(app, ["design", "ne39", "--c-max-fraction", "1", "--groups", "all",
                                 "--starts", "1", "--iterations", "2", "--no-held-out",
                                 "--out", str(out), "--certificate", str(cert), "--json"])
    assert result.exit_code != 0
    summary = json.loads(result.stdout)
    assert list(summary) == SUMMARY_KEYS
    assert summary["certificate_holds"] is False
    assert [m["C_max"] for m in summary["machines"]] == [10.0] * 10
    file = read_design(out)
    assert file.certificate_holds is False and not file.certificate.holds
    assert any("C_max" in line for line in file.certificate.failures)
    assert file.options["certifiable_c_max"] is False
    assert not verify(read_any_certificate(cert)).holds


def test_per_machine_gains_and_smoothing_are_certified_and_bound_to_the_case(ne39_op,
                                                                            obligations):
    case = ne39_op.case
    n = 10
    k1 = tuple(0.5 + 0.1 * k for k in range(n))
    k2 = tuple(1.0 + 0.05 * k for k in range(n))
    epsilon = tuple(0.05 + 0.01 * k for k in range(n))
    beta = tuple(0.1 + 0.02 * k for k in range(n))
    options = CertifyOptions(scenario="d1", gains=(k1, k2), epsilon=epsilon, beta=beta,
                             c_max=25.0)
    cert = certify(case, options, obligations=obligations)
    assert [float(m.k1) for m in cert.machines] == list(k1)
    assert [float(m.epsilon) for m in cert.machines] == list(epsilon)
    assert [float(m.beta) for m in cert.machines] == list(beta)
    assert cert.options.gains == "given per machine"
    assert cert.holds
    assert verify(cert, case).holds  # the fault-on state re-simulated with per-machine constants
    with pytest.raises(InputError, match="one per controlled machine"):
        certify(case, replace(options, gains=(k1[:3], k2)), obligations=obligations)
    with pytest.raises(InputError, match="epsilon"):
        certify(case, replace(options, epsilon=(0.1, 0.2)), obligations=obligations)
    old = certify(case, CertifyOptions(scenario="d1", gains=(1.0, 1.0)), obligations=obligations)
    assert old.options.gains == "given"


def test_variables_groups_bounds_and_rounding():
    assert parse_gain_box("k1=0.1:5, epsilon=0.2") == {"k1": (0.1, 5.0), "epsilon": (0.2, 0.2)}
    labels, names = group_labels((30, 31, 32), "30,32")
    assert labels == (0, 1, 0) and names == ("30+32", "31")
    lo = {n: np.full(3, 0.1) for n in ("k1", "k2")}
    hi = {"k1": np.full(3, 10.0), "k2": np.full(3, 0.1)}
    space = DesignSpace.build((30, 31, 32), (labels, names),
                              {n: (lo[n], hi[n]) for n in ("k1", "k2")})
    assert space.names() == ["k1@30+32", "k1@31"]  # k2 is fixed by its bounds
    values = space.unpack(np.log([2.0, 3.0]))
    assert values["k1"].tolist() == pytest.approx([2.0, 3.0, 2.0])
    grad = space.chain({"k1": np.array([1.0, 10.0, 100.0]), "k2": np.zeros(3)}, values)
    assert grad == pytest.approx([2.0 * 101.0, 3.0 * 10.0])  # d/dlog v = v dJ/dv, summed
    rounded = round_values({"c_max": np.array([12.34567, 19.99999])},
                           {"c_max": np.array([12.3, 12.0])}, {"c_max": np.array([20.0, 19.99999])})
    assert rounded["c_max"].tolist() == [12.35, 19.99]  # up, or down where up leaves the box
    with pytest.raises(InputError, match="no admissible value"):
        DesignSpace.build((30, 31), ((0, 0), ("all",)),
                          {"c_max": (np.array([1.0, 5.0]), np.array([2.0, 6.0]))})


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--objective", "speed"], "--objective must be one of"),
        (["--gain-box", "k1=0:1"], "must be finite and > 0"),
        (["--gain-box", "k1=2:1"], "inverted"),
        (["--gain-box", "gamma=1"], "NAME one of"),
        (["--groups", "30,99"], "not a controlled machine"),
        (["--scenarios", "d9"], "no scenario"),
        (["--scenarios", "d1,d1"], "listed twice"),
        (["--c-max-fraction", "0"], "--c-max-fraction must be > 0"),
        (["--out", "same.json", "--certificate", "same.json"], "two different files"),
        (["--out", "/nonexistent-folder/d.json"], "does not exist"),
    ],
)
def test_bad_input_is_one_sentence_with_exit_code_2(args, message, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["grac", "design", "ne39", *args])
    with pytest.raises(SystemExit) as exit_:
        run()
    err = capsys.readouterr().err
    assert exit_.value.code == 2, err
    assert message in err
    assert "Traceback" not in err
    assert err.strip().count("\n") == 0


def test_evaluation_in_forked_workers_equals_the_serial_one(ne39_op):
    from toolkit.design.baselines import default_controller
    from toolkit.design.evaluate import DESIGN_MODEL, run_metrics

    spec = default_controller()
    serial = run_metrics(ne39_op, [spec], ["d1", "d2"], DESIGN_MODEL, t_end=2.0)["default"]
    forked = run_metrics(ne39_op, [spec], ["d1", "d2"], DESIGN_MODEL, t_end=2.0,
                         workers=2)["default"]
    assert [r.scenario for r in forked] == ["d1", "d2"]
    assert forked == serial
