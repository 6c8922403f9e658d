"""A function held in its worker thread until the test lets it go: a large upload's read, made to last."""
from __future__ import annotations

import threading
from types import SimpleNamespace


def hold(monkeypatch, module, name: str) -> SimpleNamespace:
    """Replace `module.name` by a version that sets `started`, waits (≤ 20 s) for the test to set `gate`, runs
    the real function and sets `finished`. Returns the three events (gate, started, finished)."""
    gate, started, finished = threading.Event(), threading.Event(), threading.Event()
    real = getattr(module, name)

    def held(*args, **kwargs):
        started.set()
        gate.wait(20)
        try:
            return real(*args, **kwargs)
        finally:
            finished.set()
    monkeypatch.setattr(module, name, held)
    return SimpleNamespace(gate=gate, started=started, finished=finished)
