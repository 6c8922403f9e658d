"""Where a sweep's time goes, measured in one process (benchmarks, not timed tests; docs/benchmarks.md).

    python benchmarks/bench_sweep.py [--workers N] [--map] [--uncertainty] [--converged]

Prints, each figure with the load average (`os.getloadavg`, the first number of `uptime`) when it was taken:

1. the kernels: CPU ns per node-step per run of the single-run, the batched (B = 17: the study sweep's 16
   placements + its baseline) and the shared-mesh kernel (B = 16 and 32 on the sweep's union mesh), and a
   triad measured in the same process; the ratio (triads per node-step) is what holds between machines;
2. the CLI placement sweep 75–450/25 m (26 kN, 18 Hz) with default numerics against the same sweep at 2 m /
   60 s fixed, CPU and wall time in the same process (target ratio ≤ 0.10), the simulated seconds of
   each sweep and its runs, and the largest DETF difference; the same default sweep without warm starts and
   the shared mesh (the settle rule alone: issue 17, first part), and with the tool runs on the
   error-controlled rule as well (the rule before the settle rule, `runner.settle_block` patched to 0: the
   design before issue 17);
3. --map: `detf map` 16 placements × 4 frequencies (10–25 Hz) on the study case, wall time (target ≤ 10 s);
4. --uncertainty: the README's `detf uncertainty` (64 samples × 16 placements + the nominal curve ≈ 1100
   runs), wall time now and before issue 17 (old rule, no warm start, no shared mesh; target ratio ≤ 0.4);
5. --converged: every DETF of the study sweep and of the synthetic short lateral (tests/conftest.py) against
   the converged answer (1 m elements, 120 s fixed): within 1 % or 0.3 kN (what
   tests/engine/study/test_accuracy.py asserts).

A warm-up run loads the compiled kernels first, so compilation is in no figure. Wall times on a shared
machine are noisy: prefer the CPU ratios measured in the same process.
"""
import argparse
import contextlib
import os
import sys
import time
from pathlib import Path

import numpy as np

from engine import study
from engine.case import load_case, parse_case
from engine.study.designmap import design_map
from engine.study.uq import uncertainty
from engine.transient import runner, shared

from _machine import describe
from bench_kernel import kernel_figures

ROOT = Path(__file__).resolve().parent.parent
CASE = ROOT / "data" / "cases" / "study.json"
PLACEMENTS = list(np.arange(75.0, 451.0, 25.0))
PLACE = "oscillator.distance_from_bit"
CONVERGED = {"numerics.element_length": 1.0, "numerics.duration": 120.0, "numerics.transient": 10.0}


def load() -> str:
    return f"load {os.getloadavg()[0]:.2f}"


def timed(fn):
    """(wall s, process CPU s of all threads, result) of one call."""
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - t0, time.process_time() - c0, out


@contextlib.contextmanager
def old_rule():
    """Tool runs on the error-controlled (MSER) rule, as before the settle rule: settle blocks of 0 samples."""
    real = runner.settle_block
    runner.settle_block = lambda *args: 0
    try:
        yield
    finally:
        runner.settle_block = real


@contextlib.contextmanager
def no_warm_no_shared():
    """No warm starts and no shared mesh (the settle rule alone: issue 17, first part): no batch has enough runs
    for either (the batches then are as before: BATCHES_PER_WORKER a worker)."""
    sweeps_module = sys.modules["engine.study.sweeps"]
    saved = (runner.WARM_MIN_RUNS, sweeps_module.SHARED_MIN_RUNS, shared.SHARED_MIN_RUNS,
             sweeps_module.WARM_BATCH_RUNS)
    runner.WARM_MIN_RUNS = sweeps_module.SHARED_MIN_RUNS = shared.SHARED_MIN_RUNS = 10 ** 9
    sweeps_module.WARM_BATCH_RUNS = 10 ** 9
    try:
        yield
    finally:
        (runner.WARM_MIN_RUNS, sweeps_module.SHARED_MIN_RUNS, shared.SHARED_MIN_RUNS,
         sweeps_module.WARM_BATCH_RUNS) = saved


@contextlib.contextmanager
def before_issue_17():
    """The design before issue 17: the old rule, no warm starts, no shared mesh (the lazy buckling of the
    model builds stays: it is in every figure)."""
    with old_rule(), no_warm_no_shared():
        yield


def sweep_figures(case, workers):
    """Figure 2: default numerics vs 2 m / 60 s fixed, and default numerics with the old rule."""
    placement = case.with_values({"oscillator.force_amplitude": 26e3, "oscillator.frequency": 18.0})
    fixed = placement.with_values({"numerics.element_length": 2.0, "numerics.duration": 60.0})

    def run(c):
        return study.sweep(c, PLACE, PLACEMENTS, workers=workers)

    w_new, c_new, new = timed(lambda: run(placement))
    at_new = load()
    w_fix, c_fix, ref = timed(lambda: run(fixed))
    at_fix = load()
    with no_warm_no_shared():
        w_last, c_last, last = timed(lambda: run(placement))
    at_last = load()
    with before_issue_17():
        w_old, c_old, old = timed(lambda: run(placement))
    at_old = load()
    t = new.table
    diff = np.abs(t["detf_N"].to_numpy() - ref.table["detf_N"].to_numpy())
    print(f"2. placement sweep 75–450/25 m, 26 kN, 18 Hz, {workers} worker(s):")
    print(f"   default numerics ({new.element_length:.2f} m; settle rule, warm starts, shared mesh where batches "
          f"are big enough): {w_new:.2f} s wall, {c_new:.2f} s CPU "
          f"({at_new}); {new.simulated_time:.1f} s simulated in {new.runs} runs (tool runs "
          f"{t['duration_tool_s'].min():.1f}–{t['duration_tool_s'].max():.1f} s, baseline "
          f"{t['duration_baseline_s'].iloc[0]:.1f} s)")
    print(f"   2 m / 60 s fixed: {w_fix:.2f} s wall, {c_fix:.2f} s CPU ({at_fix}); {ref.simulated_time:.1f} s "
          f"simulated in {ref.runs} runs")
    print(f"   ratio default / fixed: {c_new / c_fix:.3f} CPU, {w_new / w_fix:.3f} wall (target <= 0.10); "
          f"largest DETF difference {diff.max() / 1e3:.3f} kN (at {PLACEMENTS[int(np.argmax(diff))]:g} m)")
    print(f"   default numerics without warm starts and shared mesh (the settle rule alone): {w_last:.2f} s wall, "
          f"{c_last:.2f} s CPU ({at_last}); {last.simulated_time:.1f} s simulated; ratio to fixed "
          f"{c_last / c_fix:.3f} CPU, {w_last / w_fix:.3f} wall; largest DETF difference to the default "
          f"{np.max(np.abs(t['detf_N'].to_numpy() - last.table['detf_N'].to_numpy())) / 1e3:.3f} kN")
    print(f"   before issue 17 (old MSER rule for tool runs too): {w_old:.2f} s wall, {c_old:.2f} s CPU "
          f"({at_old}); {old.simulated_time:.1f} s simulated: now takes {c_new / c_old:.2f} of its CPU time; "
          f"CPU ratio to fixed {c_old / c_fix:.3f}")
    print(f"   DETF ± parts at 300 m: tool {t['detf_err_tool_N'].iloc[9]:.0f} N, baseline (common to the sweep) "
          f"{t['detf_err_baseline_N'].iloc[9]:.0f} N")


def map_figure(case, workers):
    from engine.parallel.executors import LocalThreads

    w, c, m = timed(lambda: design_map(case, PLACE, PLACEMENTS, "oscillator.frequency", [10.0, 15.0, 20.0, 25.0],
                                       executor=LocalThreads(workers)))
    print(f"3. detf map 16 placements × 4 frequencies (10–25 Hz): {w:.2f} s wall, {c:.2f} s CPU ({load()}) "
          f"(target <= 10 s wall)")


def uncertainty_figure(case, workers):
    from engine.parallel.executors import LocalThreads

    vary = {"hole.friction_open": (0.25, 0.40), "oscillator.linear_mass": (100.0, 200.0),
            "drilling.rop_ref": (3 / 3600, 12 / 3600)}

    samples = 64

    def run():
        return uncertainty(case, vary, samples, PLACE, PLACEMENTS, seed=1, executor=LocalThreads(workers))

    w_new, c_new, new = timed(run)
    at_new = load()
    with before_issue_17():
        w_old, c_old, old = timed(run)
    print(f"4. detf uncertainty, {samples} samples × 16 placements + nominal ({(samples + 1) * 16} tool runs + "
          f"{samples + 1} baselines): "
          f"now {w_new:.1f} s wall, {c_new:.1f} s CPU ({at_new}); before issue 17 {w_old:.1f} s wall, "
          f"{c_old:.1f} s CPU ({load()}): ratio {c_new / c_old:.2f} CPU, {w_new / w_old:.2f} wall (target <= 0.4); "
          f"largest P50 difference {np.max(np.abs(new.p50 - old.p50)) / 1e3:.2f} kN")


def converged_figure(case, workers):
    sys.path.insert(0, str(ROOT / "tests"))
    from conftest import short_lateral_document

    study_sweep = case.with_values({"oscillator.force_amplitude": 26e3, "oscillator.frequency": 18.0})
    for name, c, values in (("study sweep", study_sweep, PLACEMENTS),
                            ("short lateral", parse_case(short_lateral_document()), [75.0, 150.0, 225.0, 300.0])):
        fast = study.sweep(c, PLACE, values, workers=workers).table["detf_N"].to_numpy()
        ref = study.sweep(c.with_values(CONVERGED), PLACE, values, workers=workers).table["detf_N"].to_numpy()
        limit = np.maximum(0.01 * np.abs(ref), 300.0)
        worst = int(np.argmax(np.abs(fast - ref) / limit))
        print(f"5. {name}: every DETF within 1 % or 0.3 kN of converged: {bool(np.all(np.abs(fast - ref) <= limit))}; "
              f"worst {values[worst]:g} m, {(fast - ref)[worst] / 1e3:+.3f} kN = "
              f"{abs(fast - ref)[worst] / limit[worst]:.2f} of the limit ({load()})")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=None, help="default: the machine's cores")
    ap.add_argument("--map", action="store_true")
    ap.add_argument("--uncertainty", action="store_true")
    ap.add_argument("--converged", action="store_true")
    ap.add_argument("--only-extra", action="store_true", help="skip figures 1 and 2")
    a = ap.parse_args()
    workers = a.workers or os.cpu_count()
    case = load_case(CASE)
    t0 = time.perf_counter()
    study.detf(case.with_values({"numerics.duration": 0.2, "numerics.transient": 0.1}))
    print(f"machine: {describe()}; {workers} worker(s); warm-up {time.perf_counter() - t0:.1f} s ({load()})")
    k = None if a.only_extra else kernel_figures(case)
    if k is not None:
        print(f"1. kernels, study case default mesh ({k['nodes']} nodes, {k['element_length']:.2f} m), CPU of "
              f"one thread ({load()}): triad {k['triad_ns']:.3f} ns per element; single-run kernel "
              f"{k['single_ns']:.3f} ns per node-step per run = {k['single_ns'] / k['triad_ns']:.1f} triads; "
              f"batched kernel (B = {k['runs']}) {k['batched_ns']:.3f} ns = {k['batched_ns'] / k['triad_ns']:.1f} "
              f"triads; shared-mesh kernel ({k['shared_nodes']} nodes) "
              + "; ".join(f"B = {b} {ns:.3f} ns = {ns / k['triad_ns']:.1f} triads" for b, ns in k["shared_ns"].items()))
        sweep_figures(case, workers)
    if a.map:
        map_figure(case, workers)
    if a.uncertainty:
        uncertainty_figure(case, workers)
    if a.converged:
        converged_figure(case, workers)


if __name__ == "__main__":
    main()
