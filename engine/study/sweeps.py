"""Many DETFs at once: `detf_runs`, the one path by which sweeps, design maps and uncertainty studies make
their runs (batches of runs through one executor), and the one-parameter sweeps built on it.

    sweep(case, key, values, series=...) -> Sweep
    sweeps(case, specs) -> [Sweep, ...]          (several sweeps through one pool of workers)
    detf_runs(cases, executor=None) -> Batch     (a DETF per case)

A sweep shares one baseline among all values that leave the baseline unchanged (the oscillator's own
settings); any other parameter (friction, ROP, WOB, ...) gets a baseline per value.
"""
from __future__ import annotations

import os
import threading
from dataclasses import replace

import numpy as np
import pandas as pd

from engine import limits
from engine.case import Case
from engine.errors import InputError
from engine.parallel.executors import LocalThreads
from engine.study.placement import placement_key, quarter_wave_lines, recommend_placement
from engine.study.results import Batch, Detf, Sweep
from engine.study.runs import baseline_key, check_runs, expected_duration, tool_hookload
from engine.transient import runner
from engine.well.mwd import placement_limit
from engine.transient.setup import build_model, element_length, tool_points
from engine.transient.shared import SHARED_MIN_RUNS

BATCHES_PER_WORKER = 4  # see detf_runs
WARM_BATCH_RUNS = 6  # runs per worker from which each worker takes one batch (warm starts; see detf_runs)
# Bytes of models the limit checks may hand to their runs (runs.check_runs): the README's uncertainty study
# (1040 tool runs + 65 baselines, ≈ 0.12 MB a model) fits, and building each model once halves its set-up.
KEEP_MODEL_BYTES = 256e6


def split_batches(groups: list[list], parts: int, cost=None) -> list[list]:
    """`groups` (lists of requests that belong together: a baseline followed by its tool runs) in `parts`
    contiguous batches of about equal cost (`cost(request)`, default 1 each). Contiguous, so a baseline steps
    with (some of) its tool runs; split, so one baseline's sweep still uses every worker (whole groups kept one
    sweep on one core); by cost, because runs on a finer mesh cost more (a frequency sweep's mesh is the one
    its highest frequency needs: ≈ 3x a placement run's per simulated second on the study case)."""
    items = [r for g in groups for r in g]
    if not items:
        return []
    parts = max(1, min(parts, len(items)))
    weights = np.array([1.0 if cost is None else float(cost(r)) for r in items])
    # Cut where the running cost crosses each k/parts of the total (at the item whose middle crosses it).
    mid = np.cumsum(weights) - 0.5 * weights
    edges = [0] + [int(np.searchsorted(mid, k * weights.sum() / parts)) for k in range(1, parts)] + [len(items)]
    return [items[a:b] for a, b in zip(edges[:-1], edges[1:]) if b > a]


def run_cost(case: Case, with_companion: bool = False, with_tool: bool = False) -> float:
    """A run's expected cost, relative (for balancing batches): simulated seconds × nodes × steps per second,
    both ∝ 1 / element length (the time step follows the element length); a coarse companion (half the nodes,
    twice the time step) adds a quarter. A tool run settles sooner than a baseline (`expected_duration`)."""
    h = element_length(case)[0]
    return expected_duration(case, with_tool) / h ** 2 * (1.25 if with_companion else 1.0)


def detf_runs(cases: list[Case], executor=None, progress=None, cancel=None, baselines: dict | None = None,
              on_detf=None, workers: int | None = None, error_estimate: bool = False,
              baseline_diagnostics=False, tool_series: bool = True) -> list:
    """DETF of each case, every run through ONE `executor.map_batches(runner.run_batch, batches, ...)` call: the
    one runner behind sweeps, design maps and uncertainty studies.

    Each batch steps its runs together in the batched kernel, a baseline with (some of) its tool runs.
    executor None: local threads (`LocalThreads`), `workers` of them (default: every core); or an
    `engine.parallel.executors` executor (threads, or a dask cluster). `baselines` is a cache dict, baseline_key -> Run,
    read and filled (baselines run with their coarse companion, for the numerical error). progress(done, total,
    message) reports simulated seconds (done so far, and the expected total); on_detf(index, Detf) is called as
    soon as a case's tool run and its baseline are both done. error_estimate: tool runs get coarse companions
    too. Setting the threading.Event `cancel` raises Cancelled. baseline_diagnostics: the baselines made here
    also record their friction means (`Run.friction`), so a later `runs.detf(..., diagnostics=True)` (the
    dashboard's gain view) can take them from the cache instead of running the baseline again: True for
    every baseline, or a collection of baseline keys for those only (such a baseline takes the single-run
    kernel, ≈ 2.7× the batched one's CPU per node-step).
    tool_series False: the tool runs keep their means and errors but not their time series (`Run.without_series`),
    for studies of many runs that use only the DETF (the baselines keep theirs: they go into the shared cache).

    Each distinct baseline (`baseline_key`) is run once, here or before (`baselines`), whatever the number of
    cases that share it (tests/engine/study/test_baseline_sharing.py counts the runs).
    """
    baselines = {} if baselines is None else baselines
    keys = [baseline_key(c) for c in cases]
    have = {bk: baselines.get(bk) for bk in dict.fromkeys(keys)}  # held here: a bounded store may drop them
    needed = {}
    for bk, c in zip(keys, cases):
        if have[bk] is None and bk not in needed:
            needed[bk] = c
    # Requests in groups: each needed baseline with the tool runs that use it (they step together).
    if executor is None:
        executor = LocalThreads(workers)
    n_workers = getattr(executor, "workers", None) or os.cpu_count() or 1
    # The shared-mesh kernel pays from SHARED_MIN_RUNS runs in a batch: with enough runs for that on every
    # worker, the batches are that big, and the tool runs of each baseline's group (SHARED_MIN_RUNS of them
    # at least) are given one mesh, the union of their tool nodes (`engine.transient.shared`).
    n_runs = len(cases) + len(needed)
    share = n_runs >= (SHARED_MIN_RUNS + 2) * n_workers
    # (room for a baseline beside the shared runs: it has a mesh of its own). Fewer, bigger batches also let
    # a batch's tool runs warm start from one pilot (`runner.WARM_MIN_RUNS`): from WARM_BATCH_RUNS runs a
    # worker, one batch each (the study sweep on 2 workers: 0.96–1.23 s CPU against 1.36–1.62 s in 8
    # batches, wall 2.0–2.9 s against 3.0–3.5 s, load 6).
    if share:
        parts = max(n_workers, min(n_workers * BATCHES_PER_WORKER, n_runs // (SHARED_MIN_RUNS + 2)))
    elif n_runs >= WARM_BATCH_RUNS * n_workers:
        parts = n_workers
    else:
        parts = n_workers * BATCHES_PER_WORKER
    points = {}
    if share:
        for bk, c in zip(keys, cases):
            points.setdefault(bk, set()).update(tool_points(c))
        counts = {bk: keys.count(bk) for bk in points}
        points = {bk: tuple(sorted(p)) for bk, p in points.items() if counts[bk] >= SHARED_MIN_RUNS}
    groups = {bk: [runner.RunRequest(c.document, False, ("baseline", bk), companion=True,
                                     diagnostics=baseline_diagnostics is True or bk in (baseline_diagnostics or ()))]
              for bk, c in needed.items()}
    loose = []
    for i, (bk, c) in enumerate(zip(keys, cases)):
        r = runner.RunRequest(c.document, True, ("tool", i), companion=error_estimate,
                              hookload=tool_hookload(c, have[bk]), mesh_points=points.get(bk, ()))
        groups[bk].append(r) if bk in groups else loose.append([r])
    # Every run is checked against the limits here, before any batch starts: the batches run apart (threads,
    # a cluster), and one refused inside a batch would leave the others computing.
    def case_of(r):
        return needed[r.tag[1]] if r.tag[0] == "baseline" else cases[r.tag[1]]

    # In this process the runner can take callbacks (per-run results, seconds as simulated, cancel inside a
    # batch); an executor elsewhere (dask) gets the plain function and reports per batch.
    in_process = bool(getattr(executor, "in_process", False))
    models = check_runs([(case_of(r), r.with_tool, r.hookload, r.mesh_points)
                         for g in list(groups.values()) + loose for r in g],
                        cancel, keep=KEEP_MODEL_BYTES if in_process else 0)
    if in_process:  # each run takes the model its check built (one request per model: see RunRequest.model)
        def built(r):
            return replace(r, model=models.pop((id(case_of(r)), r.with_tool, r.hookload, r.mesh_points), None),
                           case=case_of(r))

        groups = {bk: [built(r) for r in g] for bk, g in groups.items()}
        loose = [[built(r) for r in g] for g in loose]
    costs = {("baseline", bk): run_cost(c, True) for bk, c in needed.items()}
    costs.update({("tool", i): run_cost(c, error_estimate, True) for i, c in enumerate(cases)})
    # More batches than workers, costliest first (longest-processing-time order), pulled by the workers as
    # they free up: runs' lengths are known only as they run (16-46 s on the study sweep), and fixed halves
    # left one core idle for the last ~0.5 s of a dashboard Run (1.7-2.4 s; with 4 per worker 1.62-1.67 s).
    def cost(r):
        return costs[r.tag]

    batches = sorted(split_batches(list(groups.values()) + loose, parts, cost),
                     key=lambda b: -sum(cost(r) for r in b))
    expected = {r.tag: expected_duration(case_of(r), r.with_tool) for b in batches for r in b}
    total_runs = len(expected)
    lock = threading.Lock()
    tool_runs = [None] * len(cases)
    found = [None] * len(cases)
    track = {"seconds": 0.0, "finished": {}}

    def report(message):
        if progress is None:
            return
        fin = track["finished"]
        total = sum(fin.get(t, e) for t, e in expected.items())
        done = track["seconds"] if len(fin) < total_runs else total
        progress(min(done, total), total, message)

    def advanced(seconds):
        with lock:
            track["seconds"] += seconds
            report(f"run {len(track['finished'])}/{total_runs} done")

    def emit_ready():
        for i, bk in enumerate(keys):
            if found[i] is None and tool_runs[i] is not None and have[bk] is not None:
                found[i] = Detf(tool=tool_runs[i], baseline=have[bk])
                if on_detf is not None:
                    on_detf(i, found[i])

    def finished(request, run):
        with lock:
            kind, ref = request.tag
            # The runner re-parsed the normalised document, which knows nothing of the survey file it came
            # from: the case's own notes go back on the run.
            c = needed[ref] if kind == "baseline" else cases[ref]
            run = replace(run, notes=tuple(dict.fromkeys(tuple(c.notes) + run.notes)))
            if kind == "baseline":
                baselines[ref] = have[ref] = run
            else:
                tool_runs[ref] = run if tool_series else run.without_series()
            track["finished"][request.tag] = run.duration
            if not in_process:  # in process, the seconds came in as they were simulated
                track["seconds"] += run.duration
            emit_ready()
            report(f"run {len(track['finished'])}/{total_runs} ({'baseline' if kind == 'baseline' else ref + 1})")

    if in_process:
        def fn(batch):
            return runner.run_batch(batch, progress=advanced, cancel=cancel,
                                    on_run=lambda i, run: finished(batch[i], run))
        on_done = None
    else:
        fn = runner.run_batch

        def on_done(index, result):
            for request, run in zip(batches[index], result):
                finished(request, run)
    if batches:
        executor.map_batches(fn, batches, on_done=on_done, cancel=cancel)
    with lock:
        emit_ready()
    return Batch(detfs=found, runs=total_runs, simulated_time=sum(track["finished"].values()))


def sweep(case: Case, key: str, values, series: tuple[str, list] | None = None, executor=None, progress=None,
          cancel=None, baselines: dict | None = None, on_result=None, workers: int | None = None,
          error_estimate: bool = False) -> Sweep:
    """DETF for each value of `key` (values SI or with units), for each value of an optional series key.

    The runs go through `detf_runs` (one `executor.map_batches` call; executor None: local threads, `workers`
    of them, default every core). `baselines` is a cache dict, baseline_key -> Run, shared across calls if
    given. progress(done, total, message) reports simulated seconds (done so far, and the expected total);
    on_result(row) receives each finished table row (a dict, as in `Sweep.table`) as soon as its tool run
    and its baseline are done. error_estimate: tool runs get coarse companions too (detf_num_err_N).
    """
    (result,) = sweeps(case, [(key, values, series)], executor, progress, cancel, baselines,
                       None if on_result is None else (lambda _, row: on_result(row)), workers, error_estimate)
    return result


def sweeps(case: Case, specs, executor=None, progress=None, cancel=None, baselines: dict | None = None,
           on_result=None, workers: int | None = None, error_estimate: bool = False,
           baseline_diagnostics=False) -> list:
    """Several sweeps of `case` in ONE `detf_runs` call (one pool of workers for all their runs, so a short
    sweep does not leave cores idle while a long one finishes): `specs` is a list of (key, values, series),
    as the arguments of `sweep`; returns one `Sweep` per spec. on_result(spec index, row) as rows finish.
    baseline_diagnostics: see `detf_runs`."""
    specs = [(key, list(values), series) for key, values, series in specs]
    parts = [_sweep_cases(case, key, values, series) for key, values, series in specs]
    # The baseline runs held before the call (by identity: a key costs a copy of the case's document).
    cached = set() if baselines is None else {id(run) for run in list(baselines.values())}
    offsets = np.cumsum([0] + [len(cases) for cases, _ in parts])
    flat = [c for cases, _ in parts for _, _, c in cases]

    def row_ready(i, d):
        if on_result is not None:
            s = int(np.searchsorted(offsets, i, side="right") - 1)
            key, _, series = specs[s]
            on_result(s, _row(key, series, flat[i], d))

    done = detf_runs(flat, executor, progress, cancel, baselines, row_ready, workers, error_estimate,
                     baseline_diagnostics)
    out = []
    for s, ((key, values, series), (cases, h)) in enumerate(zip(specs, parts)):
        mine = list(done[offsets[s]:offsets[s + 1]])
        fresh = {id(d.baseline): d.baseline.duration for d in mine if id(d.baseline) not in cached}
        out.append(_sweep_result(case, key, values, series, cases, mine, h, runs=len(mine) + len(fresh),
                                 simulated_time=sum(d.tool.duration for d in mine) + sum(fresh.values())))
    return out


def _sweep_cases(case: Case, key: str, values: list, series) -> tuple[list, float]:
    """The (series value, value, case) of each point of a sweep, on one mesh, and that element length (m)."""
    case.require_oscillator("a DETF sweep")
    series_values = [None] if series is None else list(series[1])
    limits.check_study(len(values) * len(series_values),
                       int(round(case.numerics.longest / case.numerics.sample_interval)))
    cases = []
    for sv in series_values:
        base = case if sv is None else case.with_value(series[0], sv)
        for v in values:
            cases.append((sv, v, base.with_value(key, v)))
    h = min(element_length(c)[0] for _, _, c in cases)
    if case.numerics.element_length is None:
        # One mesh for the whole sweep, the finest any value needs (a frequency sweep would otherwise change
        # the mesh with the frequency): the curve shows the parameter's effect, not mesh jitter, and a
        # parameter that leaves the baseline alone shares one baseline.
        cases = [(sv, v, c.with_value("numerics.element_length", h)) for sv, v, c in cases]
    limit = placement_limit(case)[0]  # mwd.placement_limit, default 75 m (typical)
    if key == placement_key(case) and max(_value_si(c, key) for _, _, c in cases) < limit:
        # The recommendation needs one; say so before the runs, not after.
        raise InputError(f"placement sweep: no value is at least {limit:g} m from the bit (mwd.placement_limit)")
    return cases, h


def _sweep_result(case: Case, key: str, values: list, series, cases: list, done: list, h: float, runs: int,
                  simulated_time: float) -> Sweep:
    """The `Sweep` of a sweep's points (`_sweep_cases`) and their DETFs."""
    table = pd.DataFrame([_row(key, series, c, d) for (_, _, c), d in zip(cases, done)])
    overlay = recommendation = None
    notes = tuple(dict.fromkeys(tuple(case.notes) + tuple(n for d in done for n in d.tool.notes)
                                + common_baseline_notes(done)))
    if key == placement_key(case):  # the (lowest) tool's distance from the bit
        overlay = quarter_wave_lines(case, float(table["value"].max()))
        first = table if series is None else table[table["series"] == table["series"].iloc[0]]
        recommendation = recommend_placement(first["value"].to_numpy(), first["detf_N"].to_numpy(),
                                             first["detf_err_N"].to_numpy(), overlay["wavelength_m"],
                                             min_distance=placement_limit(case)[0])
    return Sweep(key=key, values=tuple(values), series_key=None if series is None else series[0], table=table,
                 overlay=overlay, recommendation=recommendation, notes=notes, runs=runs,
                 simulated_time=simulated_time, element_length=h)


def common_baseline_notes(done: list) -> tuple[str, ...]:
    """A sentence for each baseline that several DETFs of `done` share: its sampling error is common to
    them (the ± of each DETF keeps both parts: detf_err_tool_N and detf_err_baseline_N)."""
    shared = {}
    for d in done:
        shared.setdefault(id(d.baseline), []).append(d)
    return tuple(f"the baseline's sampling error (± {ds[0].baseline_error:.0f} N, within each DETF's ±) is "
                 f"common to the {len(ds)} points that share it: it moves them together, so it does not change "
                 f"how they compare (each tool run's own error is at most "
                 f"{max(d.tool_error for d in ds):.0f} N)"
                 for ds in shared.values() if len(ds) > 1)


def _row(key, series, c: Case, d: Detf) -> dict:
    """One sweep table row (SI): the swept value(s), DETF with its sampling and numerical errors, the means."""
    row = {"value": _value_si(c, key)}
    if series is not None:
        row["series"] = _value_si(c, series[0])
    r = d.tool
    row.update({"detf_N": d.value, "detf_err_N": d.error, "detf_err_tool_N": d.tool_error,
                "detf_err_baseline_N": d.baseline_error, "detf_num_err_N": d.numerical_error,
                "wob_tool_N": r.mean_wob, "wob_baseline_N": d.baseline.mean_wob, "rop_tool_m_s": r.rop,
                "rop_baseline_m_s": d.baseline.rop, "duration_tool_s": r.duration,
                "duration_baseline_s": d.baseline.duration, "converged": bool(r.converged and d.baseline.converged)})
    return row


def _value_si(case: Case, key: str) -> float:
    node = case.document
    for part in key.split("."):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return float(node)


def check_study_work(case: Case, runs: int, what: str, tool_series: bool = True) -> None:
    """Refuse a study of `runs` runs like `case` above `limits.check_study_work`, before any of its cases is
    built: the node-steps of one run are estimated from `case`'s own model (its tool run, at its longest).
    tool_series: whether the tool runs keep their time series (see `detf_runs`)."""
    if runs > limits.MAX_UQ_RUNS:  # said before a model is built: the count alone decides
        limits.check_study_work(runs, 0.0, 0, what)
    model = build_model(case, True)
    n = case.numerics
    cost = limits.run_cost(model.n_nodes, model.dt, n.longest, n.sample_interval)
    limits.check_study_work(runs, cost.node_steps, cost.samples, what, tool_series=tool_series)
