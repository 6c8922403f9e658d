"""The sweep path kept as it was before the batched runner, for the throughput comparison
(benchmarks/bench_targets.py, figure 3): what the batched kernel and the runner are measured against.

One run per thread in the single-run kernel `dynamics.advance`, two threads, the shared baseline first, each
run its fixed length in one kernel call. The kernel is the engine's own (it is the reference); only the way
runs are laid out and stepped is the old one.
"""
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from engine.case import FIXED_TRANSIENT
from engine.transient import dynamics
from engine.transient.runner import planned_model

NO_ACC = np.zeros(0)  # the kernel's friction accumulators, unused


def reference_sweep(case, key, values, workers=2):
    """DETF (N) per value, the old way: fixed-length runs of `case` (numerics.duration must be given)."""
    n = case.numerics
    transient = FIXED_TRANSIENT if n.transient is None else n.transient
    samples = int(round(n.duration / n.sample_interval))
    keep = (np.arange(samples) + 1) * n.sample_interval > transient

    def mean_wob(c, with_tool):
        m, sps = planned_model(c, with_tool)
        u, v, state = m.u0.copy(), np.zeros_like(m.u0), np.array([0.0, 1.0, m.u0[-1], 0.0])
        wob, vbit, vtop = (np.empty(samples) for _ in range(3))
        dynamics.advance(u, v, *m.kernel_args(), samples, sps, state, wob, vbit, vtop, 0, False, NO_ACC, NO_ACC)
        return float(np.mean(wob[keep]))

    cases = [case.with_value(key, v) for v in values]
    with ThreadPoolExecutor(max_workers=workers) as pool:
        base = pool.submit(mean_wob, cases[0], False).result()
        tools = list(pool.map(lambda c: mean_wob(c, True), cases))
    return [t - base for t in tools]
