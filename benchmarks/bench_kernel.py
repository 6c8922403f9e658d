"""Kernel speed: nanoseconds per node-step on the study case, one core: the single-run kernel
`dynamics.advance`, the batched kernel `dynamics.advance_batch` (16 placements 75–450 m + the baseline) and
the shared-mesh kernel `shared.advance_shared` (the 16 placements on the union of their tool nodes, B = 16,
and the same runs twice over, B = 32, as a design map's batch has them).

    python benchmarks/bench_kernel.py [--element-length 4] [--seconds 3]

Compilation is excluded (a warm-up call first). Times are the thread's CPU time (time.thread_time), so other
processes on a shared machine disturb them less than wall time would. Targets: single ≤ 1 ns, batched ≤ 0.3 ns.

For scale it also prints what this machine takes for the simplest vectorised loop, a triad a = b + s·c
(2 loads, 1 store, 1 FMA per element, in L1). A batched node-step is ≈ 12 loads, 3 stores and ≈ 15 flops
(tensions pass + update pass, `dynamics.advance_batch`), i.e. ≈ 5 triads of memory operations.
"""
import argparse
import os
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from engine.case import load_case
from engine.jit import jit
from engine.transient import dynamics, runner, setup
from engine.transient.shared import SharedGroup
from engine.transient.steppers import BatchGroup, Job

from _machine import describe

CASE = Path(__file__).resolve().parent.parent / "data" / "cases" / "study.json"


@jit
def _triad(a, b, c, reps):
    for _ in range(reps):
        for j in range(a.size):
            a[j] = b[j] + 1.0001 * c[j]


def triad_ns(n: int = 1024, elements: float = 2e8) -> float:
    """ns per element of a triad on n doubles (L1-resident), one core, best of 3 (CPU time)."""
    a, b, c = np.zeros(n), np.ones(n), np.ones(n)
    _triad(a, b, c, 1)
    reps = int(elements / n)
    best = np.inf
    for _ in range(3):
        t0 = time.thread_time()
        _triad(a, b, c, reps)
        best = min(best, time.thread_time() - t0)
    return best / (reps * n) * 1e9


def kernel_figures(case, seconds: float = 3.0, repeat: int = 3, diagnostics: bool = False) -> dict:
    """CPU ns per node-step per run of the single-run kernel and of the batched kernel (the 16 placements
    75–450 m of `case` + its baseline, B = 17), best of `repeat`, and a triad's ns per element measured in
    the same process (their ratio is what holds between machines)."""
    m, sps = runner.planned_model(case, True)
    args = m.kernel_args()
    diag = (diagnostics, np.zeros(m.n_nodes), np.zeros(m.n_nodes))  # friction accumulators (off by default)
    n_samples = int(seconds / (m.dt * sps))
    out = [np.empty(n_samples) for _ in range(3)]
    u, v, state = m.u0.copy(), np.zeros_like(m.u0), np.array([0.0, 1.0, m.u0[-1], 0.0])
    dynamics.advance(u, v, *args, 1, sps, state, *out, 0, *diag)  # compile / load from cache
    single = np.inf
    for _ in range(repeat):
        t0 = time.thread_time()
        dynamics.advance(u, v, *args, n_samples, sps, state, *out, 0, *diag)
        single = min(single, time.thread_time() - t0)
    node_steps = n_samples * sps * m.n_nodes

    models = [runner.planned_model(case.with_value("oscillator.distance_from_bit", d), True)[0]
              for d in np.arange(75.0, 451.0, 25.0)] + [runner.planned_model(case, False)[0]]
    models = [replace(x, dt=m.dt) for x in models]
    jobs = [Job(i, None, x, True, None, n_samples + 1, True) for i, x in enumerate(models)]
    g = BatchGroup(jobs, m.dt, sps)
    g.advance(0, 1)
    batched = np.inf
    for _ in range(repeat):
        g.out = [np.empty((len(models), n_samples + 1)) for _ in range(3)]
        t0 = time.thread_time()
        g.advance(0, n_samples)
        batched = min(batched, time.thread_time() - t0)
    real = sum(x.n_nodes for x in models) * n_samples * sps
    placed = [case.with_value("oscillator.distance_from_bit", d) for d in np.arange(75.0, 451.0, 25.0)]
    points = tuple(sorted({x for c in placed for x in setup.tool_points(c)}))
    union = [replace(runner.planned_model(c, True, mesh_points=points)[0], dt=m.dt) for c in placed]
    shared_ns = {}
    for copies in (1, 2):
        runs = union * copies
        sg = SharedGroup([Job(i, None, x, True, None, n_samples + 1, True) for i, x in enumerate(runs)], m.dt, sps)
        sg.advance(0, 1)
        best = np.inf
        for _ in range(repeat):
            sg.out = [np.empty((len(runs), n_samples + 1)) for _ in range(3)]
            t0 = time.thread_time()
            sg.advance(0, n_samples)
            best = min(best, time.thread_time() - t0)
        shared_ns[len(runs)] = best / (len(runs) * union[0].n_nodes * n_samples * sps) * 1e9
    return {"nodes": m.n_nodes, "element_length": m.element_length, "dt": m.dt, "rows": g.u.shape[0],
            "runs": len(models), "single_ns": single / node_steps * 1e9, "batched_ns": batched / real * 1e9,
            "shared_ns": shared_ns, "shared_nodes": union[0].n_nodes, "special_rows": sg.special_rows,
            "triad_ns": triad_ns()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--element-length", type=float, default=None, help="default: the case's default mesh")
    ap.add_argument("--seconds", type=float, default=3.0, help="simulated seconds per repetition")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--diagnostics", action="store_true", help="with the per-node friction accumulators")
    a = ap.parse_args()
    case = load_case(CASE)
    if a.element_length:
        case = case.with_value("numerics.element_length", a.element_length)
    k = kernel_figures(case, a.seconds, a.repeat, a.diagnostics)
    print(f"machine: {describe()}; load average {os.getloadavg()[0]:.2f}")
    print(f"study case, {k['nodes']} nodes ({k['element_length']:g} m elements), dt = {k['dt'] * 1e6:.1f} us, "
          f"{a.seconds:g} s simulated per repetition, best of {a.repeat}, CPU time of one thread")
    print(f"triad (2 loads + 1 store per element, L1), same process: {k['triad_ns']:.3f} ns per element")
    for name, key in (("single-run kernel", "single_ns"), (f"batched kernel, B = {k['runs']} runs "
                                                           f"({k['rows']} rows after padding)", "batched_ns")):
        print(f"{name}: {k[key]:.3f} ns per node-step per run = {k[key] / k['triad_ns']:.1f} triads")
    for b, ns in k["shared_ns"].items():
        print(f"shared-mesh kernel, B = {b} runs ({k['shared_nodes']} nodes, {k['special_rows']} special rows at "
              f"B = 32): {ns:.3f} ns per node-step per run = {ns / k['triad_ns']:.1f} triads")


if __name__ == "__main__":
    main()
