"""How runs step: the arrays around the two kernels, and the book-keeping of each run while it steps.

    Job              one run (or its coarse companion) while it steps: its model, series, cut, marks
    BatchGroup       runs sharing a time step, padded to one node count, stepped by `dynamics.advance_batch`
    SingleRun        one run in the single-run kernel `dynamics.advance` (contact update, friction
                     diagnostics, node-field snapshots: what the batched kernel leaves out)

Both steppers offer advance(start, count, checkpoint), finite() and drop_done(); `engine.transient.runner`
decides how far they go and when a run is done.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from engine.errors import InputError
from engine.transient import dynamics
from engine.transient.model import tool_table


@dataclass
class Job:
    """Book-keeping of one run (or companion) while it steps."""

    index: int  # request index
    case: object
    model: object
    with_tool: bool
    companion_of: "Job | None"
    n_max: int  # samples at most
    fixed: bool
    wob: np.ndarray = None
    vbit: np.ndarray = None
    vtop: np.ndarray = None
    done: bool = False
    cut: int = 0  # first averaged sample (fixed: known from the start; else set when the run is done)
    converged: bool = True
    companion: "Job | None" = None
    diagnostics: bool = False
    # Diagnostics: (friction sums, sliding counts, u, v, time) at each check point, stop and the end, so the
    # averaged window can start at a check point found only afterwards (differences of running sums).
    marks: dict = None
    steps_per_sample: int = 1
    stops: tuple[int, ...] = ()  # sample counts the batch must stop at for this run (snapshots, a fixed cut)
    snapshot_at: frozenset = frozenset()  # sample counts whose node fields are kept
    snapshots: dict = field(default_factory=dict)  # time (s) -> {"md", "velocity", "tension"}
    stated_transient: float | None = None  # s, a transient the request stated (reported as given)
    settle: int = 0  # samples per settle block of a settling tool run (0: not one; engine.transient.runner)
    # Warm start (engine.transient.runner): the batch's sample count when the run started (0: with the batch),
    # its first velocity field and kernel state (None: at rest, in the static state), and where it came from.
    start: int = 0
    v0: np.ndarray | None = None
    state0: np.ndarray | None = None
    warm_from: str = ""
    static_u0: np.ndarray | None = None  # the model's static displacement (m; its u0 before a warm start)

    def align(self, cut: int) -> int:
        """The first sample count ≥ cut where a diagnostics job has a mark (else cut itself)."""
        if not self.marks:
            return cut
        return min((c for c in self.marks if c >= cut), default=cut)


class BatchGroup:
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
        self.state = np.zeros((nb, 4))
        scalars = ("mass_bit", "bit_fric", "bit_fric_static", "bit_damp_c", "wob_th", "inv_c_rop")
        for name in scalars:
            setattr(self, name, np.empty(nb))
        self.fixed_bit = np.empty(nb, dtype=np.bool_)
        for b, m in enumerate(models):
            p = rows - m.n_nodes
            self.u[p:, b] = m.u0
            if self.jobs[b].v0 is not None:
                self.v[p:, b] = self.jobs[b].v0
            self.k[p:, b] = m.k
            self.dt_over_m[p:, b] = m.dt_over_m
            self.stick[p:, b] = m.stick
            self.stick_static[p:, b] = m.stick_static  # μ_s: the capacity that holds a node at rest
            if np.any(self.stick_static[p:, b] < m.stick):
                # The batched kernel's branch-free stick test relies on μ_s ≥ μ_k.
                raise InputError("hole.static_friction_ratio: static friction below kinetic is not supported")
            self.damp[p:, b] = m.damp
            self.load[p:, b] = m.load
            self.top[b] = p
            self.state[b] = (0.0, 1.0, m.u0[-1], 0.0) if self.jobs[b].state0 is None else self.jobs[b].state0
            for name, value in zip(scalars, (m.mass[-1], m.bit_fric, m.bit_fric_static,
                                             m.bit_damp_c, m.wob_th, m.inv_c_rop)):
                getattr(self, name)[b] = value
            self.fixed_bit[b] = m.fixed_bit
        # The tools, (B, K) (K: the most any run has), on the padded rows.
        self.tool_node, self.tool_pair_node, self.tool_amp, self.tool_omega, self.tool_phase = \
            tool_table(models, self.top)
        n_max = max(j.n_max for j in self.jobs)
        self.out = [np.empty((nb, n_max)) for _ in range(3)]

    def advance(self, start: int, count: int, checkpoint: bool = True) -> None:
        """Step every run `count` samples from sample `start` (`checkpoint` is for the single run's marks)."""
        dynamics.advance_batch(self.u, self.v, self.k, self.dt_over_m, self.stick, self.stick_static, self.damp,
                               self.load, self.top, self.mass_bit, self.tool_node, self.tool_pair_node, self.tool_amp,
                               self.tool_omega, self.tool_phase, self.bit_fric, self.bit_fric_static, self.bit_damp_c,
                               self.wob_th,
                               self.inv_c_rop,
                               self.fixed_bit, self.dt, count, self.sps, self.state, *self.out, start)
        for b, j in enumerate(self.jobs):
            j.wob, j.vbit, j.vtop = self.out[0][b], self.out[1][b], self.out[2][b]

    def finite(self) -> np.ndarray:
        return np.all(np.isfinite(self.u), axis=0)

    def fields(self, job) -> tuple:
        """(u, v, kernel state) of one of the group's runs now: copies, on the run's own nodes."""
        b = next(i for i, j in enumerate(self.jobs) if j is job)
        p = self.top[b]
        return self.u[p:, b].copy(), self.v[p:, b].copy(), self.state[b].copy()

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
        for name in ("top", "tool_node", "tool_pair_node"):
            a = getattr(self, name)[keep]
            setattr(self, name, np.ascontiguousarray(np.where(a >= 0, a - trim, -1) if name != "top" else a - trim))
        for name in ("mass_bit", "tool_amp", "tool_omega", "tool_phase", "bit_fric", "bit_fric_static", "bit_damp_c",
                     "wob_th", "inv_c_rop", "fixed_bit"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[keep]))
        self.state = np.ascontiguousarray(self.state[keep])
        self.out = [np.ascontiguousarray(o[keep]) for o in self.out]


class SingleRun:
    """One run in the single-run kernel: the contact-update option, friction diagnostics and node-field
    snapshots, which the batched kernel leaves out."""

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
        self.args = m.kernel_args()
        job.wob, job.vbit, job.vtop = (np.empty(job.n_max) for _ in range(3))

    def advance(self, start: int, count: int, checkpoint: bool = True) -> None:
        """Step the run `count` samples from sample `start`. The friction sums run from the job's cut (a fixed
        run's first averaged sample; 0 for an accuracy-controlled run, whose cut is found afterwards from the
        marks); a diagnostics run marks its sums at each `checkpoint` (a step ending on a check point), at its
        stops and at its end, so its window does not depend on the other runs of the batch."""
        j = self.jobs[0]
        end = start + count
        dynamics.advance(self.u, self.v, *self.args, count, self.sps, self.state, j.wob, j.vbit, j.vtop, start,
                         j.diagnostics and start >= j.cut, self.acc_fric, self.acc_slide)
        if j.diagnostics and (checkpoint or end >= j.n_max or end in j.stops):
            self._mark(end)
        if end in j.snapshot_at:
            m = j.model
            j.snapshots[end * j.case.numerics.sample_interval] = {"md": m.md.copy(), "velocity": self.v.copy(),
                                                                   "tension": m.k * np.diff(self.u)}

    def fields(self, job) -> tuple:
        """(u, v, kernel state) of the run now (copies)."""
        return self.u.copy(), self.v.copy(), self.state.copy()

    def _mark(self, count: int) -> None:
        self.jobs[0].marks[count] = (self.acc_fric.copy(), self.acc_slide.copy(), self.u.copy(), self.v.copy(),
                                     float(self.state[dynamics.STATE_TIME]))

    def finite(self) -> np.ndarray:
        return np.array([np.all(np.isfinite(self.u))])

    def drop_done(self) -> None:
        self.jobs = [j for j in self.jobs if not j.done]


@dataclass(frozen=True, eq=False)
class SettledState:
    """What a settled run has moved away from its static state, to warm start other runs (`warm_from_state`).

    md: node MDs (m); tension_shift: per element, the tension minus the static tension (N); surface_shift: the
    surface node's displacement from its static one (m); velocity: per node (m/s); bit_gap: the hole bottom
    minus the bit's displacement (m); on_bottom (1.0 / 0.0); time: the run's time (s); omegas: its tools' ω
    (rad/s); dt: its time step (s); tool_md: MD of its (lowest) tool's bottom (m)."""

    md: np.ndarray
    tension_shift: np.ndarray
    surface_shift: float
    velocity: np.ndarray
    bit_gap: float
    on_bottom: float
    time: float
    omegas: np.ndarray
    dt: float
    tool_md: float


def settled_state(model, static_u0, u, v, state, tool_md: float) -> SettledState:
    """The `SettledState` of a run (`model`, whose static displacement is `static_u0`) now at displacement u,
    velocity v and kernel state `state`; tool_md: MD of its tool's bottom (m)."""
    return SettledState(md=model.md.copy(), tension_shift=model.k * (np.diff(u) - np.diff(static_u0)),
                        surface_shift=float(u[0] - static_u0[0]), velocity=v.copy(),
                        bit_gap=float(state[dynamics.STATE_HOLE_BOTTOM] - u[-1]),
                        on_bottom=float(state[dynamics.STATE_ON_BOTTOM]), time=float(state[dynamics.STATE_TIME]),
                        omegas=model.tool_omegas.copy(), dt=model.dt, tool_md=float(tool_md))


def warm_from_state(settled: SettledState, model, tool_md: float):
    """A warm start for `model` (its tool's bottom at MD `tool_md`, m) from another run's settled state:
    (u0, v0, state0, tool phases), or None when the two cannot continue one another (other tools' frequencies
    or another time step).

    The settled run's fields are taken at the same distance from the tool, not at the same MD: what a tool
    changes (the friction it releases, the waves it sends) moves with it, and on the study sweep (18 Hz) runs
    warm started from the fields of a placement 25–100 m away then settled in 129–142 s in all against
    155–178 s at the same MD (docs/model.md, "Warm starts"). Each element's tension is its own static tension
    plus the settled run's shift from its static tension there (linear between the settled run's elements;
    beyond its ends, its end values), integrated down from the surface node, shifted as the settled run's
    was; each node takes the settled run's velocity there. The run starts at time 0 (with the runs it steps
    with) and its tools' phases advance by ω × the settled run's time, so the forcing carries on where the
    settled run's was; the bit keeps the settled run's gap to the hole bottom and its on-bottom flag."""
    if (len(settled.omegas) != model.n_tools
            or not np.allclose(settled.omegas, model.tool_omegas, rtol=1e-12, atol=0)
            or abs(settled.dt - model.dt) > 1e-12 * model.dt):
        return None
    offset = tool_md - settled.tool_md  # this run's MD minus the settled run's, at the same place to the tool
    mid_s = 0.5 * (settled.md[1:] + settled.md[:-1])
    mid = 0.5 * (model.md[1:] + model.md[:-1]) - offset
    shift = settled.surface_shift
    stretch = np.interp(mid, mid_s, settled.tension_shift) / model.k
    u0 = model.u0 + np.concatenate([[shift], shift + np.cumsum(stretch)])
    v0 = np.interp(model.md - offset, settled.md, settled.velocity)
    state0 = np.array([0.0, settled.on_bottom, u0[-1] + settled.bit_gap, 0.0])
    phases = np.mod(model.tool_phases + model.tool_omegas * settled.time, 2 * np.pi)
    return u0, v0, state0, phases
