"""Runs of a case: one simulation (`simulate`), one DETF (`detf`: a tool run and its baseline, on the case's
DETF basis), and what sweeps share with them: which runs have the same baseline (`baseline_key`), the limit
checks made before the first run starts (`check_runs`), and the expected run length for progress.

    simulate(case, with_tool=True) -> Run
    detf(case) -> Detf                     (tool run minus its baseline)
    tool_shares(case, tool, baseline) -> ToolShares   (several tools: what each adds over the set without it)

DETF = mean WOB with the oscillator running − mean WOB without it, both after the start-up transient. The
baseline is the same well and string without the tool (no pulser, no shock tool: the pipe it would replace).
Every run goes through `engine.transient.runner.run_batch`.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from engine.case import FIXED_TRANSIENT, Case, canonical_json, parse_case
from engine.study.results import Detf, ToolShares
from engine.transient import runner
from engine.transient.run import Cancelled, Run
from engine.transient.setup import build_model, element_length, tool_free_document, tool_points

TYPICAL_DURATION = 20.0  # s, an accuracy-controlled baseline's expected length (progress estimates only)
# s after min_duration, a settling tool run's expected length beyond it: its three 1 s blocks and a check or
# two more (13–15.5 s on the study sweep with min_duration 10 s; progress estimates only)
TYPICAL_SETTLE = 4.0


def _fraction(progress, expected: float):
    """A runner progress(seconds) callback that reports progress(fraction of `expected` simulated s)."""
    if progress is None:
        return None
    done = [0.0]

    def report(seconds):
        done[0] += seconds
        progress(min(0.99, done[0] / expected))
    return report


def expected_duration(case: Case, with_tool: bool = False) -> float:
    """Simulated seconds a run of `case` is expected to take (s): the fixed duration, or for an
    accuracy-controlled baseline TYPICAL_DURATION within [min_duration, max_duration], for a tool run
    (`with_tool`, which settles) min_duration + TYPICAL_SETTLE (progress estimates only)."""
    n = case.numerics
    if n.fixed:
        return n.duration
    typical = n.min_duration + TYPICAL_SETTLE if with_tool else max(n.min_duration, TYPICAL_DURATION)
    return min(n.max_duration, typical)


def simulate(case: Case, with_tool: bool = True, progress=None, cancel=None, snapshot_times=(),
             companion: bool = False, hookload: float | None = None, diagnostics: bool = False) -> Run:
    """Transient slide-drilling run on `case`, with the oscillator (or its baseline without it).

    The run's length is fixed (numerics.duration) or accuracy-controlled (engine.transient.runner). progress(fraction)
    is called every CHECK_SECONDS of simulated time; setting `cancel` stops the run (raises Cancelled). The
    hookload is held at the static slack-off value for the target WOB, or at `hookload` (N) if given.
    `companion`: also run a twice coarser mesh beside it (Run.mean_wob_coarse, for the numerical-error
    estimate). Node-field snapshots (`Run.snapshots`) need a run of known length: numerics.duration, or long
    enough for the last snapshot and min_duration. `diagnostics` (the per-node friction means,
    `Run.friction`) with a fixed duration sum from the exact transient; otherwise the run is
    accuracy-controlled like any run.
    """
    if with_tool:
        case.require_oscillator("a run with the tool")
    n = case.numerics
    length = None
    if snapshot_times or (diagnostics and n.fixed):
        # A stated length: the run averages after exactly this transient and reports it as given.
        if n.fixed:
            duration = n.duration
        else:
            duration = max(n.min_duration, max(snapshot_times) + n.sample_interval)
        transient = n.transient if n.transient is not None else (FIXED_TRANSIENT if n.fixed else duration / 2)
        length = (duration, transient)
    request = runner.RunRequest(case.document, with_tool, companion=companion, hookload=hookload,
                                diagnostics=diagnostics, length=length, snapshot_times=tuple(snapshot_times))
    expected = expected_duration(case, with_tool) if length is None else length[0]
    (run,) = runner.run_batch([request], progress=_fraction(progress, expected), cancel=cancel)
    return replace(run, notes=tuple(dict.fromkeys(case.notes + run.notes)))


def tool_hookload(case: Case, baseline: Run | None = None) -> float | None:
    """The hookload a tool run holds under the case's DETF basis: None ('static_wob': its own, for the
    target WOB) or the baseline's ('hookload') — from its run if given, else from its static state (the
    hookload a run holds is the static one, so it is known before the baseline runs)."""
    if case.detf_basis != "hookload":
        return None
    return baseline.hookload if baseline is not None else build_model(case, False).hookload


def check_runs(runs, cancel=None, keep: float = 0.0) -> dict:
    """Refuse a set of runs before any of them starts if one is above `engine.limits` (mesh nodes, node-steps,
    samples, memory), with the message naming the limit and the input. `runs`: (case, with_tool, hookload in N
    or None[, mesh points]) for each run, as the runner will make it.

    Each distinct run's model is built now, as the runner builds it, which checks it the same way
    (`engine.transient.setup.build_model`: `limits.check_mesh`, `limits.check_run`): about 10 ms a run on the
    study case, against seconds to minutes for the run itself. Without it a run was checked only when it was
    planned, so a tool run above the limits was refused after its baseline had run (22 s of CPU on a probe's
    case), and one batch of a sweep was refused while the others went on computing. A coarse companion (half
    the nodes, at least the time step) costs less than its run in every limit and is not checked apart.
    Setting `cancel` (a threading.Event) raises Cancelled between runs. Returns the models built, by
    (id(case), with_tool, hookload, mesh points), as long as their arrays stay within `keep` bytes, so a caller in this
    process can hand each to its run (`RunRequest.model`) instead of building it twice (≈ 20 ms a model on
    the study case, about what the kernel takes for a settled tool run's 13 s; 0.12 MB a model: an
    uncertainty study's thousand hold 120 MB until their runs start)."""
    seen, kept, held = set(), {}, 0
    for case, with_tool, hookload, *points in runs:
        if cancel is not None and cancel.is_set():
            raise Cancelled()
        points = tuple(points[0]) if points else ()
        key = (id(case), bool(with_tool), hookload, points)  # the same case twice: one check (`runs` holds them)
        if key not in seen:
            seen.add(key)
            model = build_model(case, with_tool, hookload=hookload, mesh_points=points)
            size = sum(a.nbytes for a in vars(model).values() if isinstance(a, np.ndarray))
            if held + size <= keep:
                kept[key], held = model, held + size
    return kept


def check_detf(case: Case, baseline: Run | None = None) -> None:
    """`check_runs` for a DETF of `case`: its tool run (holding the hookload the case's DETF basis gives it)
    and, unless `baseline` is given, its baseline; call before the first of them starts."""
    runs = [] if baseline is not None else [(case, False, None)]
    check_runs(runs + [(case, True, tool_hookload(case, baseline))])


def baseline_key(case: Case) -> str:
    """Cases with equal keys have the same baseline: everything but the oscillator section, and the mesh (its
    element length follows the tool's frequency; a baseline must share its tool run's mesh)."""
    doc = tool_free_document(case)  # (a shallow copy: only its top level is changed here)
    doc.pop("study", None)  # how results are formed (e.g. detf_basis), not what the baseline runs
    doc["numerics"] = dict(doc["numerics"], element_length=element_length(case)[0])
    return canonical_json(doc)


def detf(case: Case, baseline: Run | None = None, progress=None, cancel=None, diagnostics: bool = False) -> Detf:
    """DETF of the case: a tool run and (unless given) its baseline run, on the case's `study.detf_basis`.

    diagnostics: record friction means in both runs (for `friction_release`; single-run kernel, see
    `simulate`); a given baseline must have them.
    """
    case.require_oscillator("DETF")
    runs = 1 if baseline is not None else 2  # progress spans the runs actually made
    if diagnostics and case.numerics.fixed:
        check_detf(case, baseline)  # the runs go one after the other: check both before the first

        def part(i):
            return None if progress is None else (lambda f: progress((i + f) / runs))

        if baseline is None:
            baseline = simulate(case, with_tool=False, progress=part(0), cancel=cancel, diagnostics=True)
        tool = simulate(case, with_tool=True, progress=part(runs - 1), cancel=cancel,
                        hookload=tool_hookload(case, baseline), diagnostics=True)
        return Detf(tool=tool, baseline=baseline)
    # Tool run and baseline step together in one batch, each with its coarser companion (numerical error).
    requests = [runner.RunRequest(case.document, True, companion=True, hookload=tool_hookload(case, baseline),
                                  diagnostics=diagnostics)]
    if baseline is None:
        requests.append(runner.RunRequest(case.document, False, companion=True, diagnostics=diagnostics))
    expected = expected_duration(case, True) + (0.0 if baseline is not None else expected_duration(case))
    out = runner.run_batch(requests, progress=_fraction(progress, expected), cancel=cancel)
    notes = tuple(case.notes)
    tool = replace(out[0], notes=tuple(dict.fromkeys(notes + out[0].notes)))
    if baseline is None:
        baseline = replace(out[1], notes=tuple(dict.fromkeys(notes + out[1].notes)))
    return Detf(tool=tool, baseline=baseline)


def without_tool_case(case: Case, i: int) -> Case:
    """The case with tool `i` of `case.oscillators` taken out, on the full set's mesh: its element length is
    pinned to the set's (which the highest frequency and the shortest tool element chose), so the two runs
    differ by the tool, not by the mesh. Without its only tool: the case without a tool section."""
    doc = case.without_tool(i)
    doc["numerics"] = dict(doc["numerics"], element_length=element_length(case)[0])
    return parse_case(doc)


def tool_shares(case: Case, tool: Run, baseline: Run, progress=None, cancel=None) -> ToolShares:
    """What each tool of the case's set adds over the set without it: K more runs for K ≥ 2 tools (one tool:
    the set without it is the baseline, no run). `tool` and `baseline` are the set's DETF runs (`detf`).

    Each run without tool i holds the hookload the case's DETF basis gives a tool run (its own static one
    for the target WOB, or the baseline's) and has nodes where tool i's ends were (`RunRequest.mesh_points`),
    so that its mesh is the set's but for the tool's spring. The runs are checked against the limits before
    the first starts, and step together in one batch."""
    case.require_oscillator("what each tool adds")
    labels = tuple(case.tool_label(i) for i in range(len(case.oscillators)))
    if len(case.oscillators) == 1:
        return ToolShares(full=tool, without=(baseline,), labels=labels)
    points = tool_points(case)
    cases, requests = [], []
    for i in range(len(case.oscillators)):
        reduced = without_tool_case(case, i)
        hookload = tool_hookload(reduced, baseline)
        mine = points[3 * i:3 * i + 3]
        cases.append((reduced, True, hookload, mine))
        requests.append(runner.RunRequest(reduced.document, True, tag=i, hookload=hookload, mesh_points=mine))
    check_runs(cases, cancel=cancel)
    expected = sum(expected_duration(c, True) for c, *_ in cases)
    out = runner.run_batch(requests, progress=_fraction(progress, expected), cancel=cancel)
    return ToolShares(full=tool, without=tuple(out), labels=labels)
