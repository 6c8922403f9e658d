"""The run runner: many transient runs stepped together in the batched kernel, each as long as it needs.

    run_batch(requests, progress=None, cancel=None, on_run=None) -> list[Run]

A `RunRequest` is a case's normalised document (SI, survey inline: picklable, self-contained, so it can go
to another process), with or without the tool, a caller's tag, and whether a coarser companion run should
estimate the mesh error. `run_batch` is a plain module-level function (it pickles by name, for dask).

**Batching.** Runs that share a time step advance in lockstep in `dynamics.advance_batch`, the run index
innermost (structure of arrays, so the per-node work vectorises across runs). Runs with different node counts
(placements differ; the baseline has no tool nodes) are *padded* with inert nodes above the surface rather
than grouped by shape: every run then has its bit on the last row, and padding costs only the few rows by
which node counts differ (≈ 0.3 % on the study case). The time step is quantised to a whole number of steps
per sample (dt = sample_interval / steps), so runs of one case almost always share it; runs that do not go
into a separate group. Groups advance chunk by chunk, so every run has the same number of samples at every
check. Runs that are done drop out (the arrays are compacted) and the rest carry on. Runs with the
contact-update option, and runs recording friction diagnostics, take the single-run kernel (`dynamics.advance`,
which has both), one by one.

**Run length.** With `numerics.duration` given a run has that fixed length and averages after
`numerics.transient` (10 s by default), as before. Otherwise it is accuracy-controlled: every CHECK_SECONDS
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
import time
from dataclasses import dataclass, replace

import numpy as np

from engine.transient import dynamics
from engine.errors import InputError

CHECK_SECONDS = 0.5  # simulated time between accuracy checks / cancel checks / progress reports
MSER_BLOCK_SECONDS = 0.25  # block length of the means the transient detection looks at


@dataclass(frozen=True)
class RunRequest:
    """One run to make: a case's normalised document (`Case.document`), with or without the tool, a caller's
    tag (returned untouched in `Run.tag`), and `companion`: also make a run on a twice coarser mesh.
    `hookload` (N): hold this hookload instead of the static one for the target WOB (the 'hookload' DETF
    basis, `study.tool_hookload`). `diagnostics`: also record each node's mean wall friction and sliding
    fraction over the averaged window (`Run.friction`, for `study.friction_release`); such a run takes the
    single-run kernel, which has the accumulators, and its transient cut is rounded up to a check point."""

    document: dict
    with_tool: bool
    tag: object = None
    companion: bool = False
    hookload: float | None = None
    diagnostics: bool = False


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


@dataclass
class _Job:
    """Book-keeping of one run (or companion) while it steps."""

    index: int  # request index
    case: object
    model: object
    with_tool: bool
    companion_of: "_Job | None"
    n_max: int  # samples at most
    fixed: bool
    wob: np.ndarray = None
    vbit: np.ndarray = None
    vtop: np.ndarray = None
    done: bool = False
    cut: int = 0
    converged: bool = True
    companion: "_Job | None" = None
    diagnostics: bool = False
    # Diagnostics: (friction sums, sliding counts, u, v, time) at each sample count the kernel stopped at, so
    # the averaged window can start at a check point found only afterwards (differences of running sums).
    marks: dict = None

    def align(self, cut: int) -> int:
        """The first sample count ≥ cut where a diagnostics job has a mark (else cut itself)."""
        if not self.marks:
            return cut
        return min((c for c in self.marks if c >= cut), default=cut)


def _plan(case, with_tool, coarsen=1.0, hookload=None):
    from engine import study

    model = study.build_model(case, with_tool, coarsen=coarsen, hookload=hookload)
    n = case.numerics
    sps = max(1, math.ceil(n.sample_interval / model.dt))
    dt = n.sample_interval / sps  # a whole number of steps per sample: exact sample times
    return replace(model, dt=dt), sps


def _check(job: _Job, count: int) -> None:
    """Decide whether an accuracy-controlled job is done after `count` samples (sets done, cut, converged)."""
    n = job.case.numerics
    si = n.sample_interval
    if count >= job.n_max:
        job.done = True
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


class _Group:
    """Runs sharing dt, stepped by `dynamics.advance_batch` (padded above the surface to one node count)."""

    def __init__(self, jobs, dt, sps):
        self.jobs, self.dt, self.sps = list(jobs), dt, sps
        models = [j.model for j in self.jobs]
        rows = max(m.n_nodes for m in models)
        nb = len(models)
        self.u, self.v = np.zeros((rows, nb)), np.zeros((rows, nb))
        self.k = np.zeros((rows - 1, nb))
        self.dt_over_m, self.stick, self.damp, self.load = (np.zeros((rows, nb)) for _ in range(4))
        self.stick_static = np.zeros((rows, nb))
        self.damp[:] = 1.0
        self.top = np.empty(nb, dtype=np.int64)
        self.osc_node = np.empty(nb, dtype=np.int64)
        self.osc_pair_node = np.empty(nb, dtype=np.int64)
        self.state = np.zeros((nb, 4))
        scalars = ("mass_bit", "osc_amp", "osc_omega", "bit_fric", "bit_fric_static", "bit_damp_c", "wob_th",
                   "inv_c_rop")
        for name in scalars:
            setattr(self, name, np.empty(nb))
        self.fixed_bit = np.empty(nb, dtype=np.bool_)
        for b, m in enumerate(models):
            p = rows - m.n_nodes
            self.u[p:, b] = m.u0
            self.k[p:, b] = m.k
            self.dt_over_m[p:, b] = m.dt_over_m
            self.stick[p:, b] = m.stick
            fric_static = getattr(m, "fric_static", None)  # μ_s ≠ μ_k (Seam C); else the kinetic capacity
            self.stick_static[p:, b] = m.stick if fric_static is None else fric_static * m.dt / m.mass
            if np.any(self.stick_static[p:, b] < m.stick):
                # The batched kernel's branch-free stick test relies on μ_s ≥ μ_k.
                raise InputError("hole.static_friction_ratio: static friction below kinetic is not supported")
            self.damp[p:, b] = m.damp
            self.load[p:, b] = m.load
            self.top[b] = p
            self.osc_node[b] = m.osc_node + p if m.osc_node >= 0 else -1
            self.osc_pair_node[b] = m.osc_pair_node + p if m.osc_pair_node >= 0 else -1
            self.state[b] = (0.0, 1.0, m.u0[-1], 0.0)
            for name, value in zip(scalars, (m.mass[-1], m.osc_amp, m.osc_omega, m.bit_fric,
                                             getattr(m, "bit_fric_static", m.bit_fric), m.bit_damp_c, m.wob_th,
                                             m.inv_c_rop)):
                getattr(self, name)[b] = value
            self.fixed_bit[b] = m.fixed_bit
        n_max = max(j.n_max for j in self.jobs)
        self.out = [np.empty((nb, n_max)) for _ in range(3)]

    def advance(self, start: int, count: int) -> None:
        dynamics.advance_batch(self.u, self.v, self.k, self.dt_over_m, self.stick, self.stick_static, self.damp,
                               self.load, self.top, self.mass_bit, self.osc_node, self.osc_pair_node, self.osc_amp,
                               self.osc_omega, self.bit_fric, self.bit_fric_static, self.bit_damp_c, self.wob_th,
                               self.inv_c_rop,
                               self.fixed_bit, self.dt, count, self.sps, self.state, *self.out, start)
        for b, j in enumerate(self.jobs):
            j.wob, j.vbit, j.vtop = self.out[0][b], self.out[1][b], self.out[2][b]

    def finite(self) -> np.ndarray:
        return np.all(np.isfinite(self.u), axis=0)

    def drop_done(self) -> None:
        """Compact the arrays to the runs still going (and trim padding rows nobody needs any more)."""
        keep = [b for b, j in enumerate(self.jobs) if not j.done]
        if len(keep) == len(self.jobs):
            return
        for b, j in enumerate(self.jobs):  # the finished runs keep their own copies of their series
            if j.done:
                j.wob, j.vbit, j.vtop = (o[b].copy() for o in self.out)
        self.jobs = [self.jobs[b] for b in keep]
        if not keep:
            return
        trim = int(min(self.top[keep]))
        for name in ("u", "v", "k", "dt_over_m", "stick", "stick_static", "damp", "load"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[trim:, keep]))
        for name in ("top", "osc_node", "osc_pair_node"):
            a = getattr(self, name)[keep]
            setattr(self, name, np.where(a >= 0, a - trim, -1) if name != "top" else a - trim)
        for name in ("mass_bit", "osc_amp", "osc_omega", "bit_fric", "bit_fric_static", "bit_damp_c", "wob_th",
                     "inv_c_rop", "fixed_bit"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[keep]))
        self.state = np.ascontiguousarray(self.state[keep])
        self.out = [np.ascontiguousarray(o[keep]) for o in self.out]


class _Single:
    """One run in the single-run kernel (the contact-update option and diagnostics, which the batched kernel
    leaves out)."""

    def __init__(self, job, dt, sps):
        self.jobs, self.dt, self.sps = [job], dt, sps
        m = job.model
        self.u, self.v = m.u0.copy(), np.zeros_like(m.u0)
        self.state = np.array([0.0, 1.0, m.u0[-1], 0.0])
        self.acc_fric = np.zeros(m.n_nodes if job.diagnostics else 0)
        self.acc_slide = np.zeros_like(self.acc_fric)
        if job.diagnostics:
            job.marks = {}
            self._mark(0)
        self.args = (m.k, m.dt_over_m, m.stick, m.stick_static, m.damp, m.load, m.mass, m.osc_node,
                     m.osc_pair_node, m.osc_amp, m.osc_omega, m.bit_fric, m.bit_fric_static, m.bit_damp_c, m.wob_th,
                     m.inv_c_rop, m.fixed_bit, m.contact_a, m.contact_b, m.contact_c, m.fric_coef, m.update_contact,
                     dt)
        job.wob, job.vbit, job.vtop = (np.empty(job.n_max) for _ in range(3))

    def advance(self, start: int, count: int) -> None:
        j = self.jobs[0]
        dynamics.advance(self.u, self.v, *self.args, count, self.sps, self.state, j.wob, j.vbit, j.vtop, start,
                         j.diagnostics, self.acc_fric, self.acc_slide)
        if j.diagnostics:
            self._mark(start + count)

    def _mark(self, count: int) -> None:
        self.jobs[0].marks[count] = (self.acc_fric.copy(), self.acc_slide.copy(), self.u.copy(), self.v.copy(),
                                     float(self.state[dynamics.STATE_TIME]))

    def finite(self) -> np.ndarray:
        return np.array([np.all(np.isfinite(self.u))])

    def drop_done(self) -> None:
        self.jobs = [j for j in self.jobs if not j.done]


def run_batch(requests, progress=None, cancel=None, on_run=None) -> list:
    """Make the runs of `requests` together; returns one `study.Run` per request, in order.

    progress(seconds) is called with the simulated seconds advanced since the last call (summed over the
    runs), every CHECK_SECONDS of simulated time; setting the `threading.Event` `cancel` raises
    `study.Cancelled` at the next check; on_run(index, run) is called as each run finishes.
    """
    from engine import study
    from engine.case import parse_case

    requests = list(requests)
    t0 = time.perf_counter()
    jobs, cases = [], {}
    for i, r in enumerate(requests):
        key = id(r.document)
        case = cases.get(key) or parse_case(r.document)
        cases[key] = case
        n = case.numerics
        n_max = int(round((n.duration if n.fixed else n.max_duration) / n.sample_interval))
        model, sps = _plan(case, r.with_tool, hookload=r.hookload)
        job = _Job(i, case, model, r.with_tool, None, n_max, n.fixed, diagnostics=r.diagnostics)
        if n.fixed:
            job.cut = int(np.sum((np.arange(n_max) + 1) * n.sample_interval <= (n.transient if n.transient is not None
                                                                               else study.FIXED_TRANSIENT)))
        jobs.append((job, sps))
        if r.companion:
            cmodel, csps = _plan(case, r.with_tool, coarsen=2.0, hookload=r.hookload)
            comp = _Job(i, case, cmodel, r.with_tool, job, n_max, n.fixed)
            job.companion = comp
            jobs.append((comp, csps))
    groups = []
    by_key = {}
    for job, sps in jobs:
        if job.model.update_contact or job.diagnostics:
            groups.append(_Single(job, job.model.dt, sps))
        else:
            by_key.setdefault((job.case.numerics.sample_interval, sps, job.model.dt), []).append(job)
    groups += [_Group(js, key[2], key[1]) for key, js in by_key.items()]
    results = [None] * len(requests)
    # All runs start together and advance to the same sample count, so every accuracy check sees the same
    # count in every group. The step between checks is CHECK_SECONDS (less where a fixed run ends sooner).
    count = 0
    active = [g for g in groups if g.jobs]
    while active:
        if cancel is not None and cancel.is_set():
            raise study.Cancelled()
        live = [j for g in active for j in g.jobs]
        chunk = min(max(1, int(round(CHECK_SECONDS / j.case.numerics.sample_interval))) for j in live)
        step = chunk - count % chunk
        step = min([step] + [j.n_max - count for j in live])
        for g in active:
            g.advance(count, step)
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
            if j.fixed:
                j.done = count >= j.n_max
            elif count % chunk == 0 or count >= j.n_max:
                _check(j, count)
            if j.done and j.companion is not None:
                j.companion.done = True
        for g in active:
            g.drop_done()
        for j in live:
            if j.done and j.companion_of is None:
                results[j.index] = _finish(j, count, time.perf_counter() - t0)
                if on_run is not None:
                    on_run(j.index, results[j.index])
        active = [g for g in active if g.jobs]
    return results


def _finish(job: _Job, count: int, wall: float):
    """The `study.Run` of a finished job (its companion, if any, averaged over the same window)."""
    from engine import study

    n = job.case.numerics
    m = job.model
    si = n.sample_interval
    wob, vbit, vtop = job.wob[:count], job.vbit[:count], job.vtop[:count]
    friction = None
    if job.diagnostics:
        # The window from the check point at (or after) the cut to the end: differences of the running sums.
        job.cut = job.align(job.cut)
        f0, s0, u0, v0, t0 = job.marks[job.cut]
        f1, s1, u1, v1, _ = job.marks[count]
        steps = (count - job.cut) * int(round(si / m.dt))
        friction = study._friction_record(m, f1 - f0, s1 - s0, u1 - u0, v1 - v0, t0, steps,
                                          study.tool_md(job.case) if job.with_tool else None)
    # Fixed runs report the plain block-averaging error (as before); accuracy-controlled ones the corrected
    # error their stopping rule used.
    mean, err = (block_mean if job.fixed else correlated_error)(wob[job.cut:], n.blocks)
    coarse = float("nan")
    if job.companion is not None:
        coarse = float(np.mean(job.companion.wob[job.cut:count]))
    notes = tuple(job.case.notes) + m.notes
    if not job.converged:
        notes += (f"run stopped at numerics.max_duration ({n.max_duration:g} s) before its mean WOB's standard "
                  f"error reached tolerance/√2 ({n.tolerance / math.sqrt(2):.0f} N): ± {err:.0f} N",)
    return study.Run(time=(np.arange(count) + 1) * si, wob=wob.copy(), bit_velocity=vbit.copy(),
                     top_velocity=vtop.copy(), mean_wob=mean, mean_wob_err=err, rop=float(np.mean(vbit[job.cut:])),
                     hookload=m.hookload, with_tool=job.with_tool, n_nodes=m.n_nodes, dt=m.dt, wall_time=wall,
                     notes=notes, duration=count * si, transient=job.cut * si, converged=job.converged,
                     mean_wob_coarse=coarse, element_length=m.element_length, static_wob=m.wob, friction=friction)


_WARM = {"done": False}
_WARM_LOCK = __import__("threading").Lock()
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
