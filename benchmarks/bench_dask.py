"""The same design map on 1, 2 and 4 local dask worker processes: wall time, speed-up, per-run time and the
per-task overhead, to project the cost of thousands of runs on N machines (docs/cluster.md).

    python benchmarks/bench_dask.py [--workers 1,2,4] [--duration 20] [--frequencies 12,15,18,21]

The map is placement 75–450 m every 25 m × the frequencies (one shared baseline), on the study case with
2 m elements and `--duration` s simulated. Each cluster is started and warmed up (kernels loaded on every
worker) before the clock starts. Per-task overhead: 200 empty tasks through the same cluster, as throughput
(client.map + gather) and as latency (one task at a time). On a machine with fewer cores than workers the
speed-up stops at the core count: the figure then measures the overhead of oversubscription, not scale.
"""
import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from engine.case import load_case  # noqa: E402
from engine.study.designmap import design_map  # noqa: E402
from engine.parallel.executors import DaskExecutor, local_cluster  # noqa: E402

from _machine import describe  # noqa: E402

CASE = Path(__file__).resolve().parent.parent / "data" / "cases" / "study.json"


def noop(x):
    return x


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", default="1,2,4")
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds per run")
    ap.add_argument("--frequencies", default="12,15,18,21", help="Hz")
    a = ap.parse_args()
    case = load_case(CASE).with_values({"numerics.element_length": 2.0, "numerics.duration": a.duration,
                                        "numerics.transient": min(10.0, a.duration / 3)})
    xs = list(np.arange(75.0, 451.0, 25.0))
    fs = [float(f) for f in a.frequencies.split(",")]
    n_runs = len(xs) * len(fs) + 1
    print(f"machine: {describe()}; load average now {os.getloadavg()[0]:.1f} (noisy if others run)")
    print(f"map: {len(xs)} placements x {len(fs)} frequencies + 1 baseline = {n_runs} runs of {a.duration:g} s "
          f"simulated, 2 m elements")
    rows, reference = [], None
    for n in (int(w) for w in a.workers.split(",")):
        cluster, client = local_cluster(workers=n)
        try:
            client.wait_for_workers(n, timeout=120)
            ex = DaskExecutor(client, cluster=cluster)
            ex.warm_up(case.document)
            client.submit(noop, 0).result()  # the plugin has run on every worker once a task has
            t0 = time.perf_counter()
            m = design_map(case, "oscillator.distance_from_bit", xs, "oscillator.frequency", fs, executor=ex)
            wall = time.perf_counter() - t0
            if reference is None:
                reference = m.detf
            assert np.array_equal(m.detf, reference), "maps differ between worker counts"
            t0 = time.perf_counter()
            client.gather(client.map(noop, range(200), pure=False))
            throughput = (time.perf_counter() - t0) / 200
            t0 = time.perf_counter()
            for i in range(20):
                client.submit(noop, i, pure=False).result()
            latency = (time.perf_counter() - t0) / 20
        finally:
            client.close()
            cluster.close()
        rows.append((n, wall, throughput, latency))
        print(f"{n} worker process(es): {wall:6.1f} s wall, {wall / n_runs * n:.2f} s per run per worker, "
              f"speed-up {rows[0][1] / wall:.2f}x; per-task overhead {throughput * 1e3:.1f} ms (throughput), "
              f"{latency * 1e3:.1f} ms (round trip)", flush=True)
    t_run = rows[0][1] / n_runs
    overhead = rows[0][2]
    print(f"\nper run (1 worker, includes set-up): {t_run:.2f} s; per-task overhead {overhead * 1e3:.1f} ms")
    print("projection T ≈ runs × t_run / (machines × cores) + tasks × overhead (tasks ≈ runs / batch):")
    for runs in (1000, 10000):
        for machines, cores in ((1, 2), (4, 8), (16, 8)):
            t = runs * t_run / (machines * cores) + (runs / 8) * overhead
            print(f"  {runs:5d} runs on {machines:2d} machine(s) x {cores} cores: {t / 60:6.1f} min")


if __name__ == "__main__":
    main()
