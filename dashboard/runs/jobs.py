"""What a run computes: the DETF at the case's placement and DETF sweeps, each cached (`runs.cache`), and the
`Job`s the Runner steps through (a label, a compute function, how many engine runs and simulated seconds).

Cached results are shared between sessions, so they are computed from the case's numbers only
(`numbers_only`): a session's own survey notes never reach another session.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from dashboard.runs.cache import BASELINES, RESULTS
from dashboard.runs.queue import LOOP_BEAT
from engine import study
from engine.case import Case


def detf_key(case: Case):
    """The cache key of the DETF at the case's placement."""
    return ("detf", case.key)


def sweep_key(case: Case, key: str, values, series):
    """The cache key of a sweep of `key` over `values` (SI), with an optional series (key, SI values)."""
    from dashboard.tools import run_key

    # The swept key's own value in the case does not matter: hash the case with it set to the first value.
    key = run_key(case, key)  # with several tools, the lowest tool's (what the run moves)
    base = case.with_value(key, values[0]).key
    s = None if series is None else (run_key(case, series[0]), tuple(float(v) for v in series[1]))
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
    returns {name: Sweep}. progress(done, total) in simulated seconds; on_result(name, row) as points finish.
    With several tools a tool input's key sweeps the lowest tool (`tools.for_run`), and each Sweep keeps the
    input's key, as the views name it."""
    from dashboard.tools import for_run

    case = numbers_only(case)
    specs, asked = for_run(case, specs)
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
                            # the case's own baseline with friction means, so the DETF at the placement
                            # reuses it (the others, on other meshes, stay in the batched kernel)
                            baseline_diagnostics={study.baseline_key(case)},
                            on_result=None if on_result is None else (lambda i, row: on_result(todo[i][0], row)),
                            progress=None if progress is None else (lambda d, total, msg: progress(d, total)))
        for (name, key, values, series), result in zip(todo, done):
            RESULTS.put(sweep_key(case, key, values, series), result)
            out[name] = result
    return {name: asked(name, out[name]) for name, *_ in specs}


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


def stoppable(progress, cancel):
    """progress(done, total, text=None) for an engine loop that has no cancel of its own (torque & drag): it
    raises study.Cancelled once `cancel` is set, so the loop stops at its next report, and it gives way to the
    server's event loop when that is busy (`queue.LoopBeat`: this work holds the GIL most of the time)."""
    def report(done, total, text=None):
        if cancel.is_set():
            raise study.Cancelled()
        LOOP_BEAT.give_way()
        progress(done, total, text)
    return report


def run_shares(case: Case, progress=None, cancel=None) -> study.ToolShares:
    """What each tool of a set adds (`study.tool_shares`: a run of the set without each tool), cached; the set's
    DETF comes from `run_detf` (cached: the job before it made it)."""
    case = numbers_only(case)
    k = ("shares", case.key)
    hit = RESULTS.get(k)
    if hit is not None:
        return hit
    d = run_detf(case, cancel=cancel)
    seconds = len(case.oscillators) * study.expected_duration(case)
    shares = study.tool_shares(case, d.tool, d.baseline, cancel=cancel,
                               progress=None if progress is None else (lambda f: progress(f * seconds, seconds)))
    RESULTS.put(k, shares)
    return shares


def shares_jobs(case: Case) -> list:
    """[the job of what each tool adds] for a case with several tools, else []."""
    if len(case.oscillators) < 2:
        return []
    runs = 0 if ("shares", numbers_only(case).key) in RESULTS else len(case.oscillators)
    return [Job("What each tool adds (the set without each tool)", "shares",
                lambda progress, cancel: run_shares(case, progress, cancel), runs,
                seconds=runs * study.expected_duration(case))]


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
