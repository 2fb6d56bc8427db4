"""``design``: optimise the controller on scenarios, certify it, check it, evaluate it honestly.

The steps (each in its own module):

1. the scenario sets: the design scenarios and the study's held-out contingencies
   (:mod:`toolkit.design.scenarios`);
2. the certificate's needs: the bounds ``C_i`` on the design scenarios' networks and the
   admissible region (:mod:`toolkit.design.constraints`);
3. the problem and its gradient-based multi-start (:mod:`toolkit.design.problem`,
   :mod:`toolkit.design.optimise`), in two stages: every machine sharing its values (five
   variables: a multi-start from the defaults, low and high gains and random points is cheap
   there), then the grouping asked for (one group per machine by default) from that optimum.
   Both optima are candidates; the one chosen is the better in the **applied loop** on the
   design scenarios (the loop the design is for; the design model leaves out the anti-windup
   rule, and a per-machine optimum of the design model can rely on the wind-up it does not
   have), so the choice uses the design scenarios only;
4. the final values rounded to four significant digits (``C_max`` up) and checked a
   posteriori: the design model integrated again at a tight tolerance (the objective must agree,
   the constraints must hold) and the values inside their bounds;
5. the certificate on the design scenarios, verified by the trusted base and compared with the
   case (:mod:`toolkit.design.certificate`);
6. the honest evaluation: the default constants, the paper's rule and the design in the applied
   loop (P_m limits and anti-windup on) on the design and the held-out scenarios, the design
   model on the design scenarios, and with ``clearing_times`` (always for ``cct``) the critical
   clearing times with the tuned stabiliser as well (:mod:`toolkit.design.evaluate`,
   :mod:`toolkit.design.baselines`);
7. the modes of the open loop, the stabiliser, the default and the designed loop
   (:mod:`toolkit.design.stabiliser`).

Objectives over a set: ``effort`` the total effort (pu^2 s), ``swing`` the largest swing (rad),
``cct`` the smallest critical clearing time (s; larger is better).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from toolkit.cases.case import Case
from toolkit.design.baselines import (
    ControllerSpec,
    default_controller,
    designed_controller,
    paper_rule,
    round_values,
)
from toolkit.design.certificate import DesignCertificate, certify_design
from toolkit.design.constraints import admissible_margins, certificate_needs
from toolkit.design.evaluate import APPLIED, DESIGN_MODEL, aggregate, clearing_times, run_metrics
from toolkit.design.optimise import OptimisationResult, multistart
from toolkit.design.problem import DesignOptions, DesignProblem, check_options
from toolkit.design.scenarios import ScenarioSet, scenario_set
from toolkit.design.schema import (
    SCHEMA_NAME,
    SCHEMA_VERSION,
    CandidateReport,
    CertificateReport,
    Checks,
    ControllerEvaluation,
    DesignFile,
    LoopModesReport,
    MachineDesign,
    OptimisationReport,
    Run,
    StabiliserReport,
    StartReport,
)
from toolkit.design.stabiliser import loop_modes, tune_stabiliser
from toolkit.design.variables import VARIABLES, group_labels

__all__ = ["RTOL_TIGHT", "DesignResult", "design"]

RTOL_TIGHT = 1e-9
"""Tolerance of the a posteriori integration of the final values."""
AGREEMENT = 1e-3
"""Largest relative difference between the objective at the optimisation's tolerance and at
:data:`RTOL_TIGHT` for the check to pass."""

Progress = Callable[[str], None]


@dataclass(frozen=True)
class DesignResult:
    """Everything a design produced.

    Attributes
    ----------
    file : DesignFile
        The design file's content (:mod:`toolkit.design.schema`).
    values : dict of str to numpy.ndarray
        The designed values per machine (rounded).
    certificate : DesignCertificate
        The certificate and its verification.
    problem : DesignProblem
        The problem (its runs can be reused, e.g. by the Pareto sweep).
    optimisation : OptimisationResult
        The multi-start's outcome.
    scenarios : ScenarioSet
        The design and held-out scenarios.
    seconds : dict of str to float
        Wall time of each step, s.
    """

    file: DesignFile
    values: dict[str, np.ndarray]
    certificate: DesignCertificate
    problem: DesignProblem
    optimisation: OptimisationResult
    scenarios: ScenarioSet
    seconds: dict[str, float]


def _start(r) -> StartReport:  # noqa: ANN001 - LocalResult
    objective = r.objective if math.isfinite(r.objective) else None
    return StartReport(start=r.start, objective=objective, status=r.status, message=r.message,
                       iterations=r.iterations, violation=r.violation, feasible=r.feasible,
                       converged=r.converged)


def _runs(metrics) -> list[Run]:  # noqa: ANN001 - list of RunMetrics
    return [Run(**m.as_json()) for m in metrics]


def _finite(value: float) -> float | None:
    return float(value) if value is not None and math.isfinite(value) else None


def _objective(name: str, metrics, ccts) -> float | None:  # noqa: ANN001
    if name == "cct":
        return _finite(min(ccts)) if ccts else None
    return _finite(aggregate(metrics, name)) if metrics else None


@dataclass(frozen=True)
class _Candidate:
    stage: str
    variables: int
    values: dict
    model: float
    applied: float
    run: object
    evaluations: int
    gradients: int
    failures: int


def _applied_score(problem: DesignProblem, values: dict[str, np.ndarray]) -> float:
    """The problem's objective with the applied loop's runs (limits and anti-windup on)."""
    from toolkit.design.scenarios import stressed

    options, op = problem.options, problem.op
    spec = designed_controller(values)
    limits = {"pm_min": options.pm_min, "pm_max_ratio": options.pm_max_ratio}
    wE, wS, wT = problem.weights
    rE, rS, rT = problem.references
    score = 0.0
    if wE or wS:
        runs = run_metrics(op, [spec], problem.scenarios, APPLIED, options.t_end, options.dt,
                           **limits)[spec.name]
        score += wE * sum(r.effort for r in runs) / rE + wS * max(r.swing for r in runs) / rS
    if wT:
        names = [stressed(c, options.stress_duration).name for c in problem.contingencies]
        runs = run_metrics(op, [spec], names, APPLIED, options.t_end, options.dt,
                           **limits)[spec.name]
        score += wT * max(r.swing for r in runs) / rT
    return float(score) if math.isfinite(score) else math.inf


def _optimise(case: Case, op, sets: ScenarioSet, options: DesignOptions,  # noqa: ANN001
              needs, say: Progress) -> tuple[DesignProblem, OptimisationResult,  # noqa: ANN001
                                             list[_Candidate], _Candidate]:
    """The two stages of step 3 and the choice between their optima (module docstring)."""
    shared = DesignProblem(case, op, sets.design, replace(options, groups="all"), needs)
    say(shared.describe())
    first = multistart(shared, options.starts, options.screen_iterations,
                       max(20, options.iterations // 2), options.seed)
    stages = [("shared values", shared, first)]
    if options.groups != "all":
        main = DesignProblem(case, op, sets.design, options, needs, reference=shared)
        say(main.describe())
        start = main.space.pack(main.space.clip(shared.space.unpack(first.best.x)))
        second = multistart(main, 1, 0, options.iterations, options.seed,
                            points=[("shared values", start)])
        stages.append(("per group" if options.groups != "each" else "per machine", main,
                       second))
    main_problem = stages[-1][1]
    candidates = []
    for label, prob, res in stages:
        raw = main_problem.space.clip(prob.space.unpack(res.best.x))
        values = round_values(raw, main_problem.space.lower, main_problem.space.upper)
        model = main_problem.evaluate_values(values).objective
        applied = _applied_score(main_problem, values)
        candidates.append(_Candidate(label, prob.space.size, values, model, applied, res.best,
                                     res.evaluations, res.gradients, res.failures))
        say(f"{label}: SLSQP from {res.best.start!r}, status {res.best.status} "
            f"({res.best.message}); objective {model:.5g} in the design model, {applied:.5g} "
            "in the applied loop")
    chosen = min(candidates, key=lambda c: c.applied)
    return main_problem, first, candidates, chosen


def _checks(problem: DesignProblem, values: dict[str, np.ndarray], progress: Progress
            ) -> Checks:
    """The a posteriori checks of the rounded values (module docstring, step 4)."""
    options = problem.options
    ev = problem.evaluate_values(values)
    progress(f"a posteriori check at rtol {RTOL_TIGHT:g}")
    tight = DesignProblem(problem.case, problem.op, problem.scenarios,
                          replace(options, rtol=RTOL_TIGHT, atol=RTOL_TIGHT), problem.needs,
                          reference=problem)
    ev_tight = tight.evaluate_values(values)
    objective = _finite(ev.objective) if ev.failed is None else None
    objective_tight = _finite(ev_tight.objective) if ev_tight.failed is None else None
    difference = (abs(objective - objective_tight) / max(abs(objective_tight), 1e-12)
                  if objective is not None and objective_tight is not None else None)
    margins, _ = admissible_margins(values, problem.needs)
    space = problem.space
    inside = all(np.all(values[n] >= space.lower[n] * (1 - 1e-12))
                 and np.all(values[n] <= space.upper[n] * (1 + 1e-12)) for n in VARIABLES)
    agrees = difference is not None and difference <= AGREEMENT
    feasible = ev_tight.failed is None and bool(np.all(ev_tight.constraints >= 0))
    return Checks(rtol=options.rtol, rtol_tight=RTOL_TIGHT, objective=objective,
                  objective_tight=objective_tight, relative_difference=difference,
                  objective_agrees=agrees, admissible_margin_min=float(np.min(margins)),
                  within_bounds=bool(inside), passed=bool(agrees and feasible and inside))


def design(case: Case, scenarios: Sequence[str], options: DesignOptions | None = None,
           study_file: str | Path | None = None, *, certificate_path: str | Path | None = None,
           held_out: bool = True, clearing: bool | None = None, modes: bool = True,
           compare_case: bool = True, workers: int = 1, obligations: list | None = None,
           use_cache: bool = True, progress: Progress | None = None) -> DesignResult:
    """Design the controller (module docstring).

    Parameters
    ----------
    case : Case
        The case.
    scenarios : sequence of str
        The design scenarios.
    options : DesignOptions
        What to design and how.
    study_file : path, optional
        The study whose other contingencies are held out (default: N-1, a fault at each end).
    certificate_path : path, optional
        Where the certificate will be written (recorded in the design file; the caller writes).
    held_out : bool
        Evaluate on the held-out contingencies.
    clearing : bool, optional
        Compute critical clearing times (default: for the ``cct`` objective only).
    modes : bool
        Compute the loops' modes (and tune the stabiliser).
    compare_case : bool
        Compare the certificate's data with the case when verifying it.
    workers : int
        Processes for the evaluation's runs.
    obligations : list, optional
        Proof obligation statuses (when omitted, from the proof cache, or with ``use_cache``
        False from a fresh run of the proofs, when the certificate is made).
    use_cache : bool
        Whether the proof obligations may come from the proof cache.
    progress : callable, optional
        Called with a line of text at each step.

    Raises
    ------
    InputError
        For bad options or scenarios.
    DesignFailed
        When no start reaches a feasible point.
    """
    from toolkit import __version__
    from toolkit.cases.fingerprint import fingerprint
    from toolkit.network.operating_point import operating_point

    options = options or DesignOptions()
    check_options(options)
    say = progress or (lambda _text: None)
    seconds: dict[str, float] = {}
    clock = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        seconds[name] = now - clock
        clock = now

    case.M_over_D()  # one sentence when the controller's M/D does not exist
    group_labels(tuple(m.bus for m, d in zip(case.machines, case.dynamic, strict=True) if d),
                 options.groups)  # a bad grouping is one sentence before any work
    op = operating_point(case)
    sets = scenario_set(case, op, scenarios, study_file)
    needs = certificate_needs(case, sets.design, options.d_range_pu, options.theta_deg)
    lap("setup")
    say(f"design scenarios {', '.join(sets.design)}; {sets.study}")
    problem, result, candidates, chosen = _optimise(case, op, sets, options, needs, say)
    lap("optimisation")
    best = chosen.run
    values = chosen.values
    checks = _checks(problem, values, say)
    lap("checks")
    say("certifying the design on " + ", ".join(sets.design))
    if obligations is None:
        from toolkit.certificates.build import proof_obligations

        obligations = proof_obligations(use_cache=use_cache)
    cert = certify_design(case, values, sets.design, options.d_range_pu, options.theta_deg,
                          compare_case=compare_case, obligations=obligations, op=op)
    lap("certificate")
    say("certificate " + ("holds" if cert.holds else "does NOT hold")
        + " (trusted base" + (", compared with the case)" if compare_case else ")"))

    n = needs.buses.size
    specs = [default_controller(), paper_rule(op, sets.design, needs.d_lo, needs.d_hi),
             designed_controller(values)]
    limits = {"pm_min": options.pm_min, "pm_max_ratio": options.pm_max_ratio}
    say("evaluating on the design scenarios")
    applied = run_metrics(op, specs, sets.design, APPLIED, options.t_end, options.dt, **limits,
                          workers=workers)
    model = run_metrics(op, specs, sets.design, DESIGN_MODEL, options.t_end, options.dt,
                        **limits, workers=workers)
    outside = {s.name: [] for s in specs}
    if held_out and sets.held_out:
        say(f"evaluating on {len(sets.held_out)} held-out contingencies (applied loop)")
        outside = run_metrics(op, specs, sets.held_out, APPLIED, options.t_end, options.dt,
                              **limits, workers=workers)
    lap("evaluation")
    stabiliser = None
    mode_reports: list[LoopModesReport] = []
    if modes:
        say("modes and the stabiliser")
        tuning = tune_stabiliser(op)
        stabiliser = StabiliserReport(k_stab=tuning.k_stab, droop=tuning.droop,
                                      target=tuning.target, reached=tuning.reached)
        loops = [("open loop", "none", {}), (f"stabiliser (k_stab {tuning.k_stab:g})",
                                              "stabiliser", {"k_stab": tuning.k_stab})]
        for spec in (specs[0], specs[2]):
            params = spec.values(n)
            loops.append((f"{spec.name}, linear part (C_hat = 0)", "linear", params))
            loops.append((f"{spec.name}, C_hat = C_max, eta = max epsilon", "adaptive", params))
        for label, control, params in loops:
            m = loop_modes(op, control, **params)
            mode_reports.append(LoopModesReport(loop=label, **m.as_json()))
        lap("modes")
    ccts: dict[str, tuple[list[float], list[float]]] = {}
    do_clearing = options.objective == "cct" if clearing is None else clearing
    if do_clearing:
        say("critical clearing times (applied loop)")
        cct_specs = list(specs)
        if stabiliser is None:
            tuning = tune_stabiliser(op)
            stabiliser = StabiliserReport(k_stab=tuning.k_stab, droop=tuning.droop,
                                          target=tuning.target, reached=tuning.reached)
        cct_specs.append(ControllerSpec("stabiliser", "stabiliser",
                                        {"k_stab": stabiliser.k_stab},
                                        f"speed feedback, k_stab {stabiliser.k_stab:g} (tuned "
                                        f"to a damping ratio of {stabiliser.target:g})"))
        names = list(sets.design) + (list(sets.held_out) if held_out else [])
        times = clearing_times(op, cct_specs, names, sets.t_end, sets.max_duration,
                               sets.cct_tol, **limits, workers=workers)
        nd = len(sets.design)
        ccts = {name: (t[:nd], t[nd:]) for name, t in times.items()}
        specs = cct_specs
        lap("clearing times")

    objective = options.objective if options.cct_weight is None else "effort"
    evaluations = []
    for spec in specs:
        design_ccts, held_ccts = ccts.get(spec.name, (None, None))
        runs_design = applied.get(spec.name, [])
        runs_out = outside.get(spec.name, [])
        evaluations.append(ControllerEvaluation(
            name=spec.name, note=spec.note, design=_runs(runs_design), held_out=_runs(runs_out),
            design_model=_runs(model.get(spec.name, [])),
            objective_design=_objective(objective, runs_design, design_ccts)
            if runs_design or design_ccts else None,
            objective_held_out=_objective(objective, runs_out, held_ccts)
            if runs_out or held_ccts else None,
            cct_design=design_ccts, cct_held_out=held_ccts))
    by_name = {e.name: e for e in evaluations}
    opt = OptimisationReport(
        method="SLSQP (scipy), adjoint gradients (CVODES), multi-start in two stages",
        variables=problem.space.names(), problem=problem.describe(),
        screens=[_start(s) for s in result.screens],
        candidates=[CandidateReport(stage=c.stage, variables=c.variables,
                                    objective_model=_finite(c.model),
                                    objective_applied=_finite(c.applied), run=_start(c.run))
                    for c in candidates],
        chosen=chosen.stage, final=_start(best),
        evaluations=sum(c.evaluations for c in candidates),
        gradients=sum(c.gradients for c in candidates),
        failures=sum(c.failures for c in candidates), seconds=seconds["optimisation"])
    labels, names = problem.space.labels, problem.space.group_names
    machines = [MachineDesign(bus=int(b), group=names[labels[k]], k1=float(values["k1"][k]),
                              k2=float(values["k2"][k]), epsilon=float(values["epsilon"][k]),
                              beta=float(values["beta"][k]), C_max=float(values["c_max"][k]),
                              C_bound=float(needs.C[k]))
                for k, b in enumerate(needs.buses)]
    settings = {
        "groups": options.groups, "box": {k: list(v) for k, v in problem_box(problem).items()},
        "c_max_fraction": options.c_max_fraction, "d_range_pu": list(options.d_range_pu),
        "theta_deg": options.theta_deg, "t_end": options.t_end, "dt": options.dt,
        "stress_duration": options.stress_duration, "rtol": options.rtol,
        "starts": options.starts, "screen_iterations": options.screen_iterations,
        "iterations": options.iterations, "seed": options.seed, "pm_min": options.pm_min,
        "pm_max_ratio": options.pm_max_ratio, "max_excess": options.max_excess,
        "workers": workers, "certifiable_c_max": problem.certifiable,
    }
    file = DesignFile(
        schema_name=SCHEMA_NAME, version=SCHEMA_VERSION, toolkit_version=__version__,
        case=case.name, fingerprint=fingerprint(case), objective=options.objective,
        cct_weight=options.cct_weight, scenarios=list(sets.design),
        held_out=list(sets.held_out), study=sets.study, options=settings, machines=machines,
        optimisation=opt, checks=checks, evaluation=evaluations,
        cct_max_duration=sets.max_duration if ccts else None, modes=mode_reports,
        stabiliser=stabiliser,
        certificate=CertificateReport(
            path=None if certificate_path is None else str(certificate_path),
            claimed=cert.claimed, holds=cert.holds, failures=list(cert.failures[:20]),
            members=list(cert.members), compared_with_case=cert.compared_with_case),
        objective_default=by_name["default"].objective_design,
        objective_designed=by_name["designed"].objective_design,
        held_out_default=by_name["default"].objective_held_out,
        held_out_designed=by_name["designed"].objective_held_out,
        certificate_holds=cert.holds,
    )
    return DesignResult(file, values, cert, problem, result, sets, seconds)


def problem_box(problem: DesignProblem) -> dict[str, tuple[float, float]]:
    """The bounds of every variable as (smallest lower, largest upper) over the machines."""
    space = problem.space
    return {name: (float(np.min(space.lower[name])), float(np.max(space.upper[name])))
            for name in VARIABLES}
