"""Design map: DETF over a grid of two parameters (e.g. placement × frequency), with the quarter-wave lines
per row, the best cell and the best robust region.

    design_map(case, x_key, x_values, y_key, y_values, executor=None) -> DesignMap
    pair_map(case, lower_values, spacings, executor=None) -> DesignMap     (two tools: where, how far apart)

The grid is one sweep of `x_key` with one series per value of `y_key` (study.sweep), so its runs go through
the same runner and executor as every sweep. A pair map's cells (two tools, both moved in each cell) go to
the same runner through `detf_runs`, with one baseline for all.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from engine import study
from engine.case import Case, dimension_of
from engine.errors import InputError
from engine.study.sweeps import check_study_work, detf_runs
from engine.values import grid_axis
from engine.well.mwd import placement_limit
from engine.well.string import lay_out, travel_time_wave_speed

PLACEMENT = "oscillator.distance_from_bit"


@dataclass(frozen=True, eq=False)
class DesignMap:
    """DETF (N) and its standard error on the grid: arrays indexed [y, x]. `lines` (when one axis is the
    placement) holds, per value of the other axis, the distances (m) of the ¼λ peaks and ½λ dips.
    `best` and `robust` are dicts of SI numbers (see `design_map`)."""

    x_key: str
    y_key: str
    x: np.ndarray
    y: np.ndarray
    detf: np.ndarray
    detf_err: np.ndarray
    lines: list | None
    best: dict
    robust: dict
    notes: tuple[str, ...] = ()
    spacing: dict | None = None  # a pair map: the ¼λ / ½λ spacing lines (designmap.spacing_lines)

    def frame(self) -> pd.DataFrame:
        """One row per cell: x, y (SI), detf_N, detf_err_N."""
        xx, yy = np.meshgrid(self.x, self.y)
        return pd.DataFrame({"x": xx.ravel(), "y": yy.ravel(), "detf_N": self.detf.ravel(),
                             "detf_err_N": self.detf_err.ravel()})


def _allowed(x_key, y_key, x, y, limit, placement=PLACEMENT) -> np.ndarray:
    """Cells a recommendation may name: the tool (`placement`: the key of the lowest tool's distance) at least
    `limit` (m, mwd.placement_limit) from the bit (MWD)."""
    ok = np.ones((len(y), len(x)), dtype=bool)
    if x_key == placement:
        ok &= (x >= limit)[None, :]
    if y_key == placement:
        ok &= (y >= limit)[:, None]
    return ok


# The robust region's rule in words, for the CLI's JSON, the dashboard and the manual: what robust_region does.
ROBUST_RULE = ("the cell whose neighbourhood (one grid step each way on both axes) has the highest minimum DETF, "
               "among the cells off the grid's edge when there are any (an edge cell's neighbourhood is cut off "
               "on one side, so its minimum would flatter it); tool at least 75 m from the bit")


def robust_region(detf: np.ndarray, ok: np.ndarray) -> tuple[int, int, np.ndarray]:
    """The cell whose 3×3 neighbourhood (±1 grid step on each axis, clipped at the edges) has the highest
    worst DETF, among allowed cells, preferring cells off the grid's edge (their window is one-sided), as
    study.recommend_placement does along a line. Returns (row, column, score array)."""
    ny, nx = detf.shape
    score = np.empty_like(detf)
    for i in range(ny):
        for j in range(nx):
            score[i, j] = detf[max(0, i - 1):i + 2, max(0, j - 1):j + 2].min()
    inner = ok.copy()
    if ny > 2:
        inner[[0, -1], :] = False
    if nx > 2:
        inner[:, [0, -1]] = False
    pick = inner if inner.any() else ok
    masked = np.where(pick, score, -np.inf)
    i, j = np.unravel_index(int(np.argmax(masked)), masked.shape)
    return int(i), int(j), score


def design_map(case: Case, x_key: str, x_values, y_key: str, y_values, executor=None, progress=None,
               cancel=None, baselines=None) -> DesignMap:
    """DETF on the grid x_values × y_values (SI or with units).

    `best`: the highest single cell (tool ≥ 75 m from the bit). `robust`: the cell whose neighbourhood
    (±1 step on both axes) keeps the highest worst-case DETF — a choice that small shifts of the peaks or of
    the operating point do not spoil — with that neighbourhood's extent and its minimum.
    """
    # Ascending and unique, so the table's rows reshape onto the sorted axes and a cell's neighbours are the
    # nearest values (typed as 200,100,300 the cells were scrambled).
    x_values = grid_axis(x_values, dimension_of(x_key), f"--x {x_key}")
    y_values = grid_axis(y_values, dimension_of(y_key), f"--y {y_key}")
    check_study_work(case, len(x_values) * len(y_values), f"map {len(x_values)} × {len(y_values)} cells")
    result = study.sweep(case, x_key, x_values, series=(y_key, y_values), progress=progress, cancel=cancel,
                         baselines=baselines, executor=executor)
    t = result.table
    x = np.array(sorted(set(t["value"])), dtype=float)
    y = np.array(list(dict.fromkeys(t["series"])), dtype=float)
    shape = (len(y), len(x))
    detf = t["detf_N"].to_numpy().reshape(shape)
    err = t["detf_err_N"].to_numpy().reshape(shape)
    limit = placement_limit(case)[0]
    placement = study.placement_key(case)
    ok = _allowed(x_key, y_key, x, y, limit, placement)
    if not ok.any():
        raise InputError(f"map: no cell has the tool at least {limit:g} m from the bit (mwd.placement_limit)")
    best, robust = _cells(x, y, detf, err, ok)
    lines = None
    if placement in (x_key, y_key):
        other_key, other, along = (y_key, y, x) if x_key == placement else (x_key, x, y)
        lines = []
        for v in other:
            o = study.quarter_wave_lines(case.with_value(other_key, float(v)), float(along.max()))
            lines.append({"value": float(v), "peaks_m": o["peaks_m"], "dips_m": o["dips_m"],
                          "wavelength_m": o["wavelength_m"], "frequency_hz": o["frequency_hz"]})
    return DesignMap(x_key=x_key, y_key=y_key, x=x, y=y, detf=detf, detf_err=err, lines=lines, best=best,
                     robust=robust, notes=result.notes)


SPACING = "spacing"  # the pair map's second axis: from the lower tool's bottom to the upper tool's bottom, m


def spacing_lines(case: Case, lower: float, max_spacing: float) -> dict:
    """Spacings (m, from the lower tool's bottom at `lower` m from the bit to the upper tool's bottom) an odd
    number of quarter wavelengths (`quarter_m`) or a whole number of half wavelengths (`half_m`) apart, by the
    wave's travel time along the string above the lower tool (each component's sqrt(EA / linear mass), as
    `study.quarter_wave_lines`), at the tools' frequency (the lower tool's). Half a wavelength apart, the two
    tools' waves meet in phase; a quarter, in quadrature."""
    segs = lay_out(case.string, case.bit_depth)
    f = case.oscillator.frequency
    edges = np.array([0.0] + [s.top for s in segs])
    times = np.concatenate([[0.0], np.cumsum([s.length / s.component.wave_speed for s in segs])])
    t0 = float(np.interp(lower, edges, times))
    t_max = float(np.interp(min(lower + max_spacing, case.bit_depth), edges, times)) - t0

    def spacing_at(t):
        return float(np.interp(t0 + t, times, edges)) - lower

    quarter = [spacing_at((2 * n - 1) / (4 * f)) for n in range(1, 400) if (2 * n - 1) / (4 * f) <= t_max]
    half = [spacing_at(n / (2 * f)) for n in range(1, 400) if n / (2 * f) <= t_max]
    c = travel_time_wave_speed(segs, lower, lower + max_spacing)
    return {"lower_m": lower, "wave_speed_m_s": c, "wavelength_m": c / f, "frequency_hz": f,
            "quarter_m": quarter, "half_m": half}


def pair_tools(case: Case) -> tuple[int, int]:
    """The indices (lower, upper) in `case.oscillators` of a case with two tools; InputError otherwise."""
    if len(case.oscillators) != 2:
        raise InputError(f"map {SPACING}: needs a case with two tools (an `oscillators` list of two), this one "
                         f"has {len(case.oscillators)}", key=SPACING)
    a, b = case.oscillators
    return (0, 1) if a.distance_from_bit <= b.distance_from_bit else (1, 0)


def pair_map(case: Case, lower_values, spacings, executor=None, progress=None, cancel=None,
             baselines=None) -> DesignMap:
    """DETF of a pair of tools on the grid (the lower tool's distance from the bit) × (the spacing to the
    upper tool, bottom to bottom), m (SI or with units): each cell moves both tools, keeping their own
    settings; one baseline for all. x_key names the lower tool's distance ('oscillators.<i>.distance_from_bit'),
    y_key is SPACING. `best` and `robust` as `design_map` (the lower tool ≥ mwd.placement_limit from the bit).
    `lines` holds one entry, the lower tool's own ¼λ / ½λ placement lines (`peaks_m`, `dips_m`), and
    `spacing` the ¼λ / ½λ spacing lines at the robust cell's lower-tool distance (`spacing_lines`).
    A spacing shorter than the lower tool (the tools would overlap) is refused, naming --y."""
    lo, hi = pair_tools(case)
    x_key = f"oscillators.{lo}.distance_from_bit"
    x = np.array(grid_axis(lower_values, "length", f"--x {x_key}"))
    y = np.array(grid_axis(spacings, "length", f"--y {SPACING}"))
    length = case.oscillators[lo].length
    if y[0] < length - 1e-9:
        raise InputError(f"--y {SPACING}: {y[0]:g} m is shorter than the lower tool ({length:g} m): the tools "
                         "would overlap", key="--y")
    check_study_work(case, len(x) * len(y), f"map {len(x)} × {len(y)} cells")
    cells = [case.with_values({x_key: float(a), f"oscillators.{hi}.distance_from_bit": float(a + s)})
             for s in y for a in x]  # rows: spacing, columns: the lower tool's distance
    runs = detf_runs(cells, executor=executor, progress=progress, cancel=cancel, baselines=baselines,
                     tool_series=False)
    shape = (len(y), len(x))
    detf = np.array([d.value for d in runs]).reshape(shape)
    err = np.array([d.error for d in runs]).reshape(shape)
    limit = placement_limit(case)[0]
    ok = np.broadcast_to((x >= limit)[None, :], shape).copy()
    if not ok.any():
        raise InputError(f"map: no cell has the lower tool at least {limit:g} m from the bit (mwd.placement_limit)")
    best, robust = _cells(x, y, detf, err, ok)
    o = study.quarter_wave_lines(case, float(x.max()))
    lines = [{"value": None, "peaks_m": o["peaks_m"], "dips_m": o["dips_m"],
              "wavelength_m": o["wavelength_m"], "frequency_hz": o["frequency_hz"]}]
    notes = tuple(dict.fromkeys(n for d in runs for n in d.tool.notes))
    return DesignMap(x_key=x_key, y_key=SPACING, x=x, y=y, detf=detf, detf_err=err, lines=lines, best=best,
                     robust=robust, notes=notes, spacing=spacing_lines(case, robust["x"], float(y.max())))


def _cells(x, y, detf, err, ok) -> tuple[dict, dict]:
    """The best cell and the best robust region of a grid (see `design_map`), as dicts of SI numbers."""
    shape = detf.shape
    bi, bj = np.unravel_index(int(np.argmax(np.where(ok, detf, -np.inf))), shape)
    best = {"x": float(x[bj]), "y": float(y[bi]), "detf_N": float(detf[bi, bj]), "detf_err_N": float(err[bi, bj])}
    ri, rj, score = robust_region(detf, ok)
    robust = {"x": float(x[rj]), "y": float(y[ri]), "detf_N": float(detf[ri, rj]),
              "detf_err_N": float(err[ri, rj]), "region_min_N": float(score[ri, rj]),
              "x_range": [float(x[max(0, rj - 1)]), float(x[min(len(x) - 1, rj + 1)])],
              "y_range": [float(y[max(0, ri - 1)]), float(y[min(len(y) - 1, ri + 1)])]}
    best["region_min_N"] = float(score[bi, bj])
    return best, robust
