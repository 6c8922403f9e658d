"""Compiled kernels of the axial slide-drilling simulation, and a plain NumPy twin of one step.

The string is a chain of lumped masses (nodes 0 = surface ... N = bit) joined by springs. Sign convention:
displacement u and velocity v positive *down the hole*; element tension positive in tension.

Time stepping is leapfrog (velocity Verlet with velocities at half steps): v^{n+½} from the forces at u^n,
then u^{n+1} = u^n + Δt v^{n+½}. Coulomb friction and the bit's rock law are applied *implicitly* in the
velocity update, which is what makes them exact (no regularisation):

* friction: the trial velocity without friction is v*; the friction impulse can remove at most
  J/m = μ w_c ℓ Δt / m from it. If |v*| ≤ J/m the node sticks (v = 0), else J/m is taken off against v*.
  (A tanh or viscous law instead lets a node creep under any static load.)
  μ_s ≠ μ_k: a node whose velocity is exactly 0.0 (it stuck in the previous step, or starts at rest) is
  tested against `stick_static` (μ_s), a moving node against `stick` (μ_k); the bit likewise with
  `bit_fric_static` / `bit_fric`. With μ_s = μ_k the two arrays are equal and nothing changes.
* viscous mud drag c·ℓ is implicit too: v_new = (m v* − J sgn v*) / (m + c ℓ Δt).
* bit: ROP = C (WOB − WOB_th) when drilling, 0 ≤ WOB ≤ WOB_th when it holds still, WOB = 0 off bottom.
  1/C is a very stiff dashpot (~3e7 N·s/m), so it is solved with the velocity, never explicitly.

State vector `state` (float64[4]): time (s), on_bottom (1.0/0.0), hole bottom displacement (m), spare.
"""
from __future__ import annotations

import math

import numpy as np

from engine.jit import jit

STATE_TIME, STATE_ON_BOTTOM, STATE_HOLE_BOTTOM = 0, 1, 2


@jit
def bit_update(v_trial, m, dt, fric, damp_c, wob_th, inv_c_rop, on_bottom, fixed_bit):
    """New bit velocity (m/s, + down), bit reaction WOB (N, ≥ 0 unless fixed) and on-bottom flag.

    v_trial is the bit node's velocity after all forces except friction and the bit reaction.
    Solves m (v − v_old) = Δt (F − c v − J sgn v − R(v)) with the set-valued rock law, case by case.
    """
    p = m * v_trial  # trial momentum, without friction or bit reaction
    if fixed_bit:
        # A fixed end: the reaction is whatever holds the bit still (may be tensile).
        return 0.0, p / dt, 1.0
    if on_bottom > 0.5:
        # Drilling: v > 0 with R = WOB_th + v / C (friction acts up).
        v_down = (p - dt * (wob_th + fric)) / (m + damp_c * dt + dt * inv_c_rop)
        if v_down > 0.0:
            return v_down, wob_th + v_down * inv_c_rop, 1.0
        # Lifting off: v < 0 with R = 0 (friction acts down).
        v_up = (p + dt * fric) / (m + damp_c * dt)
        if v_up < 0.0:
            return v_up, 0.0, 0.0
        # Held still: the bit takes what it can up to the threshold, friction the rest (|rest| ≤ J).
        r = p / dt
        if r < 0.0:
            r = 0.0
        elif r > wob_th:
            r = wob_th
        return 0.0, r, 1.0
    # Off bottom: a free node with friction.
    a = abs(p) - dt * fric
    if a <= 0.0:
        return 0.0, 0.0, 0.0
    return math.copysign(a, p) / (m + damp_c * dt), 0.0, 0.0


@jit
def sweep_nodes(u, v, k, dt_over_m, stick, stick_static, damp, load, contact_a, contact_b, contact_c, fric_coef,
                update_contact, dt, n, diagnostics, acc_fric, acc_slide):
    """One step of nodes 0 … n−1 of `advance` (the bit node is `advance`'s own): tensions, contact and the
    stick test, in place; returns the tension of the element above the bit node (N).

    A function of its own for speed, not for reuse: compiled inside `advance` (with the tools' loops around it)
    this loop took 5.1 ns per node-step on the study case; alone, 1.07 ns, the same numbers to the last bit
    (LLVM optimises the small loop that `advance` calls once per step much better: its flags are loop
    invariants here)."""
    t_prev = 0.0  # no element above the surface node
    for i in range(n):
        ui = u[i]
        tension = k[i] * (u[i + 1] - ui)
        force = tension - t_prev + load[i]
        vt = v[i] + dt_over_m[i] * force
        if update_contact:
            # Contact from the instantaneous tension (mean of the two elements at the node).
            tn = 0.5 * (tension + t_prev) if i > 0 else tension
            wc2 = contact_a[i] * tn * tn + contact_b[i] * tn + contact_c[i]
            jm = fric_coef[i] * math.sqrt(wc2 if wc2 > 0.0 else 0.0)
            if v[i] == 0.0 and stick[i] > 0.0:
                jm *= stick_static[i] / stick[i]  # at rest: μ_s
        elif v[i] == 0.0:
            jm = stick_static[i]  # at rest (exactly: it stuck last step, or starts still): μ_s
        else:
            jm = stick[i]
        t_prev = tension
        # Stick test: if friction can stop the node within this step, it sticks (v = 0);
        # otherwise the friction impulse is taken off against the motion.
        a = abs(vt) - jm
        vf = math.copysign(a, vt) if a > 0.0 else 0.0
        vn = vf * damp[i]
        if diagnostics:
            acc_fric[i] += vt - vf
            if vn != 0.0:
                acc_slide[i] += 1.0
        v[i] = vn
        u[i] = ui + dt * vn
    return t_prev


@jit
def advance(u, v, k, dt_over_m, stick, stick_static, damp, load, mass, tool_node, tool_pair_node, tool_amp,
            tool_omega, tool_phase, bit_fric, bit_fric_static, bit_damp_c, wob_th, inv_c_rop, fixed_bit, contact_a,
            contact_b, contact_c, fric_coef, update_contact, dt, n_samples, steps_per_sample, state, out_wob,
            out_vbit, out_vtop, out_start, diagnostics, acc_fric, acc_slide):
    """Advance `n_samples * steps_per_sample` steps in place; write per-sample means from out_start.

    Arrays (N+1 nodes unless stated): u, v (m, m/s); k (N elements, N/m); dt_over_m (s/kg); stick (m/s,
    friction impulse / mass, μ_k); stick_static (m/s, the same with μ_s, used for a node at rest);
    damp (m/(m + cℓΔt)); load (N, gravity along hole, hookload on node 0);
    mass (kg). Tools, K of them (arrays of K; K = 0: none): tool j's force tool_amp[j]·sin(tool_omega[j]·t +
    tool_phase[j]) (N; rad/s, rad) on node tool_node[j], minus the same on tool_pair_node[j] (pump-open
    model); a node −1 is none. With φ = 0 the argument is exactly ω t (t + 0.0 rounds to t; an FMA of ω·t + 0
    too), so one tool steps bit for bit as the one-tool kernel did. contact_* / fric_coef: per-node coefficients of
    w_c² = a T² + b T + c and the capacity per unit contact force × Δt/m, used only when update_contact is
    true. `load` is modified during each step (the pulser force is added) and restored exactly.
    Outputs: mean WOB (N), mean bit and surface velocity (m/s) per sample.
    Diagnostics (only when `diagnostics` is true; else acc_fric / acc_slide may be empty arrays): per node,
    acc_fric += the friction impulse / mass taken this step (m/s, + up the hole: resisting downward motion;
    × mass / Δt / steps = the mean wall-friction force, N) and acc_slide += 1 for every step the node moves.
    """
    n = u.shape[0] - 1
    n_tools = tool_node.shape[0]
    saved_osc = np.zeros(n_tools)
    saved_pair = np.zeros(n_tools)
    t = state[STATE_TIME]
    on_bottom = state[STATE_ON_BOTTOM]
    hole_bottom = state[STATE_HOLE_BOTTOM]
    for js in range(n_samples):
        acc_wob = 0.0
        acc_vbit = 0.0
        acc_vtop = 0.0
        for _ in range(steps_per_sample):
            # Each pulser force rides on its node's load for this step (restored exactly after the sweep, in
            # reverse order, so tools sharing a node restore it too), which keeps the per-node loop free of
            # branches on the node index.
            for jt in range(n_tools):
                f_osc = tool_amp[jt] * math.sin(tool_omega[jt] * t + tool_phase[jt])
                on = tool_node[jt]
                op = tool_pair_node[jt]
                if on >= 0:
                    saved_osc[jt] = load[on]
                    load[on] = saved_osc[jt] + f_osc
                if op >= 0:
                    saved_pair[jt] = load[op]
                    load[op] = saved_pair[jt] - f_osc
            t_prev = sweep_nodes(u, v, k, dt_over_m, stick, stick_static, damp, load, contact_a, contact_b,
                                 contact_c, fric_coef, update_contact, dt, n, diagnostics, acc_fric, acc_slide)
            f_bit = load[n]
            for jt in range(n_tools - 1, -1, -1):
                if tool_pair_node[jt] >= 0:
                    load[tool_pair_node[jt]] = saved_pair[jt]
                if tool_node[jt] >= 0:
                    load[tool_node[jt]] = saved_osc[jt]
            # Bit node: spring above, gravity, then friction and rock law solved together.
            vt = v[n] + dt_over_m[n] * (f_bit - t_prev)
            jb = bit_fric_static if v[n] == 0.0 else bit_fric  # at rest: μ_s
            vb, wob, on_bottom = bit_update(vt, mass[n], dt, jb, bit_damp_c, wob_th, inv_c_rop, on_bottom,
                                            fixed_bit)
            if diagnostics:
                # The bit's friction: what is left of the momentum change after the rock and the mud drag.
                acc_fric[n] += vt - vb - dt_over_m[n] * (wob + bit_damp_c * vb)
                if vb != 0.0:
                    acc_slide[n] += 1.0
            ub = u[n] + dt * vb
            if on_bottom < 0.5 and ub >= hole_bottom and not fixed_bit:
                # The bit comes back to the hole bottom: a plastic impact, drilling resumes next step. The
                # rock takes the bit's momentum within this step, so the impulse counts in the mean WOB.
                wob += mass[n] * vb / dt
                ub = hole_bottom
                vb = 0.0
                on_bottom = 1.0
            if on_bottom > 0.5 and ub > hole_bottom:
                hole_bottom = ub
            u[n] = ub
            v[n] = vb
            acc_wob += wob
            acc_vbit += vb
            acc_vtop += v[0]
            t += dt
        out_wob[out_start + js] = acc_wob / steps_per_sample
        out_vbit[out_start + js] = acc_vbit / steps_per_sample
        out_vtop[out_start + js] = acc_vtop / steps_per_sample
    state[STATE_TIME] = t
    state[STATE_ON_BOTTOM] = on_bottom
    state[STATE_HOLE_BOTTOM] = hole_bottom


def step_reference(u, v, state, m):
    """One time step in plain NumPy (the readable twin of `advance`); returns (u, v, state, wob).

    `m` is a `engine.transient.model.Model`. Used by the tests to check the compiled kernel.
    """
    u, v, state = u.copy(), v.copy(), state.copy()
    t = state[STATE_TIME]
    n = len(u) - 1
    tension = m.k * (u[1:] - u[:-1])
    force = m.load.copy()
    force[:-1] += tension
    force[1:] -= tension
    for node, pair, amp, omega, phase in zip(m.tool_nodes, m.tool_pair_nodes, m.tool_amps, m.tool_omegas,
                                             m.tool_phases):
        f_osc = amp * np.sin(omega * t + phase)
        if node >= 0:
            force[node] += f_osc  # (on the bit node too, when the tool sits at the bit)
        if pair >= 0:
            force[pair] -= f_osc
    vt = v + m.dt_over_m * force
    if m.update_contact:
        t_node = 0.5 * (np.concatenate([[tension[0]], tension]) + np.concatenate([tension, [0.0]]))
        jm = m.fric_coef * np.sqrt(np.maximum(m.contact_a * t_node**2 + m.contact_b * t_node + m.contact_c, 0.0))
        jm = np.where((v == 0.0) & (m.stick > 0.0), jm * (m.stick_static / np.where(m.stick > 0.0, m.stick, 1.0)), jm)
    else:
        jm = np.where(v == 0.0, m.stick_static, m.stick)  # a node at rest is held by μ_s, a moving one by μ_k
    vn = np.where(np.abs(vt) <= jm, 0.0, np.sign(vt) * (np.abs(vt) - jm) * m.damp)
    bit = getattr(bit_update, "py_func", bit_update)  # the plain function, also under NUMBA_DISABLE_JIT=1
    bit_fric = m.bit_fric_static if v[n] == 0.0 else m.bit_fric
    vb, wob, on_bottom = bit(vt[n], m.mass[n], m.dt, bit_fric, m.bit_damp_c, m.wob_th,
                                            m.inv_c_rop, state[STATE_ON_BOTTOM], m.fixed_bit)
    vn[n] = vb
    u_new = u + m.dt * vn
    hole_bottom = state[STATE_HOLE_BOTTOM]
    if on_bottom < 0.5 and u_new[n] >= hole_bottom and not m.fixed_bit:
        wob += m.mass[n] * vn[n] / m.dt
        u_new[n], vn[n], on_bottom = hole_bottom, 0.0, 1.0
    if on_bottom > 0.5 and u_new[n] > hole_bottom:
        hole_bottom = u_new[n]
    state[STATE_TIME] = t + m.dt
    state[STATE_ON_BOTTOM] = on_bottom
    state[STATE_HOLE_BOTTOM] = hole_bottom
    return u_new, vn, state, wob


# Tiles of the batched kernel: TILE_ROWS node rows advanced TILE_STEPS steps at a time (TILE_STEPS ≤
# TILE_ROWS). 17 runs × (32 + 16) rows × 9 arrays × 8 B ≈ 60 kB: a tile's data stays in the L1/L2 caches for
# its 16 steps instead of streaming the whole (rows × runs) state from L2/L3 every step — the kernel was
# bound by that traffic (~100 B per node-step), not by arithmetic. On the study case: 2 m mesh 2.1 → 1.2–1.5
# ns per node-step, default mesh 1.5 → 1.25 (benchmarks/bench_kernel.py).
TILE_ROWS = 32
TILE_STEPS = 16


@jit
def advance_batch(u, v, k, dt_over_m, stick, stick_static, damp, load, top, mass_bit, tool_node, tool_pair_node,
                  tool_amp, tool_omega, tool_phase, bit_fric, bit_fric_static, bit_damp_c, wob_th, inv_c_rop,
                  fixed_bit, dt, n_samples, steps_per_sample, state, out_wob, out_vbit, out_vtop, out_start):
    """`advance` for B runs in lockstep: the same step rule, run index innermost (structure of arrays).

    Arrays are (N+1, B) per node and run (k: (N, B)), C-contiguous, so the inner loop over runs is contiguous
    and vectorises. Runs with fewer nodes are padded *above the surface*: run b's surface node is row top[b],
    the bit is row N for every run. Padding rows are inert (k = 0, load = 0, dt_over_m = 0, stick = 0): they
    stay at rest and pass zero tension to the real surface node, exactly the single kernel's t_prev = 0.
    stick_static: friction impulse / mass for a node at rest (μ_s ≥ μ_k, so stick_static ≥ stick), used when
    its velocity is exactly 0.0; otherwise `stick` (μ_k) — the rule of the single-run kernel (pass stick for
    both where μ_s = μ_k).
    Per-run scalars are arrays of length B: top, mass_bit (the bit node's mass), bit_fric, bit_fric_static (the
    bit at rest: μ_s), bit_damp_c, wob_th, inv_c_rop, fixed_bit (bool). Tools, K per run (B, K): tool_node,
    tool_pair_node (row indices, −1 = none: an empty slot or no pump-open pair), tool_amp (N), tool_omega
    (rad/s), tool_phase (rad): tool j of run b adds amp·sin(ω t + φ) on its node, minus that on its pair node
    (as `advance`).
    All runs share dt and steps_per_sample. state is (B, 4) (the single kernel's state per run); outputs are
    (B, S), written at columns out_start ... out_start + n_samples − 1. The contact-update option is not
    supported here (its runs take `advance`).

    **Tiling in time (parallelogram tiles).** A step of row i needs rows i − 1, i, i + 1 of the step before
    (an explicit 3-point stencil; the single kernel's sweep computes each element tension before either end
    moves). So blocks of TILE_STEPS steps are made tile by tile from the surface down: tile c advances rows
    [cR − s, (c + 1)R − s) at local step s (R = TILE_ROWS; the last tile always reaches the bit). Row
    (c + 1)R − s, just below, was advanced to step s by this tile at step s − 1 and not yet further; the
    tension of the element just above, computed by the tile above at step s, is handed down in `boundary`.
    Each row sees exactly the values the whole-string sweep would give it, in the same arithmetic order: the
    result is bit for bit that of the step-by-step sweep (tests/engine/transient/test_runner.py).
    """
    n = u.shape[0] - 1
    nb = u.shape[1]
    rows_t = TILE_ROWS
    steps_t = min(TILE_STEPS, TILE_ROWS)
    total = n_samples * steps_per_sample
    t = state[0, STATE_TIME]  # lockstep: every run has the same time
    on_bottom = np.empty(nb)
    hole_bottom = np.empty(nb)
    for b in range(nb):
        on_bottom[b] = state[b, STATE_ON_BOTTOM]
        hole_bottom[b] = state[b, STATE_HOLE_BOTTOM]
    n_tools = tool_node.shape[1]
    boundary = np.zeros((steps_t, nb))  # tension of the element above each tile's first row, per local step
    f_osc = np.empty((steps_t, nb, n_tools))  # pulser force per local step, run and tool
    vtop_rec = np.zeros((steps_t, nb))  # surface velocity per local step (read when the bit's tile is done)
    tens = np.empty((2 * rows_t + 2) * nb)  # tensions of one tile-step, from the element above its first row
    saved_osc = np.zeros((nb, n_tools))
    saved_pair = np.zeros((nb, n_tools))
    acc_wob = np.zeros(nb)
    acc_vbit = np.zeros(nb)
    acc_vtop = np.zeros(nb)
    uf = u.reshape(-1)
    vf = v.reshape(-1)
    kf = k.reshape(-1)
    lf = load.reshape(-1)
    mf = dt_over_m.reshape(-1)
    sf = stick.reshape(-1)
    ssf = stick_static.reshape(-1)
    df = damp.reshape(-1)
    n_tiles = max(1, (n + rows_t - 1) // rows_t)
    done = 0
    in_sample = 0
    js = 0
    while done < total:
        tb = min(steps_t, total - done)
        ts = t  # the step times, accumulated as the single kernel does (t += dt)
        for s in range(tb):
            for b in range(nb):
                for jt in range(n_tools):
                    f_osc[s, b, jt] = tool_amp[b, jt] * math.sin(tool_omega[b, jt] * ts + tool_phase[b, jt])
            ts += dt
        for c in range(n_tiles):
            last = c == n_tiles - 1
            for s in range(tb):
                lo = max(c * rows_t - s, 0)
                hi = n if last else (c + 1) * rows_t - s  # rows [lo, hi) of the sweep; the bit (row n) apart
                # The pulser force rides on its node's load while that row is in this tile-step, restored
                # exactly after it, in reverse order (as `advance`); the bit's tile holds row n too.
                for b in range(nb):
                    for jt in range(n_tools):
                        on = tool_node[b, jt]
                        if on >= lo and (on < hi or (last and on == n)):
                            saved_osc[b, jt] = load[on, b]
                            load[on, b] = saved_osc[b, jt] + f_osc[s, b, jt]
                        op = tool_pair_node[b, jt]
                        if op >= lo and (op < hi or (last and op == n)):
                            saved_pair[b, jt] = load[op, b]
                            load[op, b] = saved_pair[b, jt] - f_osc[s, b, jt]
                for b in range(nb):
                    tens[b] = boundary[s, b] if lo > 0 else 0.0  # no element above the top row
                # Two flat passes over (row, run), contiguous and free of loop-carried dependences, so they
                # vectorise: element tensions from the old displacements, then the node updates in the single
                # kernel's arithmetic order. Every array is indexed by the bare loop index through views: an
                # offset index (tens[nb + jj]) may be negative to Numba, whose wraparound test then turns each
                # load into a gather (2-3x slower).
                base = lo * nb
                m = (hi - lo) * nb
                u_t = uf[base:base + m]
                u_below = uf[base + nb:base + nb + m]
                k_t = kf[base:base + m]
                t_own = tens[nb:nb + m]  # tension of the element below each node
                t_above = tens[:m]  # ... and of the element above it
                for jj in range(m):
                    t_own[jj] = k_t[jj] * (u_below[jj] - u_t[jj])
                v_t = vf[base:base + m]
                l_t = lf[base:base + m]
                m_t = mf[base:base + m]
                s_t = sf[base:base + m]
                ss_t = ssf[base:base + m]
                d_t = df[base:base + m]
                for jj in range(m):
                    force = t_own[jj] - t_above[jj] + l_t[jj]
                    vi = v_t[jj]
                    vt = vi + m_t[jj] * force
                    # A node at rest (exactly 0.0) is held by μ_s, a moving one by μ_k; both loads first, so
                    # the choice is a select (a blend when vectorised), not a branch on an unpredictable
                    # stick/slip pattern.
                    kinetic = s_t[jj]
                    static = ss_t[jj]
                    jm = static if vi == 0.0 else kinetic
                    # Stick test (see `advance`): friction that can stop the node within the step holds it
                    # (a ≤ 0 gives v = ±0.0, the value of the single kernel's 0.0).
                    a = max(abs(vt) - jm, 0.0)
                    vn = math.copysign(a, vt) * d_t[jj]
                    v_t[jj] = vn
                    u_t[jj] = u_t[jj] + dt * vn
                for b in range(nb):
                    boundary[s, b] = tens[m + b]  # the last row's tension: "above" for the next tile
                    tp = top[b]
                    if lo <= tp < hi:
                        vtop_rec[s, b] = vf[tp * nb + b]
                if last:
                    for b in range(nb):
                        f_bit = load[n, b]
                        vt = v[n, b] + dt_over_m[n, b] * (f_bit - tens[m + b])
                        jb = bit_fric_static[b] if v[n, b] == 0.0 else bit_fric[b]  # at rest: μ_s (as `advance`)
                        vb, wob, ob = bit_update(vt, mass_bit[b], dt, jb, bit_damp_c[b], wob_th[b],
                                                 inv_c_rop[b], on_bottom[b], fixed_bit[b])
                        ub = u[n, b] + dt * vb
                        if ob < 0.5 and ub >= hole_bottom[b] and not fixed_bit[b]:
                            # Back on the hole bottom: a plastic impact (see `advance`).
                            wob += mass_bit[b] * vb / dt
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
                        acc_vtop[b] += vtop_rec[s, b]  # (top[b] < N: a run has two nodes at least)
                for b in range(nb):
                    for jt in range(n_tools - 1, -1, -1):
                        op = tool_pair_node[b, jt]
                        if op >= lo and (op < hi or (last and op == n)):
                            load[op, b] = saved_pair[b, jt]
                        on = tool_node[b, jt]
                        if on >= lo and (on < hi or (last and on == n)):
                            load[on, b] = saved_osc[b, jt]
                if last:
                    in_sample += 1
                    if in_sample == steps_per_sample:
                        for b in range(nb):
                            out_wob[b, out_start + js] = acc_wob[b] / steps_per_sample
                            out_vbit[b, out_start + js] = acc_vbit[b] / steps_per_sample
                            out_vtop[b, out_start + js] = acc_vtop[b] / steps_per_sample
                            acc_wob[b] = 0.0
                            acc_vbit[b] = 0.0
                            acc_vtop[b] = 0.0
                        in_sample = 0
                        js += 1
        for s in range(tb):
            t += dt
        done += tb
    for b in range(nb):
        state[b, STATE_TIME] = t
        state[b, STATE_ON_BOTTOM] = on_bottom[b]
        state[b, STATE_HOLE_BOTTOM] = hole_bottom[b]
