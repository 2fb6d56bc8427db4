"""Running a study: serially, on a local Dask cluster, or on any existing Dask scheduler.

The tasks not yet in the store are cut into chunks of one control each (a worker builds the
simulator of a control once and reuses it for every contingency of its chunks: see
:mod:`toolkit.contingency.tasks`). Chunks are submitted to Dask and their rows written to the
store as each completes (:func:`distributed.as_completed`), so an interrupted study loses at most
the chunks in flight. A chunk whose worker dies or whose function raises is recorded as failed
rows with the error; it never stops the study.

- ``scheduler=None``: a :class:`distributed.LocalCluster` of ``workers`` processes (default: the
  machine's cores), one thread each, started and closed here;
- ``scheduler="tcp://host:port"``: that cluster (its workers must be able to import ``toolkit``
  and to load the case: a built-in name, or a path they can read);
- ``serial=True``: no Dask, in this process (the reference the distributed runs must agree with).

Results do not depend on how a study is run: every row is computed by the same function from the
same inputs, whatever the chunking or the worker.

Complexity: O(tasks / chunk size) Dask tasks; the work itself is that of the tasks.
"""

from __future__ import annotations

import math
import os
import uuid
from collections.abc import Callable, Sequence

from toolkit.contingency.rows import empty_row
from toolkit.contingency.store import ResultStore
from toolkit.contingency.study import Task
from toolkit.contingency.tasks import SweepSetup, run_chunk
from toolkit.errors import InputError

__all__ = ["chunks_of", "run_study", "local_workers"]

Progress = Callable[[int], None]

SCHEDULER_TIMEOUT_S = 20.0
"""How long to try to reach an existing scheduler before giving up, s."""


def local_workers() -> int:
    """Workers of the default local cluster: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def chunks_of(tasks: Sequence[Task], workers: int, chunk_size: int | None = None
              ) -> list[list[Task]]:
    """The tasks cut into chunks of one control each, in study order.

    Default size: about four chunks per worker and control (balance against the cost of a
    chunk), at most 16 tasks.
    """
    by_control: dict[str, list[Task]] = {}
    for task in tasks:
        by_control.setdefault(task.control, []).append(task)
    out: list[list[Task]] = []
    for group in by_control.values():
        size = chunk_size or max(1, min(16, math.ceil(len(group) / (4 * max(1, workers)))))
        out += [group[k:k + size] for k in range(0, len(group), size)]
    return out


def _failed_rows(chunk: Sequence[Task], reason: str) -> list[dict]:
    rows = []
    for task in chunk:
        row = empty_row(task)
        row.update(status="failed", reason=reason)
        rows.append(row)
    return rows


def run_study(
    setup: SweepSetup,
    tasks: Sequence[Task],
    store: ResultStore,
    scheduler: str | None = None,
    workers: int | None = None,
    serial: bool = False,
    chunk_size: int | None = None,
    progress: Progress | None = None,
    client: object | None = None,
) -> int:
    """Compute the tasks that the store does not hold yet; the number computed.

    Parameters
    ----------
    setup : SweepSetup
        What fixes the results.
    tasks : sequence of Task
        The study's tasks.
    store : ResultStore
        Where rows go as they complete (its ok and skipped rows are not recomputed).
    scheduler : str, optional
        Address of an existing Dask scheduler.
    workers : int, optional
        Processes of the local cluster (default :func:`local_workers`).
    serial : bool
        Run in this process without Dask.
    chunk_size : int, optional
        Tasks per chunk (default: see :func:`chunks_of`).
    progress : callable, optional
        Called with the number of rows of each chunk as it completes.
    client : distributed.Client, optional
        An open Dask client to run on (left open); overrides ``scheduler`` and ``workers``.

    Raises
    ------
    InputError
        On a bad worker count or chunk size, or a scheduler that cannot be reached.
    """
    if workers is not None and workers < 1:
        raise InputError(f"the number of workers must be at least 1 (got {workers})")
    if chunk_size is not None and chunk_size < 1:
        raise InputError(f"the chunk size must be at least 1 (got {chunk_size})")
    if serial and (scheduler is not None or client is not None):
        raise InputError("a serial run uses no scheduler")
    done = store.done_keys()
    pending = [t for t in tasks if t.key not in done]
    if not pending:
        return 0
    skipped = [t for t in pending if t.contingency is None]
    if skipped:  # nothing to compute: written at once
        store.write(run_chunk(setup, skipped))
        if progress:
            progress(len(skipped))
    work = [t for t in pending if t.contingency is not None]
    if serial:
        from toolkit.contingency.tasks import interruptible

        with interruptible():  # Ctrl-C stops the study: no row of a cut-short run is stored
            for chunk in chunks_of(work, 1, chunk_size):
                store.write(run_chunk(setup, chunk))
                if progress:
                    progress(len(chunk))
        return len(pending)
    opened, cluster = (client, None) if client is not None else _client(scheduler, workers
                                                                         or local_workers())
    try:
        count = max(1, len(opened.scheduler_info().get("workers", {}))) if workers is None \
            else workers
        _run_distributed(setup, chunks_of(work, count, chunk_size), store, opened, progress)
    finally:
        if client is None:
            opened.close()
        if cluster is not None:
            cluster.close()
    return len(pending)


def _client(scheduler: str | None, workers: int):  # noqa: ANN202 - (Client, LocalCluster)
    import logging

    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            return Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S}s"), None
        except (OSError, TimeoutError, ValueError) as error:  # ValueError: a bad address
            raise InputError(f"cannot reach the Dask scheduler at {scheduler} ({error})") from None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster), cluster


def _run_distributed(setup: SweepSetup, chunks: list[list[Task]], store: ResultStore,
                     client: object, progress: Progress | None) -> None:
    from distributed import as_completed

    submitted = []
    chunk_of = {}
    # unique per run: two runs of one study on a shared scheduler (other stores, other chunk
    # sizes) must never be given each other's results under the same key
    token = uuid.uuid4().hex[:12]
    for number, chunk in enumerate(chunks):
        future = client.submit(run_chunk, setup, chunk, pure=False,
                               key=f"grac-sweep-{store.fingerprint[:12]}-{token}-{number}")
        submitted.append(future)
        chunk_of[future.key] = chunk
    for future in as_completed(submitted):
        chunk = chunk_of[future.key]
        try:
            rows = future.result()
        except Exception as error:  # noqa: BLE001 - a lost chunk is recorded, not raised
            rows = _failed_rows(chunk, f"the chunk's worker failed ({type(error).__name__}: "
                                       f"{error})")
        store.write(rows)
        future.release()
        if progress:
            progress(len(chunk))
