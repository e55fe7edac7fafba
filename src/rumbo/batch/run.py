"""Running a batch: a map over logs on Dask (a local cluster, or a real one), or a plain loop.

:func:`run_batch` sends the logs, in small groups (:func:`groups`), to
:func:`rumbo.batch.work.process_logs` on the workers of a ``dask.distributed`` cluster —
a :class:`~distributed.LocalCluster` of ``workers`` processes started here, or the cluster
of ``scheduler`` (``tcp://host:8786``) — the same code path; ``workers=0`` runs the same
function in a plain loop in this process. Only paths travel to the workers; they read
the logs. Results come back as they finish and are appended to the output every few
seconds (:class:`~rumbo.batch.store.ResultStore`), so an interrupted batch resumes: logs
whose file is unchanged (path, size, modification time) are not even sent, and the
workers skip logs whose content hash the output already holds.

A worker that dies (killed, out of its memory limit) is restarted by its nanny and its
tasks run again elsewhere; Dask gives each task's result once, so every log appears
exactly once. A group whose worker died too often (``distributed.scheduler.allowed-failures``)
is split and its logs sent alone, and a log that still kills its worker is recorded with
that error.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import signal
import threading
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from .._optional import require
from ..errors import InputError, RumboError, one_line
from .files import LogFile
from .rows import has_error
from .store import ResultStore
from .work import Outcome, Plan, process_logs

__all__ = ["BatchReport", "run_batch", "groups", "CHECKPOINT_SECONDS", "GROUP_LOGS", "GROUP_BYTES", "LOCAL_CONFIG"]

#: Seconds between part files (at most this much finished work is lost to a hard kill).
CHECKPOINT_SECONDS = 5.0
#: Most logs in one task (fewer when the batch is small: every worker gets several tasks).
GROUP_LOGS = 16
#: Most bytes of logs in one task (a large log goes alone).
GROUP_BYTES = 32 << 20

#: How long to try to reach a ``--scheduler``.
SCHEDULER_TIMEOUT = "30s"

#: Dask settings of the local cluster. The batch keeps a few tasks per thread in flight, so the scheduler sends
#: them on at once (no queuing) and need not steal them; the workers' statistical profiler (a stack sample of
#: every thread each 10 ms) slows short tasks; the event-loop tick and the system monitor (every 20 and 500 ms)
#: cost CPU in every process while it waits, less at 1 s and 2 s. Dask starts its workers with glibc's
#: ``MALLOC_TRIM_THRESHOLD_`` at 64 KiB (freed memory handed back to the OS at once), which made a worker's logs
#: cost 9 % more CPU here (many small numpy arrays each); the workers' memory stays bounded without it
#: (BENCHMARKS.md). The thread limits of Dask's default are kept: one thread per worker.
LOCAL_CONFIG = {
    "distributed.scheduler.worker-saturation": float("inf"),
    "distributed.scheduler.work-stealing": False,
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.nanny.pre-spawn-environ": {"OMP_NUM_THREADS": 1, "MKL_NUM_THREADS": 1, "OPENBLAS_NUM_THREADS": 1},
}


@dataclasses.dataclass
class BatchReport:
    """What a run did.

    Attributes
    ----------
    found : int
        Logs named (files, folders and patterns expanded).
    unchanged : int
        Logs not sent: their file (path, size, modification time) is in the output already.
    already_done : int
        Logs a worker skipped: their content hash is in the output already.
    duplicates : int
        Logs whose content another log of this run has (a copy): recorded once.
    processed : int
        Logs read and recorded in this run.
    failed : int
        Of those, logs with an error in a row.
    rows : int
        Rows this run added (a log gives one per compass instance).
    error_rows : int
        Of those, rows with an error (:func:`rumbo.batch.rows.has_error`): what ``rumbo batch``
        prints beside ``rows``, in the same unit.
    seconds : float
        Wall-clock time of the run.
    workers : int
        Worker threads the run used (0: the plain loop).
    interrupted : bool
        The run was stopped before it finished (what it did is in the output).
    table : pyarrow.Table or None
        The whole output after the run.
    """

    found: int = 0
    unchanged: int = 0
    already_done: int = 0
    duplicates: int = 0
    processed: int = 0
    failed: int = 0
    rows: int = 0
    error_rows: int = 0
    seconds: float = 0.0
    workers: int = 0
    interrupted: bool = False
    table: Any = None


def groups(logs: Sequence[LogFile], threads: int) -> list[list[LogFile]]:
    """``logs`` in tasks of at most :data:`GROUP_LOGS` logs and :data:`GROUP_BYTES` bytes, and
    small enough that each of ``threads`` gets about eight.

    Examples
    --------
    >>> logs = [LogFile(f"{i}.csv", 1000, 0) for i in range(100)]
    >>> [len(g) for g in groups(logs, 2)][:3], len(groups(logs, 2))
    ([6, 6, 6], 17)
    >>> [len(g) for g in groups(logs[:5], 2)]
    [1, 1, 1, 1, 1]
    """
    per_group = max(1, min(GROUP_LOGS, len(logs) // max(1, 8 * threads)))
    out: list[list[LogFile]] = []
    current: list[LogFile] = []
    size = 0
    for log in logs:
        if current and (len(current) >= per_group or size + log.size > GROUP_BYTES):
            out.append(current)
            current, size = [], 0
        current.append(log)
        size += log.size
    if current:
        out.append(current)
    return out


def _error_outcomes(logs: Sequence[LogFile], message: str) -> list[Outcome]:
    rows = []
    for log in logs:
        row = {"path": log.path, "name": os.path.basename(os.path.normpath(log.path)), "size_bytes": log.size}
        row.update(mtime_ns=log.mtime_ns, vehicle=log.vehicle, vehicle_source="path" if log.vehicle else None)
        rows.append(Outcome(log, None, ({**row, "error": message},)))
    return rows


class _Collector:
    """Outcomes in, rows to the store every :data:`CHECKPOINT_SECONDS`, counts kept."""

    def __init__(
        self, store: ResultStore, report: BatchReport, hashes: set[str], plan: Plan, progress: Callable | None
    ):
        self.store, self.report, self.seen, self.plan, self.progress = store, report, set(hashes), plan, progress
        self.buffer: list[dict[str, Any]] = []
        self.flushed = time.monotonic()
        self.finished = 0

    def take(self, outcomes: Sequence[Outcome], total: int) -> None:
        for outcome in outcomes:
            self.finished += 1
            if outcome.skipped:
                self.report.already_done += 1
            elif outcome.content_hash is not None and outcome.content_hash in self.seen:
                self.report.duplicates += 1
            else:
                if outcome.content_hash is not None:
                    self.seen.add(outcome.content_hash)
                self.report.processed += 1
                self.report.failed += any(has_error(row) for row in outcome.rows)
                self.report.rows += len(outcome.rows)
                self.report.error_rows += sum(has_error(row) for row in outcome.rows)
                self.buffer.extend(self._stamped(row) for row in outcome.rows)
            if self.progress is not None:
                self.progress(self.finished, total, os.path.basename(os.path.normpath(outcome.log.path)))
        if time.monotonic() - self.flushed >= CHECKPOINT_SECONDS:
            self.flush()

    def _stamped(self, row: dict[str, Any]) -> dict[str, Any]:
        return row if "settings" in row else {**row, "settings": self.plan.fingerprint}

    def flush(self) -> None:
        self.store.append(self.buffer)
        self.buffer = []
        self.flushed = time.monotonic()


def _plain_loop(batches: list[list[LogFile]], plan: Plan, hashes: set[str], collector: _Collector, total: int) -> None:
    frozen = frozenset(hashes)
    for batch in batches:
        collector.take(process_logs(batch, plan, frozen), total)


@contextlib.contextmanager
def _interrupts_ignored_by_children() -> Iterator[None]:
    """Ignore Ctrl-C while the local cluster starts its processes, which keep the ignored SIGINT (Python
    installs its handler only where the signal is not ignored): Ctrl-C then stops this process alone, which
    keeps what is done and closes the cluster, instead of printing a traceback from every worker."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@contextlib.contextmanager
def _dask_client(workers: int, scheduler: str | None, memory_limit: str | None) -> Iterator[Any]:
    distributed = require("distributed", "batch", "rumbo batch on Dask")
    dask = require("dask", "batch", "rumbo batch on Dask")
    if scheduler is not None:
        try:
            client = distributed.Client(scheduler, timeout=SCHEDULER_TIMEOUT)
        except (OSError, TimeoutError) as exc:
            raise InputError(
                f"cannot reach the Dask scheduler at {scheduler} ({one_line(exc)}); start it with "
                "'dask scheduler' and its workers with 'dask worker tcp://HOST:8786'"
            ) from None
        with client:
            yield client
        return
    if workers < 1:
        raise InputError(f"--workers must be at least 1 (0 runs the plain loop); got {workers}")
    with dask.config.set(LOCAL_CONFIG), _interrupts_ignored_by_children():
        try:
            cluster = distributed.LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                memory_limit=memory_limit or "auto",
                dashboard_address=None,
                silence_logs=logging.CRITICAL,
            )
        except (ValueError, TypeError) as exc:  # a --memory-limit Dask cannot parse
            raise InputError(f"--memory-limit {memory_limit}: {one_line(exc)}; give a size like 2GiB") from None
        except Exception as exc:
            raise RumboError(
                f"the local Dask cluster did not start its workers ({one_line(exc)}); try --workers 0 (a plain loop)"
            ) from None
    with cluster, distributed.Client(cluster) as client:
        yield client


def _threads(client: Any) -> int:
    return max(1, sum(client.nthreads().values()))


def _on_dask(
    client: Any, batches: list[list[LogFile]], plan: Plan, hashes: set[str], collector: _Collector, total: int
) -> None:
    distributed = require("distributed", "batch", "rumbo batch on Dask")
    # scatter() sends each item of a list or set on its own: each object goes in a list of one
    (plan_future,) = client.scatter([plan], broadcast=True, hash=False)
    (done_future,) = client.scatter([frozenset(hashes)], broadcast=True, hash=False)
    run_id = uuid.uuid4().hex[:8]
    queue = list(reversed(batches))
    futures: dict[Any, list[LogFile]] = {}
    finished = distributed.as_completed()
    counter = 0

    def submit(batch: list[LogFile]) -> None:
        nonlocal counter
        counter += 1
        future = client.submit(
            process_logs, batch, plan_future, done_future, key=f"rumbo-batch-{run_id}-{counter}", pure=False
        )
        futures[future] = batch
        finished.add(future)

    for _ in range(min(len(queue), 2 * _threads(client) + 2)):
        submit(queue.pop())
    for future in finished:
        batch = futures.pop(future)
        if future.status == "finished":
            collector.take(future.result(), total)
        else:
            try:
                error = future.exception()
            except Exception as exc:  # cancelled: the scheduler lost it
                raise RumboError(
                    f"the Dask scheduler lost the batch's tasks ({one_line(exc)}); run it again to resume"
                ) from None
            if isinstance(error, distributed.KilledWorker) and len(batch) > 1:
                queue.extend([log] for log in batch)  # find which log it is: each goes alone
            elif isinstance(error, distributed.KilledWorker):
                collector.take(
                    _error_outcomes(
                        batch,
                        "the worker reading it died each time it tried (a crash in a reader, or more memory than "
                        "the worker's limit: give --memory-limit more)",
                    ),
                    total,
                )
            else:
                collector.take(
                    _error_outcomes(batch, f"internal error: {type(error).__name__}: {one_line(error)}"), total
                )
        future.release()
        while queue and len(futures) < 2 * _threads(client) + 2:
            submit(queue.pop())


def run_batch(
    logs: Sequence[LogFile],
    plan: Plan,
    output: str | os.PathLike[str],
    *,
    workers: int = 2,
    scheduler: str | None = None,
    client: Any = None,
    memory_limit: str | None = None,
    retry_errors: bool = False,
    progress: Callable[[int, int, str], None] | None = None,
) -> BatchReport:
    """Calibrate every log of ``logs`` not yet in ``output`` and write the rows there.

    Parameters
    ----------
    logs : sequence of LogFile
        From :func:`rumbo.batch.files.find_logs`.
    plan : Plan
        The settings and reading options of every log.
    output : path
        The Parquet file (created, or extended: its rows are kept and its logs skipped).
    workers : int
        Worker processes of the local cluster (one thread each); 0 runs a plain loop here.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``) instead of a local cluster.
    client : distributed.Client, optional
        A client already connected (tests, notebooks); ``workers`` and ``scheduler`` are then unused.
    memory_limit : str, optional
        Memory of each local worker (``"2GiB"``; default: the machine's memory shared out).
    retry_errors : bool
        Process again the logs whose rows hold an error (their new rows replace the old).
    progress : callable, optional
        ``progress(logs_finished, logs_to_do, name)`` after each log.
    """
    started = time.perf_counter()
    store = ResultStore(output)
    done = store.done(retry_errors=retry_errors)
    others = done.settings - {plan.fingerprint}
    if others:
        raise InputError(
            f"{output} holds results made with other settings or reading options than this run's; write this run "
            "to another output (or run it with the settings it was made with)"
        )
    report = BatchReport(found=len(logs), workers=workers if client is None and scheduler is None else 0)
    pending = []
    for log in logs:
        if log.quick_key in done.quick:
            report.unchanged += 1
        else:
            pending.append(dataclasses.replace(log, path=os.path.abspath(log.path)))
    collector = _Collector(store, report, done.hashes, plan, progress)
    try:
        if client is None and scheduler is None and workers == 0:
            _plain_loop(groups(pending, 1), plan, done.hashes, collector, len(pending))
        elif pending:
            with contextlib.ExitStack() as stack:
                if client is None:
                    client = stack.enter_context(_dask_client(workers, scheduler, memory_limit))
                report.workers = _threads(client)
                _on_dask(client, groups(pending, report.workers), plan, done.hashes, collector, len(pending))
    except KeyboardInterrupt:  # what is done is kept; the caller reports the interruption
        report.interrupted = True
    finally:
        collector.flush()
        report.table = store.consolidate(replace_errors=retry_errors)
        report.seconds = time.perf_counter() - started
    return report
