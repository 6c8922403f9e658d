"""Mesh and time-step convergence of DETF on the study case (the table quoted in docs/benchmarks.md).

    python benchmarks/convergence.py [--duration 30]

DETF at element lengths 8, 4, 2, 1 m (the time step follows the CFL limit), and at 2 m with the time step
halved; relative change to the finest, and the observed order from the three finest meshes.
"""
import argparse
import math
import time
from pathlib import Path

from engine import study
from engine.case import load_case

from _machine import describe

CASE = Path(__file__).resolve().parent.parent / "data" / "cases" / "study.json"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=30.0)
    a = ap.parse_args()
    base = load_case(CASE).with_values({"numerics.duration": a.duration, "numerics.transient": 10.0})
    print(f"machine: {describe()}")
    print(f"study case, tool at 201 m, 20 kN, 15 Hz, {a.duration:g} s simulated, mean after 10 s")
    print(f"{'element (m)':>11} {'dt (us)':>8} {'nodes':>6} {'DETF (kN)':>10} {'± (kN)':>7} {'vs finest':>9} {'wall (s)':>8}")
    rows = []
    for h, safety in ((8.0, 0.9), (4.0, 0.9), (2.0, 0.9), (1.0, 0.9), (2.0, 0.45)):
        case = base.with_values({"numerics.element_length": h, "numerics.time_step_safety": safety})
        t0 = time.perf_counter()
        d = study.detf(case)
        rows.append((h, safety, d.tool.dt, d.tool.n_nodes, d.value, d.error, time.perf_counter() - t0))
    finest = rows[3][4]
    for h, safety, dt, n, v, e, w in rows:
        print(f"{h:>11g} {dt * 1e6:>8.1f} {n:>6d} {v / 1e3:>10.3f} {e / 1e3:>7.3f} {(v - finest) / finest * 100:>8.2f}% {w:>8.1f}"
              + ("  (dt halved)" if safety < 0.9 else ""))
    d4, d2, d1 = rows[1][4], rows[2][4], rows[3][4]
    if abs(d2 - d1) > 0 and abs(d4 - d2) > 0:
        print(f"observed order (4, 2, 1 m): {math.log2(abs(d4 - d2) / abs(d2 - d1)):.2f}")


if __name__ == "__main__":
    main()
