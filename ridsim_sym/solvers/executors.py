"""Executors for many independent jobs: a local process pool, or Dask distributed.

Both take a picklable function and a list of job arguments and yield (index, result) as jobs
finish, in whatever order they finish. Jobs run in separate worker processes that live for the
whole map, so a worker keeps whatever it loaded (a compiled model) from one job to the next.
Dask is optional: `pip install distributed` (the `dask` extra).
"""
from __future__ import annotations

import logging
import multiprocessing
import os
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager, nullcontext
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass

from ..errors import InputError


@dataclass
class WorkerDied:
    """The result of a job whose worker process died under it (a signal, the out-of-memory
    killer, a crash in compiled code) on each of its tries."""

    message: str


class LocalPool:
    """`workers` processes on this machine (spawned: a fresh interpreter each, no forked
    compiled-library state). A worker that dies (a signal, the out-of-memory killer, a crash in
    compiled code) breaks the whole pool, so the jobs left unfinished then run one at a time,
    each in a fresh worker of its own, at most TRIES times: the job that kills its worker comes
    back as a WorkerDied, the others as usual. Workers end themselves when the parent dies."""

    TRIES = 2

    def __init__(self, workers: int = 2):
        if workers < 1:
            raise InputError(f"--workers must be at least 1, got {workers}")
        self.workers = workers
        self.name = f"local pool, {workers} worker{'s' if workers > 1 else ''}"
        self._kept = None          # the pool kept open between maps (kept_open), if any

    @contextmanager
    def kept_open(self):
        """Within the block, every map runs on one pool whose workers (and what they loaded)
        last from map to map: for a job of many small maps (an optimisation's designs), which
        would otherwise start fresh workers for each."""
        self._kept = _new_pool(self.workers)
        try:
            yield self
        finally:
            self._kept.shutdown(cancel_futures=True)
            self._kept = None

    def map_unordered(self, function, jobs):
        jobs = dict(enumerate(jobs))
        unfinished = set(jobs)
        for index, result in _pool(function, jobs, self.workers, self._kept):
            unfinished.discard(index)
            yield index, result
        if unfinished and self._kept is not None:   # it broke: the next map gets a new one
            self._kept.shutdown(cancel_futures=True)
            self._kept = _new_pool(self.workers)
        for index in sorted(unfinished):                     # the pool broke: one by one
            for _ in range(self.TRIES):
                done = list(_pool(function, {index: jobs[index]}, 1))
                if done:
                    yield done[0]
                    break
            else:
                yield index, WorkerDied(f"its worker process died on each of {self.TRIES} "
                                        "tries (a signal, out of memory, or a crash)")


def _new_pool(workers: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_end_with_parent, initargs=(os.getpid(),))


def _pool(function, jobs: dict, workers: int, kept=None):
    """(index, result) of `jobs` run on a fresh pool (or on `kept`, left open), as they
    finish, until all are done or a worker dies (the pool is then broken: the rest are not
    yielded)."""
    with (nullcontext(kept) if kept is not None else _new_pool(workers)) as pool:
        try:
            futures = {pool.submit(function, job): index for index, job in jobs.items()}
        except BrokenProcessPool:
            return
        for future in as_completed(futures):
            try:
                result = future.result()
            except BrokenProcessPool:
                return
            yield futures[future], result


def _end_with_parent(parent: int):
    """In a pool worker: exit as soon as the parent process is gone (it was killed: nobody will
    collect this worker's results)."""
    def watch():
        while True:
            time.sleep(1.0)
            if os.getppid() != parent:
                os._exit(1)
    threading.Thread(target=watch, daemon=True).start()


# the local cluster's worker settings (DaskCluster.kept_open says why)
QUIET_WORKERS = {"distributed.worker.profile.enabled": False,
                 "distributed.admin.tick.interval": "1000ms",
                 "distributed.worker.memory.monitor-interval": "1000ms",
                 "distributed.admin.system-monitor.interval": "2000ms"}


class DaskCluster:
    """Dask distributed: the scheduler at `address`, or a local cluster of `workers` processes
    (one thread each: a compiled model is not shared between threads) started for the map."""

    def __init__(self, address: str | None = None, workers: int = 2):
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise InputError("Dask is not installed: pip install 'ridsim_sym[dask]' "
                             "(or distributed)") from None
        if address is None and workers < 1:
            raise InputError(f"--workers must be at least 1, got {workers}")
        self.address, self.workers = address, workers
        self._client = None        # the client of the block kept open, if any
        self.name = (f"Dask scheduler {address}" if address
                     else f"local Dask cluster, {workers} worker{'s' if workers > 1 else ''}")

    @contextmanager
    def kept_open(self):
        """Within the block, one client (and local cluster) serves every map."""
        import dask
        from distributed import Client, LocalCluster
        cluster = None
        if self.address is None:
            # A run's CVODE calls back into Python 30 000 times a second, so whatever else
            # wakes in a worker contends with it for the GIL: the statistical profiler (a
            # stack sample every 10 ms; the M113A1's NRMM job on two workers: 102 s with it,
            # 85 s without, against 73 s on the pool) and the event loop's own timers (its
            # health tick every 20 ms, the memory monitor's 100 ms, the system monitor's
            # 500 ms: bench's scaling job 26.1 s as they are, 22.4-23.4 s at 1 s, 1 s and
            # 2 s, the pool 18-19 s). Off, and slowed: a worker's memory limit then acts
            # within a second.
            with dask.config.set(QUIET_WORKERS):
                cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                       processes=True, dashboard_address=":0",
                                       silence_logs=logging.ERROR)
        try:
            with Client(self.address or cluster, timeout="30s") as client:
                self._client = client
                yield self
        except OSError as error:
            raise InputError(f"cannot reach the Dask scheduler {self.address}: {error}") from None
        finally:
            self._client = None
            if cluster is not None:
                cluster.close()

    def map_unordered(self, function, jobs):
        from distributed import as_completed as dask_completed
        if self._client is None:                  # a client (and cluster) for this map alone
            with self.kept_open():
                yield from self.map_unordered(function, jobs)
            return
        # pure=False: two equal jobs are still two runs
        futures = {self._client.submit(function, job, pure=False): index
                   for index, job in enumerate(jobs)}
        for future in dask_completed(futures):
            yield futures[future], future.result()
