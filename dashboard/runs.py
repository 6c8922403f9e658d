"""Running the engine off the page: a per-session background runner and a process-wide result cache.

The solver runs in a `threading.Thread` per run (the Numba kernels release the GIL, so two sessions
simulate at once and the server's event loop stays free). Results go back to the session on the server's
event loop (`pn.state.execute(..., schedule=True)` under the session's document), so the browser sees
them; without a server (tests, notebooks) they are applied directly. Progress is reported the same way.

Results are cached process-wide by what determines them: the case's content hash plus what was asked
(DETF, or a sweep's key, values and series). Baseline runs (no tool) are cached separately by
`study.baseline_key`, so a placement sweep, a frequency sweep and the DETF at the current placement all
share one baseline. Both caches are bounded and thread-safe.
"""
from __future__ import annotations

import logging
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Callable

import param

from engine import study
from engine.case import Case
from engine.errors import InputError

log = logging.getLogger(__name__)


class ResultCache:
    """A bounded, thread-safe LRU mapping (key -> result)."""

    def __init__(self, max_items: int = 64):
        self.max_items = max_items
        self._data: OrderedDict = OrderedDict()
        self._lock = threading.Lock()
        self.hits = self.misses = 0

    def get(self, key):
        with self._lock:
            if key in self._data:
                self._data.move_to_end(key)
                self.hits += 1
                return self._data[key]
            self.misses += 1
            return None

    def put(self, key, value) -> None:
        with self._lock:
            self._data[key] = value
            self._data.move_to_end(key)
            while len(self._data) > self.max_items:
                self._data.popitem(last=False)

    def __contains__(self, key) -> bool:
        with self._lock:
            return key in self._data

    def __len__(self) -> int:
        with self._lock:
            return len(self._data)

    def clear(self) -> None:
        with self._lock:
            self._data.clear()
            self.hits = self.misses = 0


class BaselineStore(dict):
    """The dict `study.sweep(baselines=...)` reads and fills, bounded (oldest dropped) and locked on write.

    A race between two sessions needing the same baseline costs a duplicate run, never a wrong result:
    equal keys mean equal baselines.
    """

    def __init__(self, max_items: int = 48):
        super().__init__()
        self.max_items = max_items
        self._lock = threading.Lock()

    def __setitem__(self, key, value):
        with self._lock:
            super().__setitem__(key, value)
            while len(self) > self.max_items:
                super().__delitem__(next(iter(self)))


RESULTS = ResultCache()
BASELINES = BaselineStore()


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
CLOSED_TAB_GRACE_S = 1.0  # a run whose tab has had no connection this long stops (a reload reconnects sooner)


def detf_key(case: Case):
    return ("detf", case.key)


def sweep_key(case: Case, key: str, values, series):
    # The swept key's own value in the case does not matter: hash the case with it set to the first value.
    base = case.with_value(key, values[0]).key
    s = None if series is None else (series[0], tuple(float(v) for v in series[1]))
    return ("sweep", base, key, tuple(float(v) for v in values), s)


def numbers_only(case: Case) -> Case:
    """`case` without its per-session text (survey reader notes, which may quote a private file's preamble).

    Cached results are shared between sessions whose cases have equal numbers, so they are computed from this:
    their notes then say only what the numbers determine. Each session shows its own case's notes.
    """
    from dataclasses import replace

    return replace(case, notes=tuple(n for n in case.notes if n not in case.survey.notes),
                   survey=replace(case.survey, notes=()))


def run_detf(case: Case, progress=None, cancel=None) -> study.Detf:
    """DETF at the case's placement (cached); progress(done, total) in simulated seconds (estimated)."""
    case = numbers_only(case)
    k = detf_key(case)
    hit = RESULTS.get(k)
    if hit is not None:
        return hit
    bk = study.baseline_key(case)
    base = BASELINES.get(bk)
    if base is not None and base.friction is None:
        base = None  # a sweep's baseline: rerun it recording the friction means (the gain view needs them)
    seconds = (1 if base is not None else 2) * study.expected_duration(case)

    def frac(f):
        # study.detf reports the fraction of the runs it makes (1 with a baseline given, else 2).
        if progress is not None:
            progress(f * seconds, seconds)

    d = study.detf(case, baseline=base, progress=frac, cancel=cancel, diagnostics=True)
    BASELINES[bk] = d.baseline
    RESULTS.put(k, d)
    return d


def run_sweep(case: Case, key: str, values, series=None, progress=None, cancel=None, workers: int = 1,
              on_result=None) -> study.Sweep:
    """A DETF sweep (cached); progress(done, total) in simulated seconds; on_result(row) as each
    point is ready (study.sweep's streaming rows, for a curve that fills in)."""
    return run_sweeps(case, [("sweep", key, values, series)], progress, cancel, workers,
                      None if on_result is None else (lambda _, row: on_result(row)))["sweep"]


def run_sweeps(case: Case, specs, progress=None, cancel=None, workers: int = 1, on_result=None) -> dict:
    """Several DETF sweeps, each cached, the ones not cached through ONE pool of workers (`study.sweeps`: the
    shorter sweep does not leave a core idle while the longer finishes). specs: (name, key, values, series);
    returns {name: Sweep}. progress(done, total) in simulated seconds; on_result(name, row) as points finish."""
    case = numbers_only(case)
    out, todo = {}, []
    for name, key, values, series in specs:
        hit = RESULTS.get(sweep_key(case, key, values, series))
        if hit is not None:
            out[name] = hit
        else:
            todo.append((name, key, values, series))
    if todo:
        # study.sweeps reports simulated seconds (done, expected total): the bar advances with simulated time.
        done = study.sweeps(case, [(key, values, series) for _, key, values, series in todo], workers=workers,
                            cancel=cancel, baselines=BASELINES,
                            on_result=None if on_result is None else (lambda i, row: on_result(todo[i][0], row)),
                            progress=None if progress is None else (lambda d, total, msg: progress(d, total)))
        for (name, key, values, series), result in zip(todo, done):
            RESULTS.put(sweep_key(case, key, values, series), result)
            out[name] = result
    return {name: out[name] for name, *_ in specs}


@dataclass
class Job:
    """One step of a run: `label` for the progress text, `compute(progress, cancel)` -> result, stored in the
    session as `result_name` (None: the result is a dict of them, {result_name: result}, and so is what
    `partial` returns). `runs` estimates the engine runs it needs, `seconds` their simulated seconds (the
    overall progress bar's share of the job)."""

    label: str
    result_name: str
    compute: Callable
    runs: float
    parallel: bool = False  # compute(progress, cancel, workers=n) can use n threads
    # partial(rows) -> the result to show while the job runs, from the rows finished so far; the job's
    # compute then takes on_result=callback(row) too (a sweep's points as they finish).
    partial: Callable | None = None
    seconds: float = 0.0
    # before(cancel): set-up that must not hold a compute slot (connecting to a cluster), run in the run's
    # thread before the run queues for one; an InputError there fails the run like one from compute.
    before: Callable | None = None


def detf_job(case: Case) -> Job:
    cached = detf_key(case) in RESULTS
    runs = 0 if cached else (1 if study.baseline_key(case) in BASELINES else 2)
    return Job("WOB with and without the tool", "detf",
               lambda progress, cancel: run_detf(case, progress, cancel), runs,
               seconds=runs * study.expected_duration(case))


def partial_sweep(case: Case, key: str, values, series, overlay=None):
    """rows -> the sweep finished so far (its table; no recommendation yet), for a curve that fills in.
    A placement sweep's quarter-wave lines are known before it runs: they show from the first point."""
    import pandas as pd

    if overlay is None and key == "oscillator.distance_from_bit":
        overlay = study.quarter_wave_lines(case, max(values))
    return lambda rows: study.Sweep(key=key, values=tuple(values), series_key=None if series is None else series[0],
                                    table=pd.DataFrame(rows), overlay=overlay)


def sweep_job(case: Case, spec: dict, result_name: str, label: str) -> Job:
    key, values, series = spec["key"], spec["values"], spec["series"]
    cached = sweep_key(case, key, values, series) in RESULTS
    n = len(values) * (1 if series is None else len(series[1]))
    runs = 0 if cached else n + 1
    return Job(label, result_name,
               lambda progress, cancel, workers=1, on_result=None: run_sweep(case, key, values, series, progress,
                                                                             cancel, workers, on_result),
               runs, parallel=True, partial=partial_sweep(case, key, values, series),
               seconds=runs * study.expected_duration(case))


def sweeps_job(case: Case, named_specs: list, label: str) -> Job:
    """The sweeps of `named_specs` [(result_name, spec)] as one job, their runs through one pool of workers."""
    specs = [(name, spec["key"], spec["values"], spec["series"]) for name, spec in named_specs]
    runs = sum(0 if sweep_key(case, key, values, series) in RESULTS else
               len(values) * (1 if series is None else len(series[1])) + 1 for _, key, values, series in specs)
    partials = {name: partial_sweep(case, key, values, series) for name, key, values, series in specs}

    def partial(rows):  # rows: (result_name, row) as they finished; a sweep shows once it has a point
        mine = {name: [row for n, row in rows if n == name] for name in partials}
        return {name: partials[name](r) for name, r in mine.items() if r}

    return Job(label, None,
               lambda progress, cancel, workers=1, on_result=None: run_sweeps(
                   case, specs, progress, cancel, workers,
                   None if on_result is None else (lambda name, row: on_result((name, row)))),
               runs, parallel=True, partial=partial, seconds=runs * study.expected_duration(case))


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
        self._closed = False
        self.queue = QUEUE
        if self._doc is not None:
            # A closed tab: the run watches its connection (`_watch_connection`) and Bokeh later destroys the
            # session; either way its run stops as on Cancel, so an abandoned run does not keep the CPU busy.
            self._doc.on_session_destroyed(self._session_destroyed)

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
    def _post(self, fn, *, throttle: bool = False) -> None:
        """Run `fn` on the session's event loop (or now, without a server). Throttled posts (progress)
        are dropped if the last one was under 0.15 s ago."""
        if throttle:
            now = time.monotonic()
            if now - self._last_post < 0.15:
                return
            self._last_post = now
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
            self._post(lambda: self._progress(cancel, None, text))
        for job in jobs:
            if job.before is not None and not self._attempt(job, lambda job=job: job.before(cancel)):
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
        for i, job in enumerate(jobs):
            prefix = f"{job.label}" + (f" (step {i + 1}/{len(jobs)})" if len(jobs) > 1 else "")

            def progress(done, n, job=job, prefix=prefix, before=done_before):
                # done, n: simulated seconds of this job so far and expected; the bar's share of it is
                # job.seconds of the run's total.
                if cancel.is_set():
                    return
                frac = min(1.0, (before + job.seconds * min(1.0, done / max(n, 1e-9))) / total)
                text = f"{prefix}: {done:.0f} of ~{n:.0f} simulated s"
                self._post(lambda: self._progress(cancel, int(100 * frac), text), throttle=True)

            self._post(lambda prefix=prefix: self._progress(cancel, None, f"{prefix}…"))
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
            out = {}

            def compute(job=job, kwargs=kwargs, borrowed=borrowed):
                try:
                    if cancel.is_set():
                        raise study.Cancelled()
                    out["result"] = job.compute(progress, cancel, **kwargs)
                finally:
                    self.queue.release(borrowed)
            if not self._attempt(job, compute):
                return
            result = out["result"]
            done_before += job.seconds
            staged.update(result if job.result_name is None else {job.result_name: result})
            if i + 1 < len(jobs):
                self._post_partial(cancel, staged, case)  # this job's result on screen while the next runs
        elapsed = time.perf_counter() - t0
        self._finish("success", f"Done in {elapsed:.1f} s" + (" (from cache)" if cached else "") + ".",
                     results=staged, case=case)

    def _attempt(self, job: Job, fn) -> bool:
        """fn() for `job`; on a cancel or an error, the run's end message (previous results kept) and False."""
        try:
            fn()
            return True
        except study.Cancelled:
            self._finish("warning", "Run cancelled: previous results kept.")
        except (InputError, ValueError) as exc:
            self._finish("danger", f"Run failed ({job.label}): {exc}. Previous results kept.")
        except Exception as exc:  # the server must keep serving whatever the engine does
            log.exception("run failed")
            self._finish("danger", f"Run failed ({job.label}): unexpected {type(exc).__name__}: {exc}. "
                                   "Previous results kept.")
        return False

    PARTIAL_INTERVAL_S = 0.3  # a streaming sweep redraws at most this often (the last points come with its end)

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
        self._post(apply)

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
        self._post(apply)
