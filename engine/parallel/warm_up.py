"""The dask worker plugin that compiles the kernels once per worker process (`WarmUp`).

Apart from `engine.parallel.executors` because a worker plugin must subclass distributed's `WorkerPlugin`,
and importing distributed takes about a second: the executors module, which holds the engine's default
threads, stays free of it; `DaskExecutor.warm_up` imports this module when it registers the plugin.
"""
from __future__ import annotations

from distributed import WorkerPlugin

from engine.transient.runner import RunRequest, run_batch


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
