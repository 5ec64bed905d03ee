"""Where a sweep's designs run: a local process pool, or a Dask cluster.

Both backends take the same task (a picklable function of one payload returning the design's
row) and yield :class:`Outcome` s as designs finish, in any order; the sweep orders rows by
design index, so the rows do not depend on the backend or the number of workers. Every design
runs in a worker process, never in the calling one, so every row is computed the same way.

A worker that dies running a design (killed, out of memory, a crash in native code) is
replaced and the design run again, once: the local pool runs the designs that were in flight
when a worker died one at a time, so the death is pinned on the design that caused it; on Dask
the sweep submits one batch of designs per worker thread and runs the designs of a batch whose
worker died again alone (:func:`run_dask`). A design that kills its worker twice comes back
with ``row=None`` and ``attempts=2``.
"""

from __future__ import annotations

import contextlib
import logging
import math
import multiprocessing
import os
import sys
import time
import uuid
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any

from hexdyn.errors import InputError, SchedulerError

BACKENDS = ("local", "dask")
#: Seconds a sweep waits for a Dask scheduler to answer before it gives up.
CONNECT_TIMEOUT_S = 10.0
#: Most designs one Dask task runs (:func:`batch_size`).
MAX_BATCH = 8
#: Modules a local worker process has imported before its first design.
_PRELOAD = ["hexdyn.sweep.evaluate", "hexdyn.analysis", "hexdyn.sizing"]

Task = Callable[[Any], dict[str, Any]]


@dataclass(frozen=True)
class Outcome:
    """A finished design.

    Attributes:
        index: the design's index.
        row: what the task returned; None when the design's worker died twice.
        attempts: the runs counted against the design: each death of its worker while it
            ran alone (the one suspect), plus the run that came through. 1 for a design that
            came through at its first run alone, whether or not it had been in flight beside
            other designs when a worker died; for one that never came through, its deaths
            alone (2, or more where a scheduler retried it, :func:`run_dask`).
    """

    index: int
    row: dict[str, Any] | None
    attempts: int


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def check_workers(workers: int | None) -> int:
    """``workers``, or the cores when None.

    Raises:
        InputError: not an integer >= 1.
    """
    if workers is None:
        return default_workers()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"workers must be an integer >= 1 (or None: the cores), got {workers!r}")
    return workers


def _context() -> Any:
    """Forked from a server that has imported hexdyn once (fresh processes elsewhere)."""
    if sys.platform.startswith("linux"):
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(_PRELOAD)
        return context
    return multiprocessing.get_context("spawn")  # pragma: no cover


def run_local(
    task: Task, items: Iterable[tuple[int, Any]], *, workers: int
) -> Iterator[Outcome]:
    """Run ``task(payload)`` for each ``(index, payload)`` in a pool of worker processes.

    At most ``workers`` designs are in flight. When a worker dies, the designs in flight are
    run again one at a time; a design whose worker dies twice (alone) yields ``row=None``.

    Yields:
        An :class:`Outcome` per item, in the order they finish.
    """
    pending = deque(items)
    alone: deque[tuple[int, Any]] = deque()  # suspects of a worker's death, run one at a time
    deaths: dict[int, int] = {}
    context = _context()
    while pending or alone:
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=context)
        inflight: dict[Future, tuple[int, Any]] = {}
        broken = False
        try:
            while True:
                if alone:
                    if not inflight:
                        item = alone.popleft()
                        inflight[pool.submit(task, item[1])] = item
                else:
                    while pending and len(inflight) < workers:
                        item = pending.popleft()
                        inflight[pool.submit(task, item[1])] = item
                if not inflight:
                    break
                done, _ = wait(inflight, return_when=FIRST_COMPLETED)
                lost = []
                for future in done:
                    item = inflight.pop(future)
                    if isinstance(future.exception(), BrokenProcessPool):
                        lost.append(item)
                    else:
                        yield Outcome(item[0], future.result(), deaths.get(item[0], 0) + 1)
                if not lost:
                    continue
                broken = True
                wait(inflight)  # the pool is broken: every future in flight ends now
                for future, item in inflight.items():
                    if isinstance(future.exception(), BrokenProcessPool):
                        lost.append(item)
                    else:
                        yield Outcome(item[0], future.result(), deaths.get(item[0], 0) + 1)
                inflight.clear()
                if len(lost) == 1:  # alone in its worker: this design killed it
                    index = lost[0][0]
                    deaths[index] = deaths.get(index, 0) + 1
                    if deaths[index] >= 2:
                        yield Outcome(index, None, deaths[index])
                    else:
                        alone.appendleft(lost[0])
                else:
                    alone.extend(sorted(lost, key=lambda it: it[0]))
                break  # a new pool
        finally:
            if broken:
                _kill_workers(pool)
            pool.shutdown(wait=False, cancel_futures=True)


def _kill_workers(pool: ProcessPoolExecutor) -> None:
    """SIGKILL the surviving workers of a broken pool.

    The pool's manager thread joins them while it winds the pool down, and the interpreter joins
    that thread at exit: a worker left waiting for work (its SIGTERM not acted on) would hold
    the process forever. ``_processes`` is CPython's table of the pool's workers.
    """
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        with contextlib.suppress(OSError, ValueError, AttributeError):
            process.kill()


def check_scheduler_address(scheduler: object) -> str:
    """``scheduler`` if it reads as an address (``tcp://host:port``, ``tls://...``).

    Raises:
        SchedulerError: it does not.
    """
    if not isinstance(scheduler, str) or "://" not in scheduler:
        raise SchedulerError(
            f"scheduler {scheduler!r} is not an address; give e.g. tcp://10.0.0.5:8786"
        )
    return scheduler


def check_timeout(timeout_s: object) -> float:
    """``timeout_s`` as seconds to wait for a scheduler.

    Raises:
        InputError: not a finite number > 0.
    """
    if (
        isinstance(timeout_s, bool) or not isinstance(timeout_s, (int, float))
        or not math.isfinite(timeout_s) or timeout_s <= 0
    ):
        raise InputError(f"connect_timeout_s must be a number > 0 s, got {timeout_s!r}")
    return float(timeout_s)


def connect(scheduler: str, timeout_s: float) -> Any:
    """A ``distributed.Client`` of the running scheduler at ``scheduler``.

    Raises:
        SchedulerError: a bad address, or the scheduler did not answer within ``timeout_s``.
        InputError: a bad ``timeout_s``.
    """
    from distributed import Client

    check_scheduler_address(scheduler)
    check_timeout(timeout_s)
    try:
        return Client(scheduler, timeout=timeout_s)
    except (OSError, TimeoutError, ValueError) as exc:
        raise SchedulerError(
            f"the Dask scheduler at {scheduler} did not answer within {timeout_s:g} s "
            f"({type(exc).__name__}); check the address, or start one with "
            "'dask scheduler' and workers with 'dask worker ADDRESS'"
        ) from exc


def run_dask(
    task: Task,
    items: Iterable[tuple[int, Any]],
    *,
    workers: int | None,
    scheduler: str | None = None,
    timeout_s: float = CONNECT_TIMEOUT_S,
    client: Any = None,
) -> Iterator[Outcome]:
    """Run ``task(payload)`` for each item on a Dask cluster.

    At most one task per worker thread is submitted at a time, so a worker that dies holds
    only the task it was running (Dask's scheduler blames every task a dead worker held). A
    task runs a batch of up to :data:`MAX_BATCH` designs (:func:`batch_size`), which saves the
    scheduler's round trip between designs. The local cluster's scheduler gives a task up at
    its worker's first death (``allowed-failures = 0``); the designs of a task whose worker
    died are then run again alone, one at a time on the cluster, as the local pool does, and a
    design that kills its worker alone is run once more and then yields ``row=None``,
    ``attempts=2``. A running cluster's scheduler first retries a task up to its own
    ``allowed-failures``; where that is above 0 each task holds one design, so that the
    scheduler reruns only the design whose worker died.

    Args:
        task: a function importable on the workers.
        items: ``(index, payload)`` pairs.
        workers: worker processes of the local cluster (one thread each); None: the cores.
            Ignored with ``scheduler``.
        scheduler: address of a running scheduler (``tcp://host:port``); None starts a
            ``LocalCluster`` for the sweep and closes it after.
        timeout_s: seconds to wait for the scheduler to answer.
        client: a ``distributed.Client`` already connected (:func:`connect`), used instead of
            ``scheduler`` and closed at the end.

    Yields:
        An :class:`Outcome` per item, in the order they finish.

    Raises:
        SchedulerError: the scheduler does not answer within ``timeout_s``.
    """
    import dask
    from distributed import KilledWorker, LocalCluster, as_completed

    cluster = None
    if client is None and scheduler is not None:
        client = connect(scheduler, timeout_s)
    elif client is None:
        from distributed import Client

        # the statistical profiler feeds the dashboard (off here) and samples every 10 ms
        local_config = {
            "distributed.scheduler.allowed-failures": 0,
            "distributed.worker.profile.enabled": False,
        }
        with dask.config.set(local_config):
            cluster = LocalCluster(
                n_workers=check_workers(workers),
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
        client = Client(cluster)
    try:
        yield from _run_on(client, task, items, KilledWorker, as_completed)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_batch(task: Task, payloads: list[Any]) -> list[dict[str, Any]]:
    """``[task(p) for p in payloads]``: one Dask task for several designs."""
    return [task(payload) for payload in payloads]


def batch_size(n_pending: int, threads: int, *, scheduler_retries: int = 0) -> int:
    """Designs per Dask task: up to :data:`MAX_BATCH`, fewer as the sweep nears its end.

    Several designs per task cut the scheduler's round trips (a few ms each, paid while the
    worker waits) to one per batch; the last tasks hold one design each, so no worker idles
    long at the end. ``n_pending // (4 * threads)`` keeps at least four batches per thread.
    A scheduler that retries a task itself (``scheduler_retries`` > 0, its
    ``allowed-failures``) would rerun a whole batch for one design's death: one design per
    task then.
    """
    if scheduler_retries > 0:
        return 1
    return max(1, min(MAX_BATCH, n_pending // (4 * threads)))


def scheduler_retries(client: Any) -> int:
    """The scheduler's ``allowed-failures``: how often it reruns a task whose worker died."""
    try:
        return int(client.run_on_scheduler(_allowed_failures))
    except Exception:  # an old or restricted scheduler: assume Dask's default
        return 3


def _allowed_failures(dask_scheduler: Any) -> int:
    return int(dask_scheduler.allowed_failures)


def _run_on(
    client: Any,
    task: Task,
    items: Iterable[tuple[int, Any]],
    killed: type[BaseException],
    as_completed: Any,
) -> Iterator[Outcome]:
    """:func:`run_dask`'s loop: a batch of designs per worker thread, suspects alone.

    As in :func:`run_local`, a death counts against a design only when it ran alone on the
    cluster; the designs of any other task whose worker died (its batch mates, or designs that
    shared a multi-threaded worker) are run again alone first.
    """
    token = uuid.uuid4().hex[:12]
    pending = deque(items)
    alone: deque[tuple[int, Any]] = deque()  # designs whose worker died, run one at a time
    deaths: dict[int, int] = {}
    inflight: dict[str, tuple[list[tuple[int, Any]], bool]] = {}  # key: (batch, ran alone)
    finished = as_completed()
    threads, checked = 1, -math.inf
    retries = scheduler_retries(client)
    n_tasks = 0

    def slots() -> int:  # the cluster's threads, looked up at most once a second
        nonlocal threads, checked
        if time.monotonic() - checked > 1.0:
            threads = max(1, sum(client.nthreads().values()))
            checked = time.monotonic()
        return threads

    def submit(batch: list[tuple[int, Any]], by_itself: bool) -> None:
        nonlocal n_tasks
        key = f"hexdyn-designs-{batch[0][0]}-{len(batch)}-{n_tasks}-{token}"
        n_tasks += 1
        inflight[key] = (batch, by_itself)
        payloads = [payload for _, payload in batch]
        finished.add(client.submit(run_batch, task, payloads, key=key, pure=False))

    def top_up() -> None:
        if alone:
            if not inflight:
                submit([alone.popleft()], True)
        else:
            while pending and len(inflight) < slots():
                size = batch_size(len(pending), slots(), scheduler_retries=retries)
                submit([pending.popleft() for _ in range(min(size, len(pending)))], False)

    top_up()
    while inflight:
        future = next(finished)
        batch, by_itself = inflight.pop(future.key)
        done: list[Outcome] = []
        try:
            rows = future.result()
        except killed as exc:  # after the scheduler's own retries, if it has any
            if by_itself:
                index, payload = batch[0]
                failures = int(getattr(exc, "allowed_failures", 0)) + 1
                deaths[index] = deaths.get(index, 0) + failures
                if deaths[index] >= 2:
                    done.append(Outcome(index, None, deaths[index]))
                else:
                    alone.append((index, payload))
            else:  # which design killed the worker is not known: each runs alone
                alone.extend(batch)
        else:
            done = [Outcome(index, row, deaths.get(index, 0) + 1)
                    for (index, _), row in zip(batch, rows, strict=True)]
        future.release()
        top_up()  # the worker gets its next task before the caller handles these
        yield from done
