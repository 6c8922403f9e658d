"""Where runs go: this machine's threads, or a dask.distributed cluster.

An executor applies a module-level batch function to batches of runs:

    executor.map_batches(fn, batches, on_done=None, cancel=None) -> list   (results in the order of batches)

`on_done(index, result)` is called as each batch finishes (in finishing order, from the caller's thread);
setting the `threading.Event` `cancel` cancels what has not run yet and raises `study.Cancelled`.

    LocalExecutor(workers)      threads of this process (the Numba kernels release the GIL)
    DaskExecutor(client)        one dask task per batch; a worker that dies has its tasks re-run elsewhere
    executor_from(spec)         None / "" / "threads" -> None (the caller's local default), "local" -> a
                                LocalCluster of this machine's cores, "tcp://host:8786" -> that scheduler
                                (checked by `clusters.parse_address`); spec None reads $DETF_SCHEDULER

Who may choose the scheduler, and the process-wide connections the dashboard shares, are in
`engine.parallel.clusters`.

A task should take seconds, not milliseconds: dask's per-task overhead is ~1 ms on the scheduler and more
seen from the caller, so `study.detf_runs` packs several runs into each batch. The batch function is
`engine.transient.runner.run_batch` (the batched kernel); `RunRequest` is the runner's.
"""
from __future__ import annotations

import os
import threading
import time
import uuid

from distributed import WorkerPlugin  # a declared dependency; loaded only where executors are used

from engine.errors import InputError

from engine.parallel.clusters import CONNECT_TIMEOUT, ENV_VAR, canonical, connect  # noqa: F401  (ENV_VAR re-exported)

POLL = 0.1  # s between checks of the cancel event while waiting for results
CANCEL_POLL = 0.25  # s between a worker's looks at its study's cancel event (Cancel stops a batch within ~1 s)


from engine.transient.runner import RunRequest, run_batch  # noqa: E402  (re-exported: what a batch is made of)
from engine.study import LocalThreads  # noqa: E402


def _cancelled():
    from engine.study import Cancelled

    return Cancelled()


class LocalExecutor(LocalThreads):
    """Batches in threads of this process (default: one per core): `study.LocalThreads`, the engine's own
    default, with a description and the executor protocol's close / context manager."""

    def describe(self) -> str:
        return f"this machine ({self.workers} thread{'s' if self.workers > 1 else ''})"

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class WarmUp(WorkerPlugin):
    """Worker plugin: one tiny run when a worker starts, so the kernels are compiled (or loaded from Numba's
    cache) once per worker process, before its first real task, and not inside a timed batch."""

    name = "detf-warmup"

    def __init__(self, document: dict):
        self.document = document

    def setup(self, worker=None):
        run_batch([RunRequest(tiny_document(self.document), True)])

    def teardown(self, worker=None):
        pass


def tiny_document(document: dict) -> dict:
    """The case made as cheap as possible (coarse elements, 0.2 s simulated): same kernels, same types."""
    doc = dict(document)
    doc["numerics"] = dict(document.get("numerics", {}), element_length=50.0, duration=0.2, transient=0.1,
                           sample_interval=0.005, blocks=10)
    return doc


class DaskExecutor:
    """Batches as dask.distributed tasks, one task per batch.

    `client` is a `distributed.Client` or a scheduler address ("tcp://10.0.0.5:8786"). A worker that dies
    mid-task has that task re-run on another worker by the scheduler (up to its `allowed-failures`, 3 by
    default), so the result is complete and identical. An unreachable scheduler raises InputError within
    `timeout` seconds.
    """

    def __init__(self, client, timeout: float = CONNECT_TIMEOUT, cluster=None, own: bool | None = None):
        # An address is connected here and the client is ours to close; a Client given is the caller's
        # unless `own` says otherwise.
        self._own = (not hasattr(client, "submit")) if own is None else own
        self.cluster = cluster
        self.client = connect(client, timeout) if not hasattr(client, "submit") else client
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
                    raise _cancelled()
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
                        raise _cancelled()  # even if the rest came in together: a cancel is a cancel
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


def executor_from(spec: str | None = None, timeout: float = CONNECT_TIMEOUT):
    """The executor `spec` names, for the caller to close (see the module docstring); None means the
    caller's local default. A bad address is InputError naming it, before any connection is tried."""
    if spec is None:
        spec = os.environ.get(ENV_VAR, "")
    spec = canonical(spec)
    if spec == "threads":
        return None
    if spec == "local":
        cluster, client = local_cluster()
        return DaskExecutor(client, cluster=cluster)
    return DaskExecutor(spec, timeout=timeout)


def describe(executor) -> str:
    """Where runs go, for the user."""
    return "this machine (threads)" if executor is None else executor.describe()
