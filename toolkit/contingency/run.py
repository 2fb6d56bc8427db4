"""A study from start to finish, for the command line and for notebooks.

:func:`prepare_setup` fixes what the results depend on (gains, controller constants, proof
statuses, certificate method); :func:`execute` opens the store, runs what it lacks (with a
progress bar and ETA when asked) and reads the rows back in study order; :func:`summary` ranks
the contingencies by CCT margin; :func:`write_robust_certificate` writes the one certificate over
every post-contingency network of the study.

Examples
--------
>>> from toolkit.cases import load_case
>>> from toolkit.network import operating_point
>>> from toolkit.certificates.build import CertifyOptions
>>> from toolkit.contingency.study import build_study
>>> from toolkit.cases.contingency import Contingency
>>> case = load_case("smib"); op = operating_point(case)
>>> study = build_study(op, ["adaptive"], explicit=[Contingency(1, None, 0.1, 0.2)])
>>> len(study.tasks)
1
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from toolkit.contingency.study import Study, StudySettings
from toolkit.contingency.tasks import CaseSpec, SweepSetup
from toolkit.errors import InputError

__all__ = ["Outcome", "Summary", "execute", "prepare_setup", "summary",
           "write_robust_certificate"]


def prepare_setup(case, op, spec: str, settings: StudySettings,  # noqa: ANN001 - Case, OP
                  options, certificate_method: str = "exact", machines: str | Path | None = None,
                  damping: float | None = None, dyr: str | Path | None = None,
                  need_obligations: bool = True, use_cache: bool = True,
                  contingencies: Sequence[str] = ()) -> SweepSetup:
    """What fixes a study's results: the case as workers load it, settings, certificate options,
    the controller of the simulations and the proof statuses the certificates cite.

    One controller for the whole study: the simulations of the adaptive (and primitive) control and
    every contingency's certificate use the same gains (maximising the V_1 dissipation rate with
    ``options.auto``), epsilon, beta and C_max. Without ``options.c_max``, C_max is fixed here from
    the study's ``contingencies`` (exact certificates: ``1.05 max_k C_i,k`` rounded up to three
    digits, the largest bound of each machine over the post-contingency networks, as the robust
    certificate takes it); with the screen, or without contingencies, each certificate takes its own
    network's default and the simulations the controller's default C_max. ``C_hat(t0)`` is as given
    (the controller's default in the simulations for ``bound``).

    Raises
    ------
    InputError
        For an unknown certificate method, the screen with an angle region (regional bounds are
        not screened), or a controller parameter the simulations refuse (e.g. ``k1 <= 0``), so
        that no task of the study fails for it.
    """
    from toolkit.certificates.build import c_max_of
    from toolkit.certificates.build import controller as certificate_controller
    from toolkit.contingency.tasks import CERTIFICATE_METHODS
    from toolkit.model.parameters import PARAMETERS_BY_NAME

    if certificate_method not in CERTIFICATE_METHODS:
        raise InputError(f"unknown certificate method {certificate_method!r} "
                         f"({', '.join(CERTIFICATE_METHODS)})")
    if certificate_method == "screen" and options.theta_deg is not None:
        raise InputError("the floating-point screen computes global bounds only: a study with "
                         "an angle region needs the exact certificates")
    if options.c_max is None and certificate_method == "exact" and contingencies:
        from toolkit.certificates.robust import robust_bounds

        largest = robust_bounds(case, options, list(contingencies)).max(axis=0)
        options = replace(options, c_max=tuple(float(v) for v in c_max_of(options, largest)))
    ctl = certificate_controller(case, options)
    n = ctl.k1.size

    def value(given, name):  # noqa: ANN001, ANN202
        return float(PARAMETERS_BY_NAME[name].default if given is None else given)

    c_max = options.c_max
    c_max = (value(c_max, "c_max"),) * n if c_max is None or isinstance(c_max, int | float) \
        else tuple(float(v) for v in c_max)
    c_hat0 = options.c_hat0 if isinstance(options.c_hat0, float | int) else None
    controller = (
        ("k1", tuple(float(v) for v in ctl.k1)), ("k2", tuple(float(v) for v in ctl.k2)),
        ("epsilon", tuple(float(v) for v in ctl.epsilon)),
        ("beta", tuple(float(v) for v in ctl.beta)), ("c_max", c_max),
        ("c_hat0", (value(c_hat0, "c_hat0"),) * n), ("dp_hat0", (ctl.dp_hat0,) * n),
    )
    for name, values in controller:
        PARAMETERS_BY_NAME[name].check(values)
    obligations: tuple = ()
    if need_obligations and certificate_method == "exact":
        from toolkit.certificates.build import proof_obligations
        from toolkit.certificates.region import region_obligation_status

        obligations = tuple(proof_obligations(use_cache=use_cache))
        # the region of a row's certified clearing time cites saturation-inside: its status is
        # looked up here, once, not by every worker
        options = replace(options, region_obligation=region_obligation_status(use_cache))
    return SweepSetup(
        case=CaseSpec(spec, None if machines is None else str(machines), damping,
                      None if dyr is None else str(dyr)),
        settings=settings, certify=options, controller=controller, obligations=obligations,
        certificate_method=certificate_method)


@dataclass(frozen=True)
class Outcome:
    """A run's rows (study order), the store and how many rows this run computed."""

    rows: list[dict]
    store: Path
    computed: int


def execute(study: Study, setup: SweepSetup, store: str | Path | None = None,
            resume: bool = False, scheduler: str | None = None, workers: int | None = None,
            serial: bool = False, chunk_size: int | None = None,
            show_progress: bool = False, client: object | None = None) -> Outcome:
    """Run a study into a store and read its rows back.

    Parameters
    ----------
    study : Study
        The tasks.
    setup : SweepSetup
        What fixes the results.
    store : path, optional
        The results store (a new temporary directory by default).
    resume : bool
        Continue a store holding this study (else a store with rows is refused).
    scheduler, workers, serial, chunk_size, client
        How to run (:func:`toolkit.contingency.engine.run_study`).
    show_progress : bool
        A rich progress bar with ETA on stderr.
    """
    from toolkit import __version__
    from toolkit.contingency.engine import run_study
    from toolkit.contingency.store import ResultStore

    path = Path(store) if store is not None else Path(tempfile.mkdtemp(prefix="grac-sweep-"))
    fingerprint = study.fingerprint({"setup": setup.key, "toolkit": __version__})
    results = ResultStore(path, fingerprint, {"case": study.case, "study": study.description,
                                              "tasks": len(study.tasks)}, resume=resume)
    before = len(results.done_keys())
    total = len(study.tasks)
    if show_progress:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                      TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                      console=Console(stderr=True), transient=False) as bar:
            handle = bar.add_task(f"sweep {study.case}", total=total, completed=before)
            computed = run_study(setup, study.tasks, results, scheduler, workers, serial,
                                 chunk_size, progress=lambda k: bar.advance(handle, k),
                                 client=client)
    else:
        computed = run_study(setup, study.tasks, results, scheduler, workers, serial,
                             chunk_size, client=client)
    rows = results.rows([t.key for t in study.tasks])
    if len(rows) != total:
        raise InputError(f"the store {path} holds {len(rows)} of the study's {total} rows")
    return Outcome(rows, path, computed)


@dataclass(frozen=True)
class Summary:
    """The worst contingencies (table rows) and the counts in words."""

    columns: tuple[str, ...]
    worst: list[list]
    text: str


def summary(rows: Sequence[dict]) -> Summary:
    """Rank the computed rows by CCT margin (smallest first) and count the statuses."""
    with_cct = sorted((r for r in rows if r["status"] == "ok" and r["cct_s"] is not None),
                      key=lambda r: (r["margin_s"], r["key"]))
    from toolkit.contingency.figures import short_label

    columns = ("trip @ fault", "control", "CCT (s)", "margin (s)", "first to lose sync",
               "certificate")
    worst = [[short_label(r), r["control"], r["cct_s"], r["margin_s"],
              r["limiting_machine"] if r["limiting_machine"] is not None else "-",
              {True: "holds", False: "fails", None: "-"}[r["certificate_holds"]]]
             for r in with_cct]
    counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", "skipped", "failed")}
    # one certificate per contingency (its post-fault network and its state at clearing): count
    # contingencies, not rows; the networks are fewer (a branch's two faulted ends share one)
    certified = {r["contingency"]: bool(r["certificate_holds"]) for r in rows
                 if r["certificate_holds"] is not None}
    networks = {r["trip"] for r in rows if r["certificate_holds"] is not None}
    text = (f"{len(rows)} rows: {counts['ok']} ok, {counts['skipped']} skipped, "
            f"{counts['failed']} failed; certificate holds on {sum(certified.values())} of "
            f"{len(certified)} contingencies ({len(networks)} post-contingency networks)")
    return Summary(columns, worst, text)


def write_robust_certificate(case, study: Study, setup: SweepSetup,  # noqa: ANN001 - Case
                             target: str | Path):  # noqa: ANN201 - RobustCertificate
    """Write the robust certificate over the study's contingencies to ``target`` (atomically),
    with the study's certificate options (its C_max: the controller the rows are about).

    Returns the certificate (see :mod:`toolkit.certificates.robust`).
    """
    from toolkit.atomic import write_text_atomic
    from toolkit.certificates.robust import certify_robust, dump_robust_certificate

    names = [c.name for c in study.contingencies]
    if not names:
        raise InputError("the study has no contingency to certify (every one is skipped)")
    certificate = certify_robust(case, setup.certify, names,
                                 obligations=list(setup.obligations) or None)
    write_text_atomic(Path(target), dump_robust_certificate(certificate))
    return certificate
