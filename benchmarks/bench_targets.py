"""The three speed targets (a dashboard Run; the default sweep against the fixed fine one; the runner against
the kept reference sweep path), measured in one process (benchmarks, not timed tests).

    python benchmarks/bench_targets.py [--workers N]

1. One dashboard Run of the study case: DETF at the placement (with the friction diagnostics, as the dashboard
   makes it) + placement sweep 75–450 m every 25 m + frequency sweep 10–25 Hz (6 values), default numerics,
   all cores, baselines shared as the dashboard does.
   Target ≤ 2 s on 2 cores. (Accuracy against the converged answer: tests/engine/study/test_accuracy.py, slow.)
2. CLI placement sweep 75–450/25 (26 kN, 18 Hz), default numerics vs element 2 m / 60 s fixed (the old
   default), both with the new runner. Target ratio ≤ 0.1.
3. Fixed numerics (element 2 m, 60 s, 16 placements + baseline): the new runner vs a kept copy of the old
   path (benchmarks/reference_sweep.py: one run per thread in the single-run kernel, 2 threads). Target
   ratio ≤ 0.25.
A warm-up run first, so compilation (or the cache load) is not in the figures. On a loaded machine the
figures are noisy: each is the best of --repeat.
"""
import argparse
import os
import time
from pathlib import Path

import numpy as np

from engine import study
from engine.case import load_case

from _machine import describe
from reference_sweep import reference_sweep

CASE = Path(__file__).resolve().parent.parent / "data" / "cases" / "study.json"
PLACEMENTS = list(np.arange(75.0, 451.0, 25.0))


CPU = {}


def best(fn, repeat):
    """Best wall time of `repeat` calls (s) and the result; CPU[fn] holds the process CPU time of that call
    (all threads), which a loaded machine disturbs less than wall time: on an idle machine with W workers
    wall ≈ CPU / W."""
    times = []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        times.append(time.perf_counter() - t0)
        if times[-1] == min(times):
            CPU[fn] = time.process_time() - c0
    return min(times), out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=None, help="default: the machine's cores")
    ap.add_argument("--repeat", type=int, default=2)
    a = ap.parse_args()
    workers = a.workers or os.cpu_count()
    case = load_case(CASE)
    tiny = case.with_values({"numerics.duration": 0.2, "numerics.transient": 0.1})
    study.detf(tiny)  # warm-up: the batched kernel,
    reference_sweep(tiny, "oscillator.distance_from_bit", [200.0])  # ... and the old path's single-run kernel
    print(f"machine: {describe()}; {workers} worker(s)")

    def dashboard_run():
        baselines = {}
        d = study.detf(case, diagnostics=True)  # the dashboard's DETF records the friction diagnostics
        baselines[study.baseline_key(case)] = d.baseline
        # Both sweeps through one pool of workers, as the dashboard runs them (study.sweeps).
        p, f = study.sweeps(case, [("oscillator.distance_from_bit", PLACEMENTS, None),
                                   ("oscillator.frequency", list(np.linspace(10.0, 25.0, 6)), None)],
                            baselines=baselines, workers=workers)
        return d, p, f
    wall, (d, p, f) = best(dashboard_run, a.repeat)
    sim = d.simulated_time + p.simulated_time + f.simulated_time
    print(f"1. dashboard Run (DETF + 16 placements + 6 frequencies, default numerics): {wall:.2f} s wall, "
          f"{CPU[dashboard_run]:.2f} s CPU (target <= 2 s wall); {sim:.0f} s simulated in all; DETF {d.value / 1e3:.2f} +- {d.error / 1e3:.2f} "
          f"(sampling) +- {d.numerical_error / 1e3:.2f} (numerical) kN")

    placement = case.with_values({"oscillator.force_amplitude": 26e3, "oscillator.frequency": 18.0})
    old_numerics = placement.with_values({"numerics.element_length": 2.0, "numerics.duration": 60.0})
    f_new = lambda: study.sweep(placement, "oscillator.distance_from_bit", PLACEMENTS, workers=workers)  # noqa: E731
    f_old = lambda: study.sweep(old_numerics, "oscillator.distance_from_bit", PLACEMENTS, workers=workers)  # noqa: E731
    t_new, new = best(f_new, a.repeat)
    t_old, old = best(f_old, 1)
    diff = np.max(np.abs(new.table["detf_N"].to_numpy() - old.table["detf_N"].to_numpy())) / 1e3
    print(f"2. placement sweep, default numerics {t_new:.2f} s wall / {CPU[f_new]:.2f} s CPU vs 2 m / 60 s fixed "
          f"{t_old:.2f} s / {CPU[f_old]:.2f} s: ratio {t_new / t_old:.3f} wall, {CPU[f_new] / CPU[f_old]:.3f} CPU "
          f"(target <= 0.1); {new.simulated_time:.0f} vs {old.simulated_time:.0f} s simulated; largest DETF "
          f"difference {diff:.2f} kN")

    f_today = lambda: reference_sweep(old_numerics, "oscillator.distance_from_bit", PLACEMENTS)  # noqa: E731
    t_today, today = best(f_today, 1)
    same = np.max(np.abs(old.table["detf_N"].to_numpy() - np.array(today)))
    print(f"3. fixed numerics (2 m, 60 s, 16 + 1 runs): new runner {t_old:.2f} s wall / {CPU[f_old]:.2f} s CPU vs "
          f"today's path {t_today:.2f} s / {CPU[f_today]:.2f} s: ratio {t_old / t_today:.3f} wall, "
          f"{CPU[f_old] / CPU[f_today]:.3f} CPU (target <= 0.25); DETFs agree to {same:.2g} N")


if __name__ == "__main__":
    main()
