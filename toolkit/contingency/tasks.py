"""Computing a chunk of a study's tasks in any process: the function Dask workers run.

:func:`run_chunk` takes a :class:`SweepSetup` (everything that fixes the results, small and
picklable) and a list of tasks, and returns one row per task (:mod:`toolkit.contingency.rows`).
Each process keeps what it built for a setup (the case, its operating point, one clearing-time
search per control, the outage reduction), so a worker that runs several chunks of a study
builds its simulators once and reuses them across contingencies.

Per task:

- a skipped task gives its row with the reason;
- a contingency with a fault gets its critical clearing time under the task's control by
  bisection (:class:`toolkit.simulation.clearing.ClearingTimeSearch`, multi-swing criterion);
- under the adaptive control, the certificate of the contingency: exactly what ``certify`` gives
  for the scenario of that name with the study's certificate options (``exact``, decided by the
  trusted base), or for large cases a floating-point screen of the same bound and gain
  conditions on the post-outage network (``screen``, :mod:`toolkit.contingency.screening`);
- an exception is caught and recorded as a failed row with its error; it never loses the chunk.

Complexity per fault task: O(bisection steps x one simulation); per certificate: one
``certify`` (O(N^2) exact rational operations) or, screened, one rank-2 reduction update and
O(N^2) floating point.
"""

from __future__ import annotations

import contextlib
import functools
import signal
import threading
import time
import traceback
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace

from toolkit.contingency.rows import empty_row
from toolkit.contingency.study import StudySettings, Task
from toolkit.errors import InputError

__all__ = ["CaseSpec", "SweepSetup", "interruptible", "run_chunk", "run_task", "warm_up"]

CERTIFICATE_METHODS = ("exact", "screen")


@dataclass(frozen=True)
class CaseSpec:
    """How a process loads the case: what :func:`toolkit.importers.resolve_case` takes.

    A path must be readable by every worker (built-in names always are).
    """

    spec: str
    machines: str | None = None
    damping: float | None = None
    dyr: str | None = None

    def resolve(self):  # noqa: ANN201 - Case
        """The case, quietly: the warnings of its import were shown where the study began."""
        import logging
        import warnings

        from toolkit.importers import resolve_case

        logging.getLogger("pandapower").setLevel(logging.ERROR)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return resolve_case(self.spec, machines=self.machines, damping=self.damping,
                                addfile=self.dyr)


@dataclass(frozen=True)
class SweepSetup:
    """Everything that fixes a study's results besides its tasks.

    Attributes
    ----------
    case : CaseSpec
        The case.
    settings : StudySettings
        Times and tolerances.
    certify : CertifyOptions
        The certificate options (their ``scenario`` is replaced per contingency).
    controller : tuple of (str, tuple of float)
        Controller parameters of the simulations (per machine values; gains in pu/rad and pu
        s/rad, epsilon in rad, beta in 1/s, C_max in pu), the same for every contingency.
    obligations : tuple
        The proof obligations' statuses the certificates cite.
    certificate_method : str
        ``exact`` or ``screen``.
    """

    case: CaseSpec
    settings: StudySettings
    certify: object
    controller: tuple[tuple[str, tuple[float, ...]], ...]
    obligations: tuple = ()
    certificate_method: str = "exact"

    def __post_init__(self) -> None:
        if self.certificate_method not in CERTIFICATE_METHODS:
            raise InputError(f"unknown certificate method {self.certificate_method!r} "
                             f"({', '.join(CERTIFICATE_METHODS)})")

    @functools.cached_property
    def key(self) -> str:
        """What identifies the setup: its repr (every field), computed once per object (a
        chunk's tasks share one object; the repr of 1000 machines' controller is 36 kB)."""
        return repr(self)


class _Built:
    """What one process builds for one setup (kept for the next chunks of the study)."""

    def __init__(self, setup: SweepSetup) -> None:
        from toolkit.network import operating_point

        self.setup = setup
        self.case = setup.case.resolve()
        self.op = operating_point(self.case)
        self._searches: dict[str, object] = {}
        self._screen = None

    def search(self, control: str):  # noqa: ANN202 - ClearingTimeSearch
        if control not in self._searches:
            from toolkit.simulation.clearing import ClearingTimeSearch

            s = self.setup.settings
            parameters = {} if control == "none" else {
                name: list(values) for name, values in self.setup.controller}
            self._searches[control] = ClearingTimeSearch(
                self.op, control=control, model=s.model, t_end=s.t_end,
                max_duration=s.max_duration, tol=s.cct_tol, **parameters)
        return self._searches[control]

    def screen(self):  # noqa: ANN202 - Screen
        if self._screen is None:
            from toolkit.contingency.screening import Screen

            self._screen = Screen(self.op, self.setup.certify)
        return self._screen


_BUILT: dict[str, _Built] = {}
_LOCK = threading.RLock()
"""Serialises the tasks of one process: a Dask worker with several threads shares
:data:`_BUILT`, whose integrators write into preallocated buffers and are not thread-safe."""


def _built(setup: SweepSetup) -> _Built:
    key = setup.key
    if key not in _BUILT:
        _BUILT.clear()  # one study per process at a time: free the previous one
        _BUILT[key] = _Built(setup)
    return _BUILT[key]


def _error_text(error: BaseException) -> str:
    if isinstance(error, InputError):
        return str(error)
    last = traceback.extract_tb(error.__traceback__)[-1:] if error.__traceback__ else []
    where = f" at {last[0].filename.rsplit('/', 1)[-1]}:{last[0].lineno}" if last else ""
    return f"{type(error).__name__}: {error}{where}"


def run_task(setup: SweepSetup, task: Task) -> dict:
    """The row of one task (see the module docstring); never raises for a task's error.

    Thread-safe: the tasks of one process run one at a time (:data:`_LOCK`).
    """
    with _LOCK:
        row = _run_task(setup, task)
    if _INTERRUPTED.is_set():  # the row may hold a run that Ctrl-C cut short: drop it
        raise KeyboardInterrupt
    return row


_INTERRUPTED = threading.Event()


@contextlib.contextmanager
def interruptible() -> Iterator[None]:
    """Make Ctrl-C (SIGINT) stop the tasks run in this process without storing a wrong row.

    casadi's integrators turn a SIGINT that arrives during an integration into a failed
    integration, which the clearing-time search counts as unstable: the task would finish with a
    wrong critical clearing time and the study would go on. Inside this context (main thread
    only; elsewhere it does nothing) a SIGINT also sets a flag that :func:`run_task` checks: the
    task in progress raises :class:`KeyboardInterrupt` instead of returning its row.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous is signal.SIG_IGN or previous is None:
        yield
        return

    def handler(signum: int, frame) -> None:  # noqa: ANN001 - a frame
        _INTERRUPTED.set()
        if callable(previous):
            previous(signum, frame)  # Python's default handler raises KeyboardInterrupt
        else:
            raise KeyboardInterrupt

    _INTERRUPTED.clear()
    signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        _INTERRUPTED.clear()


def _run_task(setup: SweepSetup, task: Task) -> dict:
    started = time.perf_counter()
    c = task.contingency
    row = empty_row(task)
    if task.skip_reason is not None or c is None:
        row.update(status="skipped", reason=task.skip_reason or "nothing to compute")
        return row
    try:
        built = _built(setup)
        notes = []
        if c.fault_bus is not None:
            result = built.search(task.control).search(c)
            row.update(cct_s=result.cct_s, limiting_machine=result.limiting_bus,
                       stable_at_longest=result.stable_at_longest, runs=result.runs,
                       margin_s=result.cct_s - (c.clear_at - c.fault_at))
            if result.stable_at_longest:
                notes.append(f"stable with the longest fault searched "
                             f"({setup.settings.max_duration:g} s): the CCT is at least that")
            elif result.unstable_at_shortest:
                notes.append("unstable even with the shortest fault searched")
        else:
            notes.append("an outage without a fault has no clearing time")
        if task.control == "adaptive":
            row.update(_certificate(built, setup, c.name))
        if c.fault_bus is not None and setup.certificate_method == "exact":
            row.update(_certified_clearing(built, setup, task.control, c.name, notes))
        row.update(status="ok", reason="; ".join(notes) or None)
    except Exception as error:  # noqa: BLE001 - a task's error is data: the row records it
        row.update(status="failed", reason=_error_text(error), cct_s=None,
                   certificate_holds=None, limiting_machine=None, margin_s=None)
    row["seconds"] = time.perf_counter() - started
    return row


def _certificate(built: _Built, setup: SweepSetup, name: str) -> dict:
    """The certificate columns of a row: holds, first failure, largest C_i and the method."""
    if setup.certificate_method == "screen":
        return built.screen().status(built.case.scenario(name))
    from toolkit.certificates.build import certify

    certificate = certify(built.case, replace(setup.certify, scenario=name),
                          obligations=list(setup.obligations))
    largest = max(certificate.machines, key=lambda m: m.bound.C)
    return {
        "certificate_holds": certificate.holds,
        "certificate_failure": certificate.failures[0] if certificate.failures else None,
        "largest_c_pu": float(largest.bound.C),
        "largest_c_bus": largest.bus,
        "c_i_pu": [float(m.bound.C) for m in certificate.machines],
        "certificate_method": "exact",
    }


#: the region of the adaptive loop's certified clearing time when the study has none, deg
CERTIFIED_THETA_DEG = 0.25


def _certified_clearing(built: _Built, setup: SweepSetup, control: str, name: str,
                        notes: list[str]) -> dict:
    """The certified fault duration of a row (:mod:`toolkit.certified_clearing`), with the
    study's controller and P_m limits; a failure to certify is a note, not a failed row."""
    from toolkit.certified_clearing.cct import CCT_CONTROLS, certified_fault_duration

    if control not in CCT_CONTROLS:
        return {}
    s = setup.settings
    parameters = dict(setup.controller)
    limits = (float(parameters.get("pm_min", (0.0,))[0]),
              float(parameters.get("pm_max_ratio", (1.05,))[0]))
    theta = setup.certify.theta_deg or CERTIFIED_THETA_DEG
    try:
        tau, _, note, _, _ = certified_fault_duration(
            built.case, built.op, name, control, options=setup.certify, theta_deg=theta,
            max_duration=s.max_duration, tol=s.cct_tol, pm_limits=limits,
            obligations=list(setup.obligations))
    except InputError as error:
        notes.append(f"certified clearing time not computed: {error}")
        return {}
    if tau == 0:
        notes.append(f"certified clearing time 0: {note}")
    method = "closest-UEP TEF" if control == "none" else "region"
    return {"cct_certified_s": tau, "certified_method": method}


def run_chunk(setup: SweepSetup, tasks: Sequence[Task]) -> list[dict]:
    """The rows of a chunk of tasks, in order (the function a Dask worker runs)."""
    return [run_task(setup, task) for task in tasks]


def warm_up(setup: SweepSetup, tasks: Sequence[Task]) -> int:
    """Build in this process what the setup needs and run one task per control (rows dropped).

    For a cluster that will run several studies of one setup, or a benchmark that compares
    sweeps rather than process starts: afterwards every task of the setup finds the case, the
    operating point and the simulators built. Returns the number of tasks run.
    """
    first: dict[str, Task] = {}
    for task in tasks:
        if task.contingency is not None:
            first.setdefault(task.control, task)
    for task in first.values():
        run_task(setup, task)
    return len(first)
