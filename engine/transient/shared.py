"""The shared-mesh kernel: runs on ONE mesh that differ only in a few rows (a placement sweep's tool runs on the
union of their tool nodes), stepped in lockstep with their coefficients shared.

    groups(jobs, dt, sps)           the steppers for runs sharing a time step: SharedGroups where enough runs
                                    share a mesh and a case (all but the tool), one BatchGroup for the rest
    SharedGroup(jobs, dt, sps)      the stepper (same interface as `steppers.BatchGroup`)
    advance_shared(...)             the Numba kernel
    SHARED_MIN_RUNS                 below this many runs the padded batched kernel is used instead

Why: the batched kernel (`dynamics.advance_batch`) carries every coefficient per node *and per run*, so a
node-step streams ≈ 9 arrays of the run's own data: it is bound by that traffic. Runs on one mesh have the same
stiffness, mass, damping, load and friction capacity almost everywhere; here those are 1-D arrays per node
(one load per row, shared by every run), and only the rows where some run differs ("special" rows: its tool's
rows, the surface node whose hookload is the run's own, the bit, and the rows whose friction capacity the
tool's weight changes through the static tension) carry per-run values, in small (R, B) tables. The state u,
v is laid out [node][run], runs innermost and contiguous, so the loop over runs vectorises; the 2-D arrays are
indexed directly (row views cost a prototype 3×). A row without wall contact (stick = 0: a vertical section)
skips the stick test: with zero capacity it gives the trial velocity exactly.

**Tools (the seam for several oscillators per run).** The forcing is per run and per tool: tool_node (B, K),
tool_pair_node (B, K) (pump-open model; −1 = none), tool_amp, tool_omega, tool_phase (B, K): tool j of run b
adds amp·sin(ω t + φ) on its node and minus that on its pair node. K ≥ 1; unused slots have node −1. Every tool
node and pair node must be a special row (`SharedGroup` makes them so). With one tool per run and φ = 0 the
result is `dynamics.advance`'s for each run (tests/engine/transient/test_shared.py).
"""
from __future__ import annotations

import math

import numpy as np

from engine.case import canonical_json
from engine.errors import InputError
from engine.jit import jit
from engine.transient.dynamics import STATE_HOLE_BOTTOM, STATE_ON_BOTTOM, STATE_TIME, bit_update
from engine.transient.model import tool_table
from engine.transient.setup import tool_free_document
from engine.transient.steppers import BatchGroup

# A row is shared where every run's value agrees with the first run's within this (relative): the runs' models
# differ there only by the rounding of integrals over their own soft-string grids (≤ 6e-13 on the study sweep;
# the tool's own rows differ by O(1)). The first run's value then stands for all: a change far below any
# physical figure, and `SharedGroup.kernel_args` gives each run's coefficients as the kernel steps them.
SHARE_RTOL = 1e-12
# From this many runs the shared kernel is faster than the padded one (benchmarks/bench_kernel.py, study sweep
# on its union mesh, time per node-step per run against the padded kernel's: B = 8 1.5x, B = 12 0.65x,
# B = 16 0.86–0.88x; at load 3–5).
SHARED_MIN_RUNS = 12
SHARED_MAX_SPECIAL = 0.25  # above this fraction of special rows the runs have too little in common to share


@jit
def advance_shared(u, v, k, dt_over_m, stick, stick_static, damp, load, special, sp_k, sp_dt_over_m, sp_stick,
                   sp_stick_static, sp_damp, sp_load, tool_node, tool_pair_node, tool_amp, tool_omega, tool_phase,
                   mass_bit, bit_fric, bit_fric_static, bit_damp_c, wob_th, inv_c_rop, fixed_bit, dt, n_samples,
                   steps_per_sample, state, out_wob, out_vbit, out_vtop, out_start):
    """`dynamics.advance` for B runs on one mesh in lockstep, in place; per-sample means from out_start.

    u, v: (N+1, B) displacement (m) and velocity (m/s), C-contiguous. Shared per node (N+1; k per element, N):
    k (N/m), dt_over_m (s/kg), stick, stick_static (m/s: friction impulse / mass with μ_k, μ_s), damp, load
    (N). special (N+1, int): −1 where the shared values hold for every run, else the row r of the per-run
    tables sp_* (R, B) that hold that node's values for each run (sp_k: its element below; unused at the bit;
    sp_load carries each step's tool forces during the step and is restored exactly, as `advance`'s load).
    The surface node and the bit node must be special. Tools: see the module docstring. Per-run scalars
    (B): mass_bit (kg), bit_fric, bit_fric_static (N), bit_damp_c (N·s/m), wob_th (N), inv_c_rop (N·s/m),
    fixed_bit. state (B, 4), outputs (B, S) as in `dynamics.advance_batch`.
    """
    n = u.shape[0] - 1
    nb = u.shape[1]
    n_tools = tool_node.shape[1]
    t = state[0, STATE_TIME]  # lockstep: every run has the same time
    on_bottom = np.empty(nb)
    hole_bottom = np.empty(nb)
    for b in range(nb):
        on_bottom[b] = state[b, STATE_ON_BOTTOM]
        hole_bottom[b] = state[b, STATE_HOLE_BOTTOM]
    force_sp = sp_load  # the special rows' loads; this step's tool forces ride on them (restored after it)
    saved_osc = np.zeros((nb, n_tools))
    saved_pair = np.zeros((nb, n_tools))
    t_prev = np.zeros(nb)  # tension of the element above the current row, per run
    acc_wob = np.zeros(nb)
    acc_vbit = np.zeros(nb)
    acc_vtop = np.zeros(nb)
    r_bit = special[n]
    for js in range(n_samples):
        for _ in range(steps_per_sample):
            for b in range(nb):
                for j in range(n_tools):
                    nd = tool_node[b, j]
                    if nd >= 0:
                        f = tool_amp[b, j] * math.sin(tool_omega[b, j] * t + tool_phase[b, j])
                        saved_osc[b, j] = force_sp[special[nd], b]
                        force_sp[special[nd], b] = saved_osc[b, j] + f
                        pn = tool_pair_node[b, j]
                        if pn >= 0:
                            saved_pair[b, j] = force_sp[special[pn], b]
                            force_sp[special[pn], b] = saved_pair[b, j] - f
            for b in range(nb):
                t_prev[b] = 0.0  # no element above the surface node
            for i in range(n):
                r = special[i]
                if r >= 0:
                    for b in range(nb):
                        tension = sp_k[r, b] * (u[i + 1, b] - u[i, b])
                        force = tension - t_prev[b] + force_sp[r, b]
                        vi = v[i, b]
                        vt = vi + sp_dt_over_m[r, b] * force
                        kinetic = sp_stick[r, b]
                        static = sp_stick_static[r, b]
                        jm = static if vi == 0.0 else kinetic
                        a = max(abs(vt) - jm, 0.0)
                        vn = math.copysign(a, vt) * sp_damp[r, b]
                        t_prev[b] = tension
                        v[i, b] = vn
                        u[i, b] = u[i, b] + dt * vn
                    continue
                ki = k[i]
                mi = dt_over_m[i]
                li = load[i]
                di = damp[i]
                kinetic = stick[i]
                static = stick_static[i]
                if static == 0.0 and kinetic == 0.0:
                    # No wall contact: zero capacity leaves the trial velocity as it is (the stick test with
                    # jm = 0 gives exactly vt), so the test is skipped.
                    for b in range(nb):
                        tension = ki * (u[i + 1, b] - u[i, b])
                        force = tension - t_prev[b] + li
                        vn = (v[i, b] + mi * force) * di
                        t_prev[b] = tension
                        v[i, b] = vn
                        u[i, b] = u[i, b] + dt * vn
                else:
                    for b in range(nb):
                        tension = ki * (u[i + 1, b] - u[i, b])
                        force = tension - t_prev[b] + li
                        vi = v[i, b]
                        vt = vi + mi * force
                        jm = static if vi == 0.0 else kinetic  # at rest: μ_s (a select, not a branch)
                        a = max(abs(vt) - jm, 0.0)
                        vn = math.copysign(a, vt) * di
                        t_prev[b] = tension
                        v[i, b] = vn
                        u[i, b] = u[i, b] + dt * vn
            for b in range(nb):
                # Bit node: spring above, its load, then friction and rock law solved together (as `advance`).
                vt = v[n, b] + sp_dt_over_m[r_bit, b] * (force_sp[r_bit, b] - t_prev[b])
                jb = bit_fric_static[b] if v[n, b] == 0.0 else bit_fric[b]
                vb, wob, ob = bit_update(vt, mass_bit[b], dt, jb, bit_damp_c[b], wob_th[b], inv_c_rop[b],
                                         on_bottom[b], fixed_bit[b])
                ub = u[n, b] + dt * vb
                if ob < 0.5 and ub >= hole_bottom[b] and not fixed_bit[b]:
                    wob += mass_bit[b] * vb / dt  # back on the hole bottom: a plastic impact (see `advance`)
                    ub = hole_bottom[b]
                    vb = 0.0
                    ob = 1.0
                if ob > 0.5 and ub > hole_bottom[b]:
                    hole_bottom[b] = ub
                on_bottom[b] = ob
                u[n, b] = ub
                v[n, b] = vb
                acc_wob[b] += wob
                acc_vbit[b] += vb
                acc_vtop[b] += v[0, b]
            for b in range(nb):
                for j in range(n_tools - 1, -1, -1):  # the reverse order: tools sharing a node restore it
                    nd = tool_node[b, j]
                    if nd >= 0:
                        pn = tool_pair_node[b, j]
                        if pn >= 0:
                            force_sp[special[pn], b] = saved_pair[b, j]
                        force_sp[special[nd], b] = saved_osc[b, j]
            t += dt
        for b in range(nb):
            out_wob[b, out_start + js] = acc_wob[b] / steps_per_sample
            out_vbit[b, out_start + js] = acc_vbit[b] / steps_per_sample
            out_vtop[b, out_start + js] = acc_vtop[b] / steps_per_sample
            acc_wob[b] = 0.0
            acc_vbit[b] = 0.0
            acc_vtop[b] = 0.0
    for b in range(nb):
        state[b, STATE_TIME] = t
        state[b, STATE_ON_BOTTOM] = on_bottom[b]
        state[b, STATE_HOLE_BOTTOM] = hole_bottom[b]


def groups(jobs, dt, sps) -> list:
    """Steppers for `jobs` (runs sharing dt and steps per sample): a `SharedGroup` for each set of at least
    SHARED_MIN_RUNS runs on one mesh whose cases differ only in the tool (so their coefficients agree but for
    a few rows; at most SHARED_MAX_SPECIAL of them special), one `steppers.BatchGroup` for all the others."""
    sets = {}
    for j in jobs:
        key = (j.model.md.tobytes(), canonical_json(tool_free_document(j.case)) if j.case is not None else None)
        sets.setdefault(key, []).append(j)
    out, rest = [], []
    for js in sets.values():
        if len(js) >= SHARED_MIN_RUNS:
            g = SharedGroup(js, dt, sps)
            if g.special_rows <= SHARED_MAX_SPECIAL * js[0].model.n_nodes:
                out.append(g)
                continue
        rest += js
    if rest:
        order = {id(j): i for i, j in enumerate(jobs)}
        out.append(BatchGroup(sorted(rest, key=lambda j: order[id(j)]), dt, sps))
    return out


def same_mesh(models) -> bool:
    """Whether the models share one mesh (the same node depths, to the bit)."""
    md = models[0].md
    return all(m.md.shape == md.shape and np.array_equal(m.md, md) for m in models[1:])


class SharedGroup:
    """Runs on one mesh and one time step, stepped by `advance_shared`: the coefficients every run has in
    common once per node, per-run values only on the rows where some run differs."""

    ROW_ARRAYS = ("dt_over_m", "stick", "stick_static", "damp", "load")

    def __init__(self, jobs, dt, sps):
        self.jobs, self.dt, self.sps = list(jobs), dt, sps
        models = [j.model for j in self.jobs]
        if not same_mesh(models):
            raise ValueError("SharedGroup: the runs are not on one mesh")
        nb, rows = len(models), models[0].n_nodes
        per_run = {name: np.stack([getattr(m, name) for m in models], axis=1) for name in self.ROW_ARRAYS}
        k_runs = np.zeros((rows, nb))
        k_runs[:-1] = np.stack([m.k for m in models], axis=1)
        per_run["k"] = k_runs
        if np.any(per_run["stick_static"] < per_run["stick"]):
            raise InputError("hole.static_friction_ratio: static friction below kinetic is not supported")
        differs = np.zeros(rows, dtype=bool)
        for a in per_run.values():
            differs |= np.any(np.abs(a - a[:, :1]) > SHARE_RTOL * np.abs(a[:, :1]), axis=1)
        differs[0] = differs[-1] = True  # the surface (its hookload) and the bit are always the runs' own
        self.tool_node, self.tool_pair_node, self.tool_amp, self.tool_omega, self.tool_phase = tool_table(models)
        for node in np.concatenate([self.tool_node.ravel(), self.tool_pair_node.ravel()]):
            if node >= 0:
                differs[node] = True  # the forcing is added on special rows only
        self.special = np.full(rows, -1, dtype=np.int64)
        self.special[differs] = np.arange(int(differs.sum()))
        first = models[0]
        self.k = np.ascontiguousarray(first.k)
        for name in self.ROW_ARRAYS:
            setattr(self, name, np.ascontiguousarray(getattr(first, name)))
        self.sp = {name: np.ascontiguousarray(a[differs]) for name, a in per_run.items()}
        self.u = np.ascontiguousarray(np.stack([m.u0 for m in models], axis=1))
        self.v = np.zeros((rows, nb))
        for b, j in enumerate(self.jobs):
            if j.v0 is not None:
                self.v[:, b] = j.v0  # a warm start (engine.transient.runner)
        self.state = np.array([(0.0, 1.0, m.u0[-1], 0.0) if j.state0 is None else j.state0
                               for j, m in zip(self.jobs, models)])
        self.mass_bit = np.array([m.mass[-1] for m in models])
        self.bit_fric = np.array([m.bit_fric for m in models])
        self.bit_fric_static = np.array([m.bit_fric_static for m in models])
        self.bit_damp_c = np.array([m.bit_damp_c for m in models])
        self.wob_th = np.array([m.wob_th for m in models])
        self.inv_c_rop = np.array([m.inv_c_rop for m in models])
        self.fixed_bit = np.array([m.fixed_bit for m in models], dtype=np.bool_)
        n_max = max(j.n_max for j in self.jobs)
        self.out = [np.empty((nb, n_max)) for _ in range(3)]

    def kernel_args(self, model) -> tuple:
        """`model.kernel_args()` (the arguments of `dynamics.advance`) for one of the group's runs, with the
        coefficients the shared kernel steps (the shared rows' values where the run had its own, within
        SHARE_RTOL of them)."""
        shared = self.special < 0
        arrays = {}
        for name in ("k",) + self.ROW_ARRAYS:
            a = getattr(model, name).copy()
            mask = shared[:-1] if name == "k" else shared
            a[mask] = getattr(self, name)[mask]
            arrays[name] = a
        args = list(model.kernel_args())
        for i, name in ((0, "k"), (1, "dt_over_m"), (2, "stick"), (3, "stick_static"), (4, "damp"), (5, "load")):
            args[i] = arrays[name]
        return tuple(args)

    @property
    def special_rows(self) -> int:
        return len(self.sp["k"])

    def advance(self, start: int, count: int, checkpoint: bool = True) -> None:
        """Step every run `count` samples from sample `start` (`checkpoint` is for the single run's marks)."""
        sp = self.sp
        advance_shared(self.u, self.v, self.k, self.dt_over_m, self.stick, self.stick_static, self.damp, self.load,
                       self.special, sp["k"], sp["dt_over_m"], sp["stick"], sp["stick_static"], sp["damp"],
                       sp["load"], self.tool_node, self.tool_pair_node, self.tool_amp, self.tool_omega,
                       self.tool_phase, self.mass_bit, self.bit_fric, self.bit_fric_static, self.bit_damp_c,
                       self.wob_th, self.inv_c_rop, self.fixed_bit, self.dt, count, self.sps, self.state, *self.out,
                       start)
        for b, j in enumerate(self.jobs):
            j.wob, j.vbit, j.vtop = self.out[0][b], self.out[1][b], self.out[2][b]

    def finite(self) -> np.ndarray:
        return np.all(np.isfinite(self.u), axis=0)

    def fields(self, job) -> tuple:
        """(u, v, kernel state) of one of the group's runs now (copies)."""
        b = next(i for i, j in enumerate(self.jobs) if j is job)
        return self.u[:, b].copy(), self.v[:, b].copy(), self.state[b].copy()

    def drop_done(self) -> None:
        """Compact the per-run arrays to the runs still going."""
        keep = [b for b, j in enumerate(self.jobs) if not j.done]
        if len(keep) == len(self.jobs):
            return
        for b, j in enumerate(self.jobs):  # the finished runs keep their own copies of their series
            if j.done:
                j.wob, j.vbit, j.vtop = (o[b].copy() for o in self.out)
        self.jobs = [self.jobs[b] for b in keep]
        if not keep:
            return
        self.u = np.ascontiguousarray(self.u[:, keep])
        self.v = np.ascontiguousarray(self.v[:, keep])
        self.sp = {name: np.ascontiguousarray(a[:, keep]) for name, a in self.sp.items()}
        for name in ("tool_node", "tool_pair_node", "tool_amp", "tool_omega", "tool_phase", "mass_bit", "bit_fric",
                     "bit_fric_static", "bit_damp_c", "wob_th", "inv_c_rop", "fixed_bit", "state"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[keep]))
        self.out = [np.ascontiguousarray(o[keep]) for o in self.out]
