"""The process-wide compute slots (one per core) that every session's run waits for, first come first served."""
from __future__ import annotations

import threading
from typing import Callable

from engine import study


class RunQueue:
    """Process-wide compute slots (one per core), handed out first come, first served.

    Every session's run waits here for a slot before it computes, so however many users press Run the
    server runs at most `slots` solver threads at once; the event loop (page loads, widget events) is never
    queued behind runs, it only shares the cores with them. A session runs one thing at a time, so FIFO is
    fair between sessions. A waiting run is told its place (1 = next) as the queue moves, and leaves the
    queue at once when cancelled or when its session is destroyed. A run's parallel job may `borrow` a free
    slot for as long as it runs, never one that somebody waits for.
    """

    def __init__(self, slots: int | None = None):
        import os

        self.slots = slots or os.cpu_count() or 1
        self._cond = threading.Condition()
        self._waiting: list[object] = []  # tickets, oldest first
        self._busy = 0

    def acquire(self, cancel: threading.Event, on_place: Callable[[int], None] | None = None) -> None:
        """Wait for a slot (raises study.Cancelled if `cancel` is set meanwhile); on_place(n) is called with
        the run's place in the queue (1 = next) whenever it changes."""
        ticket = object()
        with self._cond:
            self._waiting.append(ticket)
            shown = None
            try:
                while True:
                    if cancel.is_set():
                        raise study.Cancelled()
                    place = self._waiting.index(ticket) + 1
                    if self._busy < self.slots and place == 1:
                        break
                    if on_place is not None and place != shown:
                        shown = place
                        on_place(place)
                    self._cond.wait(0.2)  # wakes on release; the timeout notices a cancel
            finally:
                self._waiting.remove(ticket)
                self._cond.notify_all()
            self._busy += 1

    def borrow(self, n: int) -> int:
        """Take up to `n` more slots at once if they are free and nobody waits (a lone user's sweep uses two
        threads; a waiting user is served first). Returns how many were taken: give them back with release."""
        with self._cond:
            taken = 0 if self._waiting else max(0, min(n, self.slots - self._busy))
            self._busy += taken
            return taken

    def release(self, held: int) -> None:
        with self._cond:
            self._busy -= held
            self._cond.notify_all()

    @property
    def busy(self) -> int:
        with self._cond:
            return self._busy

    @property
    def waiting(self) -> int:
        with self._cond:
            return len(self._waiting)


QUEUE = RunQueue()
