"""Where to place the tool: the quarter-wave lines along the string, the placement advice from a sweep over
the distance from the bit, where the freed friction comes from, and the placement as a driller says it.

    placement_key(case) -> str
    quarter_wave_lines(case, max_distance) -> dict
    recommend_placement(distance, detf, err, wavelength) -> dict
    friction_release(detf) -> FrictionRelease
    placement_words(case, system) -> dict
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from engine import wording
from engine.case import Case
from engine.errors import InputError
from engine.study.results import Detf
from engine.transient.setup import trajectory_of
from engine.well.string import lay_out, travel_time_wave_speed

# m; closer, the tool interferes with the MWD (study's advice; typical). The default of the case's
# mwd.placement_limit (engine.well.mwd.placement_limit), which the sweeps, maps and uncertainty studies use.
MIN_DISTANCE_FROM_BIT = 75.0


def placement_key(case: Case) -> str:
    """The dotted key of the distance from the bit that placement sweeps, maps and uncertainty studies move
    and recommend: the one tool's ('oscillator.distance_from_bit'; also without a tool) or, with an
    `oscillators` list, the lowest tool's ('oscillators.<i>.distance_from_bit': the quarter-wave lines are
    the bit's reflection, and the lowest tool is the one nearest it)."""
    if "oscillators" not in case.document or not case.oscillators:
        return "oscillator.distance_from_bit"
    i = min(range(len(case.oscillators)), key=lambda j: case.oscillators[j].distance_from_bit)
    return f"oscillators.{i}.distance_from_bit"


def quarter_wave_lines(case: Case, max_distance: float) -> dict:
    """Distances from the bit (m) where DETF peaks (odd ¼λ) and dips (multiples of ½λ) are expected.

    Each line is where the wave's travel time from the bit is an odd number of quarter periods (peaks) or a
    whole number of half periods (dips), with each component's speed sqrt(EA / linear mass) — the speed of the
    model's own bar (tool joints add mass, not EA). `wave_speed_m_s` and `wavelength_m` summarise it over
    [0, max_distance] (travel-time weighted).
    """
    segs = lay_out(case.string, case.bit_depth)
    f = case.oscillator.frequency
    edges = np.array([0.0] + [s.top for s in segs])
    times = np.concatenate([[0.0], np.cumsum([s.length / s.component.wave_speed for s in segs])])
    t_max = float(np.interp(max_distance, edges, times))

    def at_time(t):
        return float(np.interp(t, times, edges))

    peaks = [at_time((2 * n - 1) / (4 * f)) for n in range(1, 400) if (2 * n - 1) / (4 * f) <= t_max]
    dips = [at_time(n / (2 * f)) for n in range(1, 400) if n / (2 * f) <= t_max]
    c = travel_time_wave_speed(segs, 0.0, max_distance)
    return {"wave_speed_m_s": c, "wavelength_m": c / f, "frequency_hz": f, "peaks_m": peaks, "dips_m": dips}


def recommend_placement(distance, detf_n, err_n, wavelength, min_distance=MIN_DISTANCE_FROM_BIT,
                        tolerance=0.01) -> dict:
    """Pick the placement on the plateau of DETF vs distance, at least `min_distance` (m) from the bit.

    A sharp local maximum near the bit is fragile: real BHA parts (MWD, motor rubber) shift it. So each
    candidate is scored by the *worst* DETF within ±λ/8 of it (at least its two neighbours): a high score means
    a neighbourhood that stays high, i.e. a plateau. Among the candidates scoring within `tolerance` (relative)
    or two standard errors of the best, the one nearest the bit is named: the start of the plateau, since
    moving the tool further up buys nothing.
    """
    distance, detf_n, err_n = map(np.asarray, (distance, detf_n, err_n))
    order = np.argsort(distance)
    distance, detf_n, err_n = distance[order], detf_n[order], err_n[order]
    ok = distance >= min_distance
    if not ok.any():
        raise InputError(f"placement sweep: no value is at least {min_distance:g} m from the bit")
    step = np.min(np.diff(distance)) if len(distance) > 1 else 0.0
    half = max(wavelength / 8.0, step * 1.01)
    # The window looks at every swept point, also those closer than the limit: a peak at 75 m is judged by
    # the drop towards the bit too. The sweep's end points are candidates only if nothing else is (their
    # window is one-sided).
    score = np.array([detf_n[np.abs(distance - d) <= half].min() for d in distance])
    inner = ok.copy()
    if len(distance) > 2:
        inner[[0, -1]] = False
    if not inner.any():
        inner = ok
    score = np.where(inner, score, -np.inf)
    top = int(np.argmax(score))
    slack = max(tolerance * abs(score[top]), 2.0 * float(np.max(err_n[ok])))
    best = int(np.flatnonzero(ok & (score >= score[top] - slack))[0])
    peak = int(np.argmax(np.where(ok, detf_n, -np.inf)))
    d = float(distance[best])
    reason = (f"{d:.0f} m from the bit: DETF {detf_n[best] / 1e3:.2f} ± {err_n[best] / 1e3:.2f} kN, and no less than "
              f"{score[best] / 1e3:.2f} kN within ±{half:.0f} m, so small shifts of the peaks by BHA parts cost "
              f"little; placing the tool further up gains at most {(score[top] - score[best]) / 1e3:.2f} kN.")
    peak_floor = float(detf_n[np.abs(distance - distance[peak]) <= half].min())
    if peak != best:
        reason += (f" The highest single value, {detf_n[peak] / 1e3:.2f} kN at {distance[peak]:.0f} m, falls to "
                   f"{peak_floor / 1e3:.2f} kN within ±{half:.0f} m.")
    reason += f" Placements closer than {min_distance:g} m to the bit are excluded (MWD interference)."
    # The same facts as numbers (SI), for callers that word them in other units.
    return {"distance_m": d, "detf_N": float(detf_n[best]), "detf_err_N": float(err_n[best]),
            "plateau_min_N": float(score[best]), "window_m": float(half),
            "gain_further_up_N": float(score[top] - score[best]), "peak_distance_m": float(distance[peak]),
            "peak_detf_N": float(detf_n[peak]), "peak_window_min_N": peak_floor,
            "min_distance_m": float(min_distance), "reason": reason}


@dataclass(frozen=True, eq=False)
class FrictionRelease:
    """Where the gain comes from: along the string, the mean wall friction without the tool minus with it.

    md (m): bin centres; edges (m, len + 1); released (N/m, + = friction the tool frees); sliding_tool and
    sliding_baseline: the fraction of time each bin's nodes slide (tributary-weighted); tool_md (top, bottom)
    and bit_md (m). The budget (N) closes the run's force balances exactly:

        DETF = released_total + weight_change − hookload_change + oscillator − drag_change − momentum_change

    released_total = ∫ released ds; weight_change: the tool string's along-hole weight minus the baseline's
    (the tool is heavier than the pipe it replaces); hookload_change: tool run's hookload minus the
    baseline's (zero on the 'hookload' DETF basis); the rest are small (the pulser's mean force over the
    averaging window, the mud drag's and the momentum's change).
    """

    md: np.ndarray
    edges: np.ndarray
    released: np.ndarray
    sliding_tool: np.ndarray
    sliding_baseline: np.ndarray
    tool_md: tuple[float, float] | None
    bit_md: float
    budget: dict

    def frame(self) -> pd.DataFrame:
        return pd.DataFrame({"md_m": self.md, "friction_released_N_per_m": self.released,
                             "sliding_fraction_with_tool": self.sliding_tool,
                             "sliding_fraction_without_tool": self.sliding_baseline})


def friction_release(d: Detf, bin_length: float = 10.0) -> FrictionRelease:
    """The friction the tool frees along the string (a `Detf` whose runs recorded diagnostics).

    Each run's mean friction is integrated cumulatively over its nodes' tributary lengths, both cumulative
    curves are read on common bins of `bin_length` (m) and differenced: the two runs' meshes differ (the tool
    adds nodes), and differencing cumulative sums keeps the integral exact.
    """
    ft, fb = d.tool.friction, d.baseline.friction
    if ft is None or fb is None:
        raise InputError("friction_release: run the DETF with diagnostics=True")
    top, bit = float(ft.bounds[0]), float(ft.bounds[-1])
    edges = np.linspace(top, bit, max(2, int(math.ceil((bit - top) / bin_length))) + 1)

    def binned(rec, values):
        cum = np.concatenate([[0.0], np.cumsum(values)])
        return np.diff(np.interp(edges, rec.bounds, cum))

    length = np.diff(edges)
    released = (binned(fb, fb.friction) - binned(ft, ft.friction)) / length
    slide_t = binned(ft, ft.sliding * np.diff(ft.bounds)) / length
    slide_b = binned(fb, fb.sliding * np.diff(fb.bounds)) / length
    total = float(np.sum(released * length))
    budget = {"detf_N": d.value, "detf_err_N": d.error, "released_total_N": total,
              "weight_change_N": ft.gravity - fb.gravity, "hookload_change_N": ft.hookload - fb.hookload,
              "oscillator_N": ft.oscillator - fb.oscillator, "drag_change_N": ft.drag - fb.drag,
              "momentum_change_N": ft.momentum_rate - fb.momentum_rate}
    budget["static_penalty_N"] = budget["hookload_change_N"] - budget["weight_change_N"]
    budget["balance_N"] = (total - budget["static_penalty_N"] + budget["oscillator_N"] - budget["drag_change_N"]
                           - budget["momentum_change_N"])
    return FrictionRelease(md=0.5 * (edges[1:] + edges[:-1]), edges=edges, released=released, sliding_tool=slide_t,
                           sliding_baseline=slide_b, tool_md=ft.tool_md, bit_md=bit, budget=budget)


def placement_words(case: Case, system: str = "si") -> dict:
    """The tool's placement as a driller says it (SI numbers and a sentence in `system` units, "si" or
    "field").

    distance_from_bit_m (bit to the tool's lower end), md_m / md_top_m (MD of the tool's lower end and top),
    inclination_deg at the tool's lower end, and the connection nearest to it counted from the bit for the
    string as built: joints_below (joints and single parts below that connection) and offset_m (tool's lower
    end minus that connection, m; the tool replaces pipe, so it rarely sits exactly on one), plus `text`.
    """
    q = wording.q
    osc = case.oscillator
    d = osc.distance_from_bit
    md = case.bit_depth - d
    _, tan, _ = trajectory_of(case).at(np.array([md]))
    inc = float(np.degrees(np.arccos(np.clip(tan[0, 2], -1.0, 1.0))))
    # Connections from the bit up: one per joint (components given as joints × joint length), one at the top
    # of a part given by its length; a 'to surface' part has no joint length in the case, so none inside it.
    conns, labels, z = [0.0], [[]], 0.0
    counts = []
    for rec, comp in zip(case.document["string"], case.string):
        n, step = (int(rec["joints"]), float(rec["joint_length"])) if "joints" in rec else (1, comp.length)
        if comp.to_surface:
            break
        for j in range(n):
            z += step
            conns.append(z)
            labels.append(counts + [(comp.name, j + 1)])
        counts = counts + [(comp.name, n)]
    i = int(np.argmin(np.abs(np.array(conns) - d)))
    below = labels[i]
    joints = sum(c for _, c in below)
    parts = " + ".join(f"{c} × {name}" for name, c in below) or "nothing"
    off = d - conns[i]
    text = (f"{q(d, 'length', system, 0)} above the bit (MD {q(md, 'length', system, 0)}, inclination {inc:.1f}°), "
            f"{'at' if abs(off) < 0.5 else 'nearest'} the connection above joint {joints} from the bit ({parts})"
            + ("" if abs(off) < 0.5 else f", {'+' if off > 0 else '-'}{q(abs(off), 'length', system, 1)} from it"))
    return {"distance_from_bit_m": d, "md_m": md, "md_top_m": md - osc.length, "inclination_deg": inc,
            "joints_below": joints, "offset_m": d - conns[i], "text": text}
