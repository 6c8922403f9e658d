"""The run runner: the one loop that makes transient runs, many stepped together in the batched kernel,
each as long as it needs, and the statistics that decide how long that is.

    run_batch(requests, progress=None, cancel=None, on_run=None) -> list[Run]

A `RunRequest` is a case's normalised document (SI, survey inline: picklable, self-contained, so it can go
to another process), with or without the tool, a caller's tag, and whether a coarser companion run should
estimate the mesh error. `run_batch` is a plain module-level function (it pickles by name, for dask). Every
run of the engine goes through it: a single simulation is a batch of one. The arrays around the kernels are
in `engine.transient.steppers`; the model of each run comes from `engine.transient.setup`.

**Batching.** Runs that share a time step advance in lockstep in `dynamics.advance_batch`, the run index
innermost (structure of arrays, so the per-node work vectorises across runs). Runs with different node counts
(placements differ; the baseline has no tool nodes) are *padded* with inert nodes above the surface rather
than grouped by shape: every run then has its bit on the last row, and padding costs only the few rows by
which node counts differ (≈ 0.3 % on the study case). The time step is quantised to a whole number of steps
per sample (dt = sample_interval / steps), so runs of one case almost always share it; runs that do not go
into a separate group. Groups advance chunk by chunk, so every run has the same number of samples at every
check. Runs that are done drop out (the arrays are compacted) and the rest carry on. Runs with the
contact-update option, runs recording friction diagnostics and runs keeping node-field snapshots take the
single-run kernel (`dynamics.advance`, which has all three), one by one. Twelve or more runs on one mesh whose
cases differ only in the tool (a sweep's tool runs given the union of their tool nodes, `RunRequest.
mesh_points`) take the shared-mesh kernel instead (`engine.transient.shared`: their coefficients once).

**Warm starts.** Of three or more settling tool runs of one case but for the tool's place (`_warm_key`), the
one with the tool farthest from the bit is the pilot: it settles from the static state, and the others start
at the check point where it did, in lockstep with one another, from its settled state: its shift from its
static tensions and its velocities, taken at the same distance from the tool, on their own static states and
meshes (`steppers.warm_from_state`), with a note; their settle blocks may start after WARM_FLOOR_SECONDS. Each run's own sample count starts when
it starts (`Job.start`).

**Run length.** With `numerics.duration` given a run has that fixed length and averages after
`numerics.transient` (10 s by default); a request can also state a fixed length of its own
(`RunRequest.length`). Otherwise it is accuracy-controlled, by one of two rules.

*A tool run settles* (`settled`): every CHECK_SECONDS it stops when the means of its last SETTLE_BLOCKS
blocks (each ≈ SETTLE_BLOCK_SECONDS, rounded to a whole number of the tool's periods so the oscillation
does not leak into a block's mean; the first starting at min_duration or later) agree within
`numerics.tolerance` (largest minus smallest); it reports their mean, their standard error (`block_mean` over those blocks) and
the block means themselves (`Run.blocks`). A settled tool run is flat (its 1 s means scatter by tens of N
on the study case), so the MSER rule below cut into its seconds-long decay and then ran 16–51 s to dilute
the drift; the block means only need to have stopped moving.

*A baseline (no tool) is error-controlled*: its WOB swings slowly (≈ 135 N between 1 s means on the study
case), and it is run once per distinct baseline and shared by every tool run that has it. Every CHECK_SECONDS
the start-up transient is located by MSER (the marginal standard error rule: the truncation point of the
block means that minimises the standard error of what remains; White 1997, *Simulation* 69(6) 323–334),
accepted only if it lies in the first half of the record (else the record is still drifting); then the run
stops once it is at least min_duration long and the block-averaging standard error of its mean WOB is below
tolerance / √2 — a DETF (tool minus baseline) then has a sampling error below the tolerance. A run that gets
to max_duration first stops there with a note. Every decision depends on the run's own samples only, so a
run's result does not depend on which batch it ran in.

**Numerical error.** A companion run on a mesh twice as coarse steps beside its run and stops with it; its
mean WOB over the same window is `Run.mean_wob_coarse`. The difference of the two DETFs bounds the mesh error
of the fine one (for a scheme of observed order p ≥ 1 the fine mesh's error is |D_h − D_2h| / (2^p − 1) ≤
|D_h − D_2h|; tests/engine/transient/test_convergence.py verifies p > 1). Same window, same forcing: sampling noise largely
cancels in the difference.
"""
from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field, replace

import numpy as np

from engine.case import FIXED_TRANSIENT, canonical_json, parse_case
from engine.transient.run import Cancelled, Run, friction_record
from engine.transient.setup import build_model, tool_free_document, tool_md
from engine.transient import shared
from engine.transient.steppers import Job, SingleRun, settled_state, warm_from_state

CHECK_SECONDS = 0.5  # simulated time between accuracy checks / cancel checks / progress reports
MSER_BLOCK_SECONDS = 0.25  # block length of the means the transient detection looks at
SETTLE_BLOCK_SECONDS = 1.0  # a tool run's settle blocks (rounded to whole periods of the tool)
SETTLE_BLOCKS = 3  # a tool run stops when this many last block means agree within the tolerance
WARM_MIN_RUNS = 3  # runs of one warm key in a batch from which one of them pilots the others
WARM_FLOOR_SECONDS = 2.0  # a warm-started run's settle blocks may start from here (s; a cold one: min_duration)


@dataclass(frozen=True)
class RunRequest:
    """One run to make: a case's normalised document (`Case.document`), with or without the tool, a caller's
    tag (the runner does not read it: the caller's way to tell its requests apart in `on_run` and the
    results), and `companion`: also make a run on a twice coarser mesh.
    `hookload` (N): hold this hookload instead of the static one for the target WOB (the 'hookload' DETF
    basis, `study.tool_hookload`). `diagnostics`: also record each node's mean wall friction and sliding
    fraction over the averaged window (`Run.friction`, for `study.friction_release`); such a run takes the
    single-run kernel, which has the accumulators; an accuracy-controlled one has its transient cut rounded up
    to a check point, a fixed-length one sums from its exact cut.
    `length`: (duration, transient) in s, a fixed length stated by the caller instead of the case's numerics
    (a run long enough for its snapshots); `Run.transient` is then the transient as stated, where a case's
    fixed run reports the samples it cut (cut × sample interval).
    `snapshot_times` (s): keep the node fields (md, velocity, tension) at these times in `Run.snapshots`; such
    a run takes the single-run kernel, whose arrays are the run's own.
    `mesh_points`: further nodes of the run's mesh, distances from the bit (m): a sweep gives its tool runs the
    union of their tool nodes, so that they share one mesh and step in the shared-mesh kernel
    (`engine.transient.shared`)."""

    document: dict
    with_tool: bool
    tag: object = None
    companion: bool = False
    hookload: float | None = None
    diagnostics: bool = False
    length: tuple[float, float] | None = None
    snapshot_times: tuple[float, ...] = ()
    mesh_points: tuple[float, ...] = ()
    # The run's model as `setup.build_model(case, with_tool, hookload=hookload)` gives it, when the caller has
    # built it already (the study's limit checks do, in this process): the runner then does not build it
    # again. Left None for a request that goes to another process. Used by one run only (a single-run
    # kernel steps its model's load array in place).
    model: object = field(default=None, compare=False, repr=False)
    # The parsed case of `document` (`parse_case(document)`), when the caller has it in this process: the
    # runner then does not parse the document again. Left None for a request that goes to another process.
    case: object = field(default=None, compare=False, repr=False)


def detect_transient(wob: np.ndarray, sample_interval: float, floor: float = 0.0) -> int | None:
    """Index of the first sample after the start-up transient, or None if the record has not settled.

    MSER on block means of MSER_BLOCK_SECONDS: the cut d minimising Σ_{j≥d} (x_j − x̄_d)² / (n − d)² over
    the first half of the blocks (and not before `floor` s); None if the best cut would be in the second half.
    """
    per = max(1, int(round(MSER_BLOCK_SECONDS / sample_interval)))
    nb = len(wob) // per
    if nb < 4:
        return None
    x = wob[:nb * per].reshape(nb, per).mean(axis=1)
    first = min(nb - 1, int(math.ceil(floor / (per * sample_interval) - 1e-9)))
    # Suffix sums give every cut's statistic at once.
    s1 = np.cumsum(x[::-1])[::-1]
    s2 = np.cumsum((x * x)[::-1])[::-1]
    cnt = np.arange(nb, 0, -1, dtype=float)
    stat = (s2 - s1 * s1 / cnt) / (cnt * cnt)
    d = first + int(np.argmin(stat[first:nb - 1]))
    if d > max(first, nb // 2):
        return None
    return d * per


def block_mean(x: np.ndarray, blocks: int) -> tuple[float, float]:
    """Mean of `x` and its standard error from `blocks` contiguous block means (correlated samples).

    This is the *sampling* error of the mean only; the mesh's error is estimated apart (companion runs)."""
    nb = max(2, min(blocks, len(x)))
    usable = len(x) - len(x) % nb
    means = x[:usable].reshape(nb, -1).mean(axis=1)
    return float(np.mean(x)), float(np.std(means, ddof=1) / math.sqrt(nb))


def correlated_error(x: np.ndarray, blocks: int) -> tuple[float, float]:
    """Mean of `x` and a standard error that allows for correlation left between the block means.

    Block averaging assumes the blocks are longer than the signal's correlation time; a slow oscillation or a
    drift (the baseline's ~7 s swing on the study case) breaks that and the plain error is too small. The
    block means' lag-1 autocorrelation ρ (clipped to [0, 0.9]) scales it by √((1 + ρ) / (1 − ρ)), the AR(1)
    correction of batch means (e.g. Flyvbjerg & Petersen 1989, J. Chem. Phys. 91, 461)."""
    mean, err = block_mean(x, blocks)
    nb = max(2, min(blocks, len(x)))
    usable = len(x) - len(x) % nb
    means = x[:usable].reshape(nb, -1).mean(axis=1)
    dev = means - means.mean()
    denom = float(np.dot(dev, dev))
    rho = float(np.dot(dev[:-1], dev[1:])) / denom if denom > 0 else 0.0
    rho = min(max(rho, 0.0), 0.9)
    return mean, err * math.sqrt((1.0 + rho) / (1.0 - rho))


def planned_model(case, with_tool, coarsen=1.0, hookload=None, built=None, mesh_points=()):
    """The model a run of `case` steps (`setup.build_model`, or `built` if the caller has that model) and its
    steps per sample: the model's time step shortened to a whole number of steps per sample interval, so
    that sample times are exact."""
    model = built if built is not None else build_model(case, with_tool, coarsen=coarsen, hookload=hookload,
                                                        mesh_points=mesh_points)
    n = case.numerics
    sps = max(1, math.ceil(n.sample_interval / model.dt))
    dt = n.sample_interval / sps  # a whole number of steps per sample: exact sample times
    return replace(model, dt=dt), sps


def settle_block(sample_interval: float, frequency: float) -> int:
    """Samples in one settle block: SETTLE_BLOCK_SECONDS rounded to a whole number of the tool's periods
    (frequency in Hz; 0 or less: SETTLE_BLOCK_SECONDS as it is), then to whole samples (s)."""
    seconds = SETTLE_BLOCK_SECONDS
    if frequency > 0:
        seconds = max(1, round(SETTLE_BLOCK_SECONDS * frequency)) / frequency
    return max(1, int(round(seconds / sample_interval)))


def settled(wob: np.ndarray, per: int, tolerance: float) -> bool:
    """Whether the last SETTLE_BLOCKS means of `per` samples each agree within `tolerance` (N)."""
    if len(wob) < SETTLE_BLOCKS * per:
        return False
    means = wob[len(wob) - SETTLE_BLOCKS * per:].reshape(SETTLE_BLOCKS, per).mean(axis=1)
    return float(means.max() - means.min()) <= tolerance


def _check(job: Job, count: int) -> None:
    """Decide whether an accuracy-controlled job is done after `count` samples (sets done, cut, converged)."""
    n = job.case.numerics
    si = n.sample_interval
    if count >= job.n_max:
        job.done = True
    if job.settle:
        window = SETTLE_BLOCKS * job.settle
        # The blocks start at min_duration or later: blocks allowed to start earlier could stop a run on a
        # pause of its start-up decay (on the study sweep the largest bias against 80 s runs grew from 108
        # to 136 N for 16 s less in all; docs/model.md, "Run length").
        floor = min(n.min_duration, WARM_FLOOR_SECONDS) if job.warm_from else n.min_duration
        if (count - window) * si + 1e-9 >= floor and settled(job.wob[:count], job.settle, n.tolerance):
            job.done = True
        elif job.done:  # max_duration reached before the blocks agreed
            job.converged = False
        if job.done:
            job.cut = job.align(max(0, count - window))
        return
    if count * si + 1e-9 < n.min_duration and not job.done:
        return
    cut = detect_transient(job.wob[:count], si, n.transient or 0.0)
    if cut is not None:
        cut = job.align(cut)
    if cut is not None and count - cut >= 2 * n.blocks:
        _, err = correlated_error(job.wob[cut:count], n.blocks)
        if err <= n.tolerance / math.sqrt(2.0):
            job.done, job.cut = True, cut
            return
    if job.done:  # max_duration reached without meeting the tolerance
        job.converged = False
        job.cut = job.align(cut if cut is not None else count // 2)


def run_batch(requests, progress=None, cancel=None, on_run=None) -> list:
    """Make the runs of `requests` together; returns one `Run` per request, in order.

    progress(seconds) is called with the simulated seconds advanced since the last call (summed over the
    runs), every CHECK_SECONDS of simulated time; setting the `threading.Event` `cancel` raises `Cancelled`
    at the next check; on_run(index, run) is called as each run finishes.
    """
    requests = list(requests)
    t0 = time.perf_counter()
    jobs, cases = [], {}
    for i, r in enumerate(requests):
        key = id(r.document)
        case = r.case if r.case is not None else (cases.get(key) or parse_case(r.document))
        cases[key] = case
        job = _job(i, r, case)
        jobs.append(job)
        if r.companion:
            cmodel, csps = planned_model(case, r.with_tool, coarsen=2.0, hookload=r.hookload)
            comp = Job(i, case, cmodel, r.with_tool, job, job.n_max, job.fixed, steps_per_sample=csps)
            job.companion = comp
            jobs.append(comp)
    waiting = _pilots(jobs)  # id(pilot) -> the jobs that start from its settled state
    held = {id(j) for js in waiting.values() for j in js}
    groups = []
    batched = []
    for job in jobs:
        if id(job) in held:
            continue
        if job.model.update_contact or job.diagnostics or job.snapshot_at:
            groups.append(SingleRun(job, job.model.dt, job.steps_per_sample))
        else:
            batched.append(job)
    for key, js in _by_time_step(batched).items():
        groups += shared.groups(js, key[2], key[1])
    results = [None] * len(requests)
    # All runs start together and advance to the same sample count, so every accuracy check sees the same
    # count in every group. The step between checks is CHECK_SECONDS (less where a fixed run ends sooner, or a
    # run has a stop: a snapshot, a fixed run's cut); the kernels carry their whole state from one call to the
    # next, so where the steps end does not change any run.
    # Warm-started runs join at the count where their pilot settled (a check point), so they too are checked
    # at whole chunks of their own count (`j.start` is where it began).
    count = 0
    active = [g for g in groups if g.jobs]
    while active:
        if cancel is not None and cancel.is_set():
            raise Cancelled()
        live = [j for g in active for j in g.jobs]
        chunk = min(max(1, int(round(CHECK_SECONDS / j.case.numerics.sample_interval))) for j in live)
        step = chunk - count % chunk
        step = min([step] + [j.n_max - (count - j.start) for j in live]
                   + [s - (count - j.start) for j in live for s in j.stops if s > count - j.start])
        for g in active:
            g.advance(count - g.jobs[0].start, step, (count + step) % chunk == 0)
        count += step
        if progress is not None:
            progress(sum(step * j.case.numerics.sample_interval for j in live if j.companion_of is None))
        for g in active:
            ok = g.finite()
            if not ok.all():
                raise FloatingPointError("the simulation produced non-finite values (unstable time step?)")
        for j in live:
            if j.companion_of is not None or j.done:
                continue
            own = count - j.start
            if j.fixed:
                j.done = own >= j.n_max
            elif own % chunk == 0 or own >= j.n_max:
                _check(j, own)
            if j.done and j.companion is not None:
                j.companion.done = True
        joining = []
        for g in active:
            for j in g.jobs:
                if j.done and id(j) in waiting:
                    joining += _warm_start(j, g, waiting.pop(id(j)), count)
        for g in active:
            g.drop_done()
        for j in live:
            if j.done and j.companion_of is None:
                results[j.index] = _finish(j, count - j.start, time.perf_counter() - t0)
                if on_run is not None:
                    on_run(j.index, results[j.index])
        active = [g for g in active if g.jobs]
        # Runs joining together step together only if they share a time step (pilots of other cases that
        # settled at the same check may not: another tool mass, another time step; stepped with another
        # run's dt, a run's dynamics are wrong).
        for dt_key, js in _by_time_step(joining).items():
            active += shared.groups(js, dt_key[2], dt_key[1])
    return results


def _by_time_step(jobs) -> dict:
    """The jobs by (sample interval, steps per sample, time step): runs that can step in one group."""
    out = {}
    for job in jobs:
        out.setdefault((job.case.numerics.sample_interval, job.steps_per_sample, job.model.dt), []).append(job)
    return out


def _warm_key(job: Job):
    """Runs with equal keys can start from one another's settled state: settling tool runs of one case but for
    the tool's place (same frequency, time step and sample interval), in a batched kernel, alone (no
    companion, no diagnostics, no snapshots); None for any other run."""
    m = job.model
    if (not job.settle or job.companion is not None or job.diagnostics or job.snapshot_at or m.update_contact
            or job.case is None):
        return None
    o = job.case.oscillator
    doc = tool_free_document(job.case)
    return (canonical_json(doc), o.frequency, o.force_amplitude, o.force_model, m.dt, job.steps_per_sample,
            job.case.numerics.sample_interval)


def _pilots(jobs) -> dict:
    """The warm starts of a batch: for each set of WARM_MIN_RUNS or more runs with one `_warm_key`, the run
    whose tool is farthest from the bit (the first of those) is the pilot (it runs from the static state) and
    the others wait for it: {id(pilot): [jobs]}.

    Why the farthest: the others take its fields at the same distance from their tool, and a pilot far up
    has what its tool changes (the friction it releases above and below it) whole, where a pilot near the
    bit has it cut off by the bit. On the study sweep in one batch (75–450/25 m, 18 Hz) the tool runs simulate
    124 s in all with the 450 m run as pilot, 178.5 s with the 75 m run; one sample of the uncertainty study
    104 s against 159 s (docs/model.md, "Warm starts")."""
    sets = {}
    for j in jobs:
        key = _warm_key(j)
        if key is not None:
            sets.setdefault(key, []).append(j)
    out = {}
    for js in sets.values():
        if len(js) >= WARM_MIN_RUNS:
            pilot = min(js, key=lambda j: tool_md(j.case)[1])  # the tool's bottom highest up the hole
            out[id(pilot)] = [j for j in js if j is not pilot]
    return out


def _warm_start(pilot: Job, group, jobs: list, count: int) -> list:
    """The jobs waiting for `pilot`, made ready to start at the batch's `count`: from the pilot's settled
    state mapped onto each one's own static state and mesh (steppers.warm_from_state) if it settled, else from
    their static state."""
    u, v, state = group.fields(pilot)
    tool = tool_md(pilot.case)[1]
    settled = settled_state(pilot.model, pilot.static_u0, u, v, state, tool)
    for j in jobs:
        j.start = count
        warm = warm_from_state(settled, j.model, tool_md(j.case)[1]) if pilot.converged else None
        if warm is not None:
            u0, j.v0, j.state0, phases = warm
            j.model = replace(j.model, u0=u0, tool_phases=phases)
            j.warm_from = (f"warm started from the settled state of the run with the tool at MD {tool:.0f} m "
                           f"(its shift from its static tensions and its velocities, taken at the same distance "
                           f"from the tool, on this run's own static state and mesh); its settle blocks may "
                           f"start after {WARM_FLOOR_SECONDS:g} s")
    return jobs


def _job(index: int, request: RunRequest, case) -> Job:
    """The `Job` of a request: its model, its length in samples, a fixed run's cut and the run's stops."""
    n = case.numerics
    si = n.sample_interval
    if request.length is not None:
        fixed, (duration, transient) = True, request.length
    else:
        fixed, duration = n.fixed, (n.duration if n.fixed else n.max_duration)
        transient = n.transient if n.transient is not None else FIXED_TRANSIENT
    n_max = int(round(duration / si))
    model, sps = planned_model(case, request.with_tool, hookload=request.hookload, built=request.model,
                               mesh_points=request.mesh_points)
    job = Job(index, case, model, request.with_tool, None, n_max, fixed, diagnostics=request.diagnostics,
              steps_per_sample=sps, snapshot_at=frozenset(min(n_max, int(round(t / si)))
                                                          for t in request.snapshot_times))
    job.static_u0 = model.u0
    if request.with_tool and not fixed:  # a tool run settles (see the module docstring)
        job.settle = settle_block(si, model.osc_omega / (2 * math.pi))
    if fixed:
        job.cut = int(np.sum((np.arange(n_max) + 1) * si <= transient))  # samples that end by the transient
        if request.length is not None:
            job.stated_transient = transient
    # A fixed run with diagnostics sums the friction from its cut exactly, so the kernel stops there.
    job.stops = tuple(sorted(job.snapshot_at | ({job.cut} if fixed and job.diagnostics else set())))
    return job


def _finish(job: Job, count: int, wall: float) -> Run:
    """The `Run` of a finished job (its companion, if any, averaged over the same window)."""
    n = job.case.numerics
    m = job.model
    si = n.sample_interval
    wob, vbit, vtop = job.wob[:count], job.vbit[:count], job.vtop[:count]
    friction = None
    if job.diagnostics:
        # The window from the check point at (or after) the cut to the end: differences of the running sums
        # (a fixed run's sums start at its cut, where they are zero).
        job.cut = job.align(job.cut)
        if job.cut < count:  # else nothing was averaged
            f0, s0, u0, v0, t0 = job.marks[job.cut]
            f1, s1, u1, v1, _ = job.marks[count]
            friction = friction_record(m, f1 - f0, s1 - s0, u1 - u0, v1 - v0, t0,
                                       (count - job.cut) * job.steps_per_sample,
                                       tool_md(job.case) if job.with_tool else None)
    # Fixed runs report the plain block-averaging error: their length is set, not chosen by the error, and
    # the figure stays comparable with fixed-length results; accuracy-controlled ones report the corrected
    # error their stopping rule used.
    blocks = ()
    if job.settle:
        # A settled tool run: the mean and error of its last blocks (a diagnostics run's window starts at
        # the check point at or after the first of them, so it may be a little shorter).
        mean, err = block_mean(wob[job.cut:], SETTLE_BLOCKS)
        nb = SETTLE_BLOCKS if count - job.cut >= SETTLE_BLOCKS else 1
        usable = (count - job.cut) - (count - job.cut) % nb
        blocks = tuple(float(b) for b in wob[count - usable:].reshape(nb, -1).mean(axis=1))
    else:
        mean, err = (block_mean if job.fixed else correlated_error)(wob[job.cut:], n.blocks)
    coarse = float("nan")
    if job.companion is not None:
        coarse = float(np.mean(job.companion.wob[job.cut:count]))
    notes = tuple(job.case.notes) + m.notes + ((job.warm_from,) if job.warm_from else ())
    if not job.converged and job.settle:
        notes += (f"run stopped at numerics.max_duration ({n.max_duration:g} s) before its last "
                  f"{SETTLE_BLOCKS} block means agreed within the tolerance ({n.tolerance:.0f} N): "
                  f"they span {max(blocks) - min(blocks):.0f} N",)
    elif not job.converged:
        notes += (f"run stopped at numerics.max_duration ({n.max_duration:g} s) before its mean WOB's standard "
                  f"error reached tolerance/√2 ({n.tolerance / math.sqrt(2):.0f} N): ± {err:.0f} N",)
    transient = job.cut * si if job.stated_transient is None else job.stated_transient
    return Run(time=(np.arange(count) + 1) * si, wob=wob.copy(), bit_velocity=vbit.copy(),
               top_velocity=vtop.copy(), mean_wob=mean, mean_wob_err=err, rop=float(np.mean(vbit[job.cut:])),
               hookload=m.hookload, with_tool=job.with_tool, n_nodes=m.n_nodes, dt=m.dt, wall_time=wall,
               notes=notes, snapshots=job.snapshots, duration=count * si, transient=transient,
               converged=job.converged, mean_wob_coarse=coarse, element_length=m.element_length,
               static_wob=m.wob, friction=friction, blocks=blocks)


_WARM = {"done": False}
_WARM_LOCK = threading.Lock()
WARM_UP_DOCUMENT = {  # a tiny run that touches every kernel path (batched, with and without the tool)
    "name": "warm-up", "survey": {"stations": [[0, 0, 0], [300, 0, 0]]}, "bit_depth": 300.0,
    "hole": {"bit_diameter": 0.2159, "casing_shoe": 100.0, "friction_cased": 0.25, "friction_open": 0.35},
    "mud": {"density": 1200.0, "plastic_viscosity": 0.03, "yield_point": 10.0, "flow_rate": 0.03},
    "string": [{"name": "pipe", "od": 0.127, "id": 0.1086, "to_surface": True, "linear_mass": 35.0}],
    "oscillator": {"distance_from_bit": 100.0, "force_amplitude": 1e4, "frequency": 15.0,
                   "shock_tool_stiffness": 2e7},
    "drilling": {"wob": 2e4, "rop_ref": 0.002, "wob_ref": 3e4, "wob_threshold": 5e3},
    "numerics": {"element_length": 10.0, "duration": 0.1, "transient": 0.05, "sample_interval": 0.001,
                 "blocks": 2},
}


def warm_up() -> None:
    """Compile (or load from Numba's cache) the kernels once per process, before the first real run — e.g.
    in a background thread at server start. Later calls return at once."""
    with _WARM_LOCK:
        if _WARM["done"]:
            return
        run_batch([RunRequest(WARM_UP_DOCUMENT, True), RunRequest(WARM_UP_DOCUMENT, False)])
        _WARM["done"] = True
