"""The per-session background Runner: a session's run in a thread of its own, with progress, cancel and the
results handed back to the page.

The solver runs in a `threading.Thread` per run (the Numba kernels release the GIL, so two sessions
simulate at once and the server's event loop stays free). Each run first waits for a compute slot
(`runs.queue.QUEUE`). Results go back to the session on the server's event loop
(`pn.state.execute(..., schedule=True)` under the session's document), so the browser sees them; without a
server (tests, notebooks) they are applied directly. Progress is reported the same way.
"""
from __future__ import annotations

import logging
import threading
import time

import param

from dashboard.runs.jobs import Job
from dashboard.runs.queue import LOOP_BEAT, QUEUE
from engine import study
from engine.errors import InputError

log = logging.getLogger(__name__)
# One line per finished run in the server's log (its engine work against its wall time), whatever the root
# logger's level (panel serve sets only Bokeh's): benchmarks/bench_dashboard.py reads it.
timing_log = logging.getLogger("detf.timing")
timing_log.setLevel(logging.INFO)

CLOSED_TAB_GRACE_S = 1.0  # a run whose tab has had no connection this long stops (a reload reconnects sooner)


def warm_up_in_background() -> None:
    """Compile (or load from the cache) the engine's kernels in a thread of their own, so the first Run does not
    wait for them. Once per server process: `engine.transient.runner.warm_up` returns at once after the first."""
    from engine.transient import runner as engine_runner

    threading.Thread(target=engine_runner.warm_up, daemon=True, name="detf-warm-up").start()


class Runner(param.Parameterized):
    """Runs a list of jobs for one session in a background thread, with progress and cancel.

    A run's results replace the session's previous ones together, when all its jobs are done (until then the
    views draw `partial`); a cancel or an error keeps the previous set (and resets the progress bar).
    """

    running = param.Boolean(default=False, doc="A run is in progress.")
    progress = param.Integer(default=0, bounds=(0, 100), doc="Overall progress of the run, percent.")
    status = param.String(default="Ready: press Run.", doc="What the runner is doing, for the user.")
    partial = param.Dict(default={}, doc="The running run's results so far, to draw before it ends: its finished "
                                         "jobs' results and the unfinished sweep's points by result name, and "
                                         "'case', the case it runs. Empty when no run goes on.")

    def __init__(self, session, **params):
        import panel as pn

        super().__init__(**params)
        self.session = session
        self._doc = pn.state.curdoc  # the session's document when built by a server, else None
        self._cancel = threading.Event()
        self._thread: threading.Thread | None = None
        self._last_post = self._last_partial = 0.0
        self._post_lock = threading.RLock()  # RLock: without a server a post runs its fn at once, which may post
        self._pending = None  # the latest progress report, waiting for its turn (see post)
        self._closed = False
        self.queue = QUEUE
        if self._doc is not None:
            LOOP_BEAT.start()  # built on the server's loop: its heartbeat, for work that holds the GIL
            # A closed tab: the run watches its connection (`_watch_connection`) and Bokeh later destroys the
            # session; either way its run stops as on Cancel, so an abandoned run does not keep the CPU busy.
            self._doc.on_session_destroyed(self._session_destroyed)

    @property
    def served(self) -> bool:
        """The runner belongs to a served session (else, in tests and notebooks, a run may as well block)."""
        return self._doc is not None

    def _session_destroyed(self, session_context) -> None:
        self._closed = True
        self._cancel.set()

    def _connections(self) -> int | None:
        """Browser connections of this session (None without a server). Bokeh's ServerSession counts them;
        the session context exposes it only privately, hence the guard."""
        ctx = getattr(self._doc, "session_context", None) if self._doc is not None else None
        session = getattr(ctx, "_session", None)
        return getattr(session, "connection_count", None)

    def _watch_connection(self, cancel: threading.Event, run: threading.Thread) -> None:
        """While a run goes on, stop it like Cancel once its tab has been closed for CLOSED_TAB_GRACE_S.

        Bokeh destroys a session only after --unused-session-lifetime without a connection, and that lifetime
        must stay long (a session not yet connected counts as unused too: a short one discards pages that are
        slow to load). So the run watches its own connection instead."""
        gone_since = None
        while run.is_alive() and not cancel.wait(0.25):
            n = self._connections()
            if n is None or n > 0:
                gone_since = None
                continue
            gone_since = gone_since or time.monotonic()
            if time.monotonic() - gone_since >= CLOSED_TAB_GRACE_S:
                self._closed = True
                cancel.set()

    # -------------------------------------------------------------- posting to the session
    PROGRESS_INTERVAL_S = 0.4  # progress reports reach the page at most this often (the latest one always does)

    def post(self, fn, *, throttle: bool = False) -> None:
        """Run `fn` on the session's event loop (or now, without a server). Throttled posts (progress) go at
        most once per PROGRESS_INTERVAL_S: one that comes sooner waits and is replaced by any later one, so the
        latest report is always shown, and a plain post (a job starting, the end) drops a waiting report.
        Each report costs the shared event loop a Bokeh change and a websocket message (≈ 20-50 ms on this
        machine under load): a report every 0.15 s took 1.7 s of a 2.8 s Run's loop time."""
        if not throttle:
            with self._post_lock:
                self._pending = None  # a newer state than the waiting report
                self._send(fn)
            return
        now = time.monotonic()
        with self._post_lock:
            waiting = self._pending is not None
            self._pending = fn
            if waiting:
                return  # the timer already set sends this one
            wait = self._last_post + self.PROGRESS_INTERVAL_S - now
            if wait <= 0:
                self._pending = None
                self._last_post = now
                self._send(fn)
                return
        timer = threading.Timer(wait, self._send_pending)
        timer.daemon = True
        timer.start()

    def _send_pending(self) -> None:
        with self._post_lock:
            fn, self._pending = self._pending, None
            if fn is not None:
                self._last_post = time.monotonic()
                self._send(fn)

    def _send(self, fn) -> None:
        if self._closed:
            return  # the session is gone: nothing to show
        if self._doc is None:
            fn()
            return
        import panel as pn
        from panel.io.state import set_curdoc

        with set_curdoc(self._doc):
            pn.state.execute(fn, schedule=True)

    # -------------------------------------------------------------- running
    def start(self, jobs: list[Job], blocking: bool = False) -> bool:
        """Start `jobs` (in order) on the session's current case. False if a run is already going."""
        if self._thread is not None and self._thread.is_alive():
            self.session.notify("warning", "A run is in progress: wait for it or press Cancel.")
            return False
        self._cancel = threading.Event()
        self.param.update(running=True, progress=0, status="Starting…")
        if blocking:
            self._work(jobs, self._cancel)
            return True
        self._thread = threading.Thread(target=self._work, args=(jobs, self._cancel), daemon=True,
                                        name="detf-run")
        self._thread.start()
        if self._connections() is not None:
            threading.Thread(target=self._watch_connection, args=(self._cancel, self._thread), daemon=True,
                             name="detf-run-watch").start()
        return True

    def cancel(self) -> None:
        if self.running:
            self._cancel.set()
            self.param.update(status="Cancelling…", progress=0)

    def wait(self, timeout: float | None = None) -> bool:
        """Join the run's thread (tests). True if it finished."""
        if self._thread is not None:
            self._thread.join(timeout)
            return not self._thread.is_alive()
        return True

    def _work(self, jobs: list[Job], cancel: threading.Event) -> None:
        """Run the jobs in order, keeping their results staged: they are shown as they come (`partial`),
        and go into the session together when the last job ends (one update of the session), so a cancel or
        an error drops them all and the previous results come back intact as a set. (Finished jobs are still
        cached: a re-run is quick.)"""
        total = max(1e-9, sum(j.seconds for j in jobs))
        done_before = 0.0
        case = self.session.case
        staged = {}
        cached = all(j.runs == 0 for j in jobs)

        def place(n):
            text = (f"Waiting for a free compute slot: place {n} in the queue "
                    f"(the server runs {self.queue.slots} at a time).")
            self.post(lambda: self._progress(cancel, None, text))
        for job in jobs:
            if job.before is not None and not self._attempt(job, lambda job=job: job.before(cancel))[0]:
                return
        try:
            if not cached:
                self.queue.acquire(cancel, place)
        except study.Cancelled:
            self._finish("warning", "Run cancelled: previous results kept.")
            return
        t0 = time.perf_counter()
        try:
            self._compute(jobs, cancel, total, done_before, case, staged, t0, cached)
        finally:
            if not cached:
                self.queue.release(1)

    def _compute(self, jobs, cancel, total, done_before, case, staged, t0, cached) -> None:
        engine_s = 0.0  # wall time inside the jobs' compute (the engine's work), for the server log
        for i, job in enumerate(jobs):
            prefix = f"{job.label}" + (f" (step {i + 1}/{len(jobs)})" if len(jobs) > 1 else "")

            def progress(done, n, text=None, job=job, prefix=prefix, before=done_before):
                # done, n: simulated seconds of this job so far and expected (or the job's own unit, then
                # `text` says what was done); the bar's share of it is job.seconds of the run's total.
                if cancel.is_set():
                    return
                frac = min(1.0, (before + job.seconds * min(1.0, done / max(n, 1e-9))) / total)
                text = f"{prefix}: " + (text or f"{done:.0f} of ~{n:.0f} simulated s")
                self.post(lambda: self._progress(cancel, int(100 * frac), text), throttle=True)

            start = int(100 * done_before / total)
            self.post(lambda prefix=prefix, start=start: self._progress(cancel, start, f"{prefix}…"))
            # A parallel job borrows a free slot for its second thread, only for as long as it runs: the
            # one-thread jobs (the DETF pair) must not keep a slot idle that a waiting user could use.
            borrowed = self.queue.borrow(1) if job.parallel and not cached else 0
            kwargs = {"workers": 1 + borrowed} if job.parallel else {}
            if job.partial is not None:
                rows = []

                def on_result(row, job=job, rows=rows):
                    rows.append(row)
                    self._post_partial(cancel, staged, case, job, rows, throttle=True)
                kwargs["on_result"] = on_result
            def compute(job=job, kwargs=kwargs, borrowed=borrowed):
                try:
                    if cancel.is_set():
                        raise study.Cancelled()
                    return job.compute(progress, cancel, **kwargs)
                finally:
                    self.queue.release(borrowed)
            started = time.perf_counter()
            ok, result = self._attempt(job, compute)
            if not ok:
                return
            engine_s += time.perf_counter() - started
            done_before += job.seconds
            staged.update(result if job.result_name is None else {job.result_name: result})
            if i + 1 < len(jobs):
                self._post_partial(cancel, staged, case)  # this job's result on screen while the next runs
        elapsed = time.perf_counter() - t0
        # benchmarks/bench_dashboard.py reads this line: a Run's click-to-done against its engine work
        timing_log.info("run timing: engine %.3f s, done in %.3f s%s", engine_s, elapsed, " (cache)" if cached else "")
        self._finish("success", f"Done in {elapsed:.1f} s" + (" (from cache)" if cached else "") + ".",
                     results=staged, case=case)

    def _attempt(self, job: Job, fn) -> tuple[bool, object]:
        """(True, fn()) for `job`; on a cancel or an error, the run's end message (previous results kept) and
        (False, None)."""
        try:
            return True, fn()
        except study.Cancelled:
            self._finish("warning", "Run cancelled: previous results kept.")
        except (InputError, ValueError) as exc:
            self._finish("danger", f"Run failed ({job.label}): {exc}. Previous results kept.")
        except Exception as exc:  # the server must keep serving whatever the engine does
            log.exception("run failed")
            self._finish("danger", f"Run failed ({job.label}): unexpected {type(exc).__name__}: {exc}. "
                                   "Previous results kept.")
        return False, None

    PARTIAL_INTERVAL_S = 0.5  # a streaming sweep redraws at most this often (the last points come with its end)

    def _post_partial(self, cancel, staged, case, job=None, rows=None, throttle=False) -> None:
        """Show the finished jobs' results and, with `job`, its `rows` so far (throttled: at most one redraw
        per PARTIAL_INTERVAL_S, so streaming does not itself hold up the event loop)."""
        if throttle:
            now = time.monotonic()
            if now - self._last_partial < self.PARTIAL_INTERVAL_S:
                return
            self._last_partial = now
        shown = dict(staged, case=case)
        if job is not None:
            made = job.partial(list(rows))
            shown.update(made if job.result_name is None else {job.result_name: made})

        def apply():
            if not (cancel.is_set() or not self.running):
                self.partial = shown
        self.post(apply)

    def _progress(self, cancel: threading.Event, value, text) -> None:
        if cancel.is_set() or not self.running:
            return  # a late post of a cancelled run must not overwrite "Cancelling…" / the reset bar
        self.param.update(**({} if value is None else {"progress": value}), status=text)

    def _finish(self, kind: str, text: str, results=None, case=None) -> None:
        def apply():
            if results:
                with param.parameterized.discard_events(self):
                    self.partial = {}  # the views redraw once, from the session's new results
                self.session.set_results(results, case)
            else:
                self.partial = {}  # back to the previous results
            self.param.update(running=False, status=text, progress=100 if kind == "success" else 0)
            if kind != "success":
                self.session.notify(kind, text)
        self.post(apply)


class TabOutbox:
    """What a tab's own Runner reads the case from, tells the user through, and hands its results to: the
    session's case and messages, and the tab's `show(results, case)` (the session's own results are not
    touched). The Torque & drag and Rig data tabs run their work this way."""

    def __init__(self, view):
        self._view = view

    @property
    def case(self):
        return self._view.session.case

    def notify(self, kind: str, text: str) -> None:
        self._view.session.notify(kind, text)

    def set_results(self, results: dict, case) -> None:
        self._view.show(results, case)

