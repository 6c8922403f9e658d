"""Where runs go: this machine's threads, or a dask.distributed cluster.

An executor applies a module-level batch function to batches of runs:

    executor.map_batches(fn, batches, on_done=None, cancel=None) -> list   (results in the order of batches)

`on_done(index, result)` is called as each batch finishes (in finishing order, from the caller's thread);
setting the `threading.Event` `cancel` cancels what has not run yet and raises `Cancelled`
(engine.transient.run).

    LocalThreads(workers)       threads of this process (the Numba kernels release the GIL): the engine's
                                default when a study is given no executor
    LocalExecutor(workers)      the same threads as a closable executor with a description (CLI, dashboard)
    DaskExecutor(client)        one dask task per batch; a worker that dies has its tasks re-run elsewhere
    local_cluster(workers)      a LocalCluster of worker processes on this machine, and its Client

Which scheduler runs go to, who may choose it, how it is reached (bounded connecting) and the executor a
spec names (`executor_from`, the process-wide `shared` ones) are in `engine.parallel.clusters`, above this.

A task should take seconds, not milliseconds: dask's per-task overhead is ~1 ms on the scheduler and more
seen from the caller, so `study.detf_runs` packs several runs into each batch. The batch function is
`engine.transient.runner.run_batch` (the batched kernel); `RunRequest` is the runner's.

`distributed` is imported only where a dask executor is made or used (it takes about a second to load), so
that a study on this machine's threads, the default, does not pay for it.
"""
from __future__ import annotations

import os
import threading
import time
import uuid
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait

from engine.errors import InputError
from engine.transient.run import Cancelled
from engine.transient.runner import RunRequest

POLL = 0.1  # s between checks of the cancel event while waiting for results
CANCEL_POLL = 0.25  # s between a worker's looks at its study's cancel event (Cancel stops a batch within ~1 s)


class LocalThreads:
    """Batches in threads of this process (the kernels release the GIL): what a study uses when it is given
    no executor.

    map_batches(fn, batches, on_done=None, cancel=None) -> list applies `fn` to each batch, returns the results
    in batch order, calls on_done(index, result) as each batch finishes, and raises Cancelled when the
    threading.Event `cancel` is set (a batch already running stops at its next check only if `fn` watches the
    event too). `in_process = True`: `fn` may carry callbacks and events (nothing is pickled).
    """

    in_process = True

    def __init__(self, workers: int | None = None):
        self.workers = max(1, int(workers or os.cpu_count() or 1))

    def map_batches(self, fn, batches, on_done=None, cancel=None) -> list:
        batches = list(batches)
        results = [None] * len(batches)
        pool = ThreadPoolExecutor(max_workers=min(self.workers, max(1, len(batches))))
        try:
            index = {pool.submit(fn, b): i for i, b in enumerate(batches)}
            pending = set(index)
            while pending:
                if cancel is not None and cancel.is_set():
                    raise Cancelled()
                done, pending = wait(pending, timeout=0.1, return_when=FIRST_COMPLETED)
                for f in done:
                    i = index[f]
                    results[i] = f.result()
                    if on_done is not None:
                        on_done(i, results[i])
                    if cancel is not None and cancel.is_set():
                        raise Cancelled()  # even if the rest came in together: a cancel is a cancel
        finally:
            # A batch already running finishes in its thread (a thread cannot be stopped); the rest is dropped.
            pool.shutdown(wait=False, cancel_futures=True)
        return results


class LocalExecutor(LocalThreads):
    """Batches in threads of this process (default: one per core): `LocalThreads`, the engine's own default,
    with a description and the executor protocol's close / context manager."""

    def describe(self) -> str:
        return f"this machine ({self.workers} thread{'s' if self.workers > 1 else ''})"

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class DaskExecutor:
    """Batches as dask.distributed tasks, one task per batch.

    `client` is a `distributed.Client` (to reach a scheduler by its address within a bounded time, see
    `clusters.connect`; `clusters.executor_from` does both). It stays the caller's unless `own`: then `close`
    closes it. A worker that dies mid-task has that task re-run on another worker by the scheduler (up to its
    `allowed-failures`, 3 by default), so the result is complete and identical.
    """

    def __init__(self, client, cluster=None, own: bool = False):
        self._own = own
        self.cluster = cluster
        self.client = client
        self.address = self.client.scheduler.address if self.client.scheduler else str(client)
        self._warmed = False

    @property
    def workers(self) -> int:
        """Threads over all workers now connected (at least 1)."""
        try:
            return max(1, sum(self.client.nthreads().values()))
        except Exception:
            return 1

    def describe(self) -> str:
        where = "local dask cluster" if self.cluster is not None else "dask scheduler"
        return f"{where} {self.address} ({self.workers} worker thread{'s' if self.workers > 1 else ''})"

    def warm_up(self, document: dict) -> None:
        """Compile the kernels on every worker (and on each that joins later): a worker plugin."""
        from engine.parallel.warm_up import WarmUp

        if not self._warmed:
            try:
                self.client.register_plugin(WarmUp(document), name=WarmUp.name)
            except (OSError, TimeoutError) as exc:
                # A worker that went away mid-broadcast (killed, restarting) gets the plugin when it joins
                # again; warming up saves time, it is not needed for a correct result.
                import logging

                logging.getLogger(__name__).warning("warm-up plugin not registered everywhere: %s", exc)
            self._warmed = True

    def map_batches(self, fn, batches, on_done=None, cancel=None) -> list:
        from distributed import as_completed

        batches = list(batches)
        first = next((b[0] for b in batches if b), None)
        if isinstance(first, RunRequest) or hasattr(first, "document"):
            self.warm_up(first.document)
        # pure=False: every batch is its own task even if two are equal; the keys are unique per call.
        # Each task watches a dask Event named for this call, so Cancel stops the batches already running
        # on the workers too, not only the queued ones (a batch can be minutes of CPU).
        from distributed import Event

        stop = Event(f"detf-cancel-{uuid.uuid4().hex}", client=self.client)
        futures = self.client.map(watched, [fn] * len(batches), batches, [stop.name] * len(batches), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        results = [None] * len(batches)
        ac = as_completed(futures, loop=self.client.loop)
        try:
            left = len(futures)
            while left:
                if cancel is not None and cancel.is_set():
                    raise Cancelled()
                ready = ac.next_batch(block=False)
                if not ready:
                    if self.client.status not in ("running", "connecting"):
                        raise InputError(f"scheduler {self.address}: lost the connection to the scheduler")
                    time.sleep(POLL)
                    continue
                for f in ready:
                    i = index[f.key]
                    results[i] = f.result()  # re-raises a task's own exception (e.g. InputError) here
                    left -= 1
                    if on_done is not None:
                        on_done(i, results[i])
                    if cancel is not None and cancel.is_set():
                        raise Cancelled()  # even if the rest came in together: a cancel is a cancel
        except BaseException:
            stop.set()  # running batches stop at their next check (within CANCEL_POLL + a chunk)
            self.client.cancel(futures)  # queued tasks are dropped
            raise
        finally:
            del futures, ac
        return results

    def close(self) -> None:
        if self._own or self.cluster is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def watched(fn, batch, event_name: str):
    """Run `fn(batch, cancel=...)` on a dask worker, its cancel set once the dask Event `event_name` is: a
    thread on the worker looks every CANCEL_POLL s, so a cancelled study frees the worker within about 1 s.
    A batch function without a `cancel` argument is called as fn(batch) and runs to its end."""
    import inspect

    from distributed import Event, get_client

    if "cancel" not in inspect.signature(fn).parameters:
        return fn(batch)

    cancel, finished = threading.Event(), threading.Event()
    # The worker's client, taken here in the task's thread: an Event made in the watching thread would find none.
    remote = Event(event_name, client=get_client())

    def watch():
        while not finished.is_set():
            try:
                if remote.wait(CANCEL_POLL):
                    cancel.set()
                    return
            except Exception:  # the scheduler went away: the task is lost anyway, the run goes on
                finished.wait(CANCEL_POLL)

    threading.Thread(target=watch, daemon=True, name="detf-cancel-watch").start()
    try:
        return fn(batch, cancel=cancel)
    finally:
        finished.set()


def local_cluster(workers: int | None = None, threads: int = 1):
    """A LocalCluster on 127.0.0.1 of `workers` processes (default: this machine's cores), no dashboard."""
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=max(1, int(workers or os.cpu_count() or 1)), threads_per_worker=threads,
                           processes=True, host="127.0.0.1", dashboard_address=None)
    return cluster, Client(cluster, set_as_default=False)
