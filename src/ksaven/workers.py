"""Independent jobs run side by side in spawned processes, each with its share of the torch threads.

The quickstart's two agents train, and the evaluation's (agent, split) runs play, in ``workers`` processes at
once: a small network on a batch of a few dozen envs leaves a second torch thread mostly idle, so two processes
of one thread each do more work than one process of two (``docs/performance.md``). Processes are spawned, not
forked, so no worker inherits the parent's OpenMP thread pool.

:func:`run_jobs` runs ``(function, kwargs)`` jobs, longest first if asked, and returns their results in the
order given; a progress bar can follow the work through a ``poll`` function that reads what the jobs have
written so far (their JSONL results, their loggers' rows), since a worker's own bar would overwrite the others'.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import multiprocessing
import os
import signal
import threading
from collections.abc import Callable, Sequence

import torch
from tqdm.auto import tqdm

from ksaven.runtime import tune_allocator


def check_workers(workers: int, option: str = "workers") -> int:
    """``workers`` as an int of at least 1, or a ValueError naming ``option`` and the fix."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(
            f"{option}={workers!r}: it must be a whole number of processes, at least 1 (1: run in this process)"
        )
    return workers


def threads_per_worker(workers: int, threads: int | None = None) -> int:
    """The torch threads each of ``workers`` processes gets: this process's threads (or ``threads``) shared out,
    at least one.

    >>> threads_per_worker(2, threads=2), threads_per_worker(4, threads=2), threads_per_worker(2, threads=16)
    (1, 1, 8)
    """
    return max(1, (threads if threads is not None else torch.get_num_threads()) // workers)


def _init_worker(threads: int) -> None:
    torch.set_num_threads(threads)
    tune_allocator()


def run_jobs(
    jobs: Sequence[tuple[Callable, dict]],
    workers: int,
    *,
    cost: Sequence[float] | None = None,
    bar: tqdm | None = None,
    poll: Callable[[], int] | None = None,
    interval: float = 1.0,
) -> list:
    """Run each ``(function, kwargs)`` of ``jobs`` in one of ``workers`` spawned processes; returns their
    results in the order of ``jobs``.

    Args:
        jobs: top-level functions (so a spawned process can import them) and their keyword arguments.
        workers: processes at once (at most one per job); each gets :func:`threads_per_worker` torch threads.
        cost: each job's expected cost: the costliest start first, so the last to finish is a short one.
        bar: a progress bar that ``poll()`` (its count so far) moves every ``interval`` seconds.

    A job's exception is raised here once every job has ended, so the others' work is kept. A Ctrl-C reaches
    the workers too (one process group): each stops as its job does on Ctrl-C, and it is raised here after.
    A SIGTERM sent to this process alone (``kill PID``, a scheduler) is passed on to the workers, which stop as
    their jobs do on SIGTERM; once they have, this process ends as SIGTERM would have ended it, so no worker
    is left running on its own.
    """
    check_workers(workers)
    order = sorted(range(len(jobs)), key=lambda i: -cost[i]) if cost is not None else list(range(len(jobs)))
    results: dict[int, object] = {}
    errors: list[BaseException] = []
    interrupted = False
    count = min(workers, len(jobs)) or 1
    context = multiprocessing.get_context("spawn")
    with (
        concurrent.futures.ProcessPoolExecutor(
            count, mp_context=context, initializer=_init_worker, initargs=(threads_per_worker(count),)
        ) as pool,
        _passing_on_sigterm(pool) as terminated,
    ):
        futures = {pool.submit(jobs[i][0], **jobs[i][1]): i for i in order}
        pending = set(futures)
        while pending:
            try:
                finished, pending = concurrent.futures.wait(pending, timeout=interval)
            except KeyboardInterrupt:
                interrupted = True  # the workers got it too: wait for them to stop as their jobs do
                continue
            for future in finished:
                try:
                    results[futures[future]] = future.result()
                except BaseException as error:  # noqa: BLE001 - kept until the others end, then raised
                    errors.append(error)
            if bar is not None and poll is not None:
                bar.n = poll()
                bar.refresh()
    if terminated:
        os.kill(os.getpid(), signal.SIGTERM)  # the handler is back to what it was: end as SIGTERM ends us
    if interrupted:
        raise KeyboardInterrupt
    if errors:
        raise errors[0]
    return [results[i] for i in range(len(jobs))]


@contextlib.contextmanager
def _passing_on_sigterm(pool: concurrent.futures.ProcessPoolExecutor):
    """While the pool runs, a SIGTERM to this process is sent on to its workers, instead of ending this process at
    once and leaving them running; yields the list of signals received. In a thread other than the main one,
    where Python cannot set a signal handler, it does nothing."""
    received: list[int] = []

    def handle(signum, frame):
        received.append(signum)
        # the pool keeps its worker processes in a private dict, the only place they are listed
        for process in list(getattr(pool, "_processes", {}).values()):
            if process.is_alive():
                os.kill(process.pid, signal.SIGTERM)

    if threading.current_thread() is not threading.main_thread():
        yield received
        return
    previous = signal.signal(signal.SIGTERM, handle)
    try:
        yield received
    finally:
        signal.signal(signal.SIGTERM, previous if previous is not None else signal.SIG_DFL)
