"""Uncertainty: a seeded Latin-hypercube sample of uncertain inputs, each sample a full sweep, and per swept
value the P10 / P50 / P90 of DETF; for placement sweeps a robust recommendation (the placement whose P10 is
best, by study.recommend_placement's rules: ≥ 75 m from the bit, start of the plateau).

    latin_hypercube(n, d, seed) -> (n, d) array in [0, 1)
    uncertainty(case, vary, samples, param, values, seed=None, executor=None) -> Uncertainty

All sample × value runs go through ONE runner call (study.detf_runs), so a cluster sees them all at once.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from engine import study
from engine.case import Case, dimension_of
from engine.errors import InputError
from engine.study.sweeps import check_study_work
from engine.values import grid_axis
from engine.well.mwd import placement_limit


def latin_hypercube(n: int, d: int, seed: int) -> np.ndarray:
    """n points in [0, 1)^d, one in each of the n equal strata of every axis (McKay, Beckman & Conover 1979),
    strata paired at random: per axis a random permutation of the strata plus a uniform offset inside each."""
    rng = np.random.default_rng(seed)
    u = np.empty((n, d))
    for k in range(d):
        u[:, k] = (rng.permutation(n) + rng.random(n)) / n
    return u


@dataclass(frozen=True, eq=False)
class Uncertainty:
    """`inputs` (samples × varied keys, SI) and `detf` / `detf_err` (samples × values, N); `p10`, `p50`, `p90`
    per value (N); `recommendation` for placement sweeps (dict, SI numbers and a reason), else None."""

    param: str
    values: np.ndarray
    vary: dict
    seed: int
    inputs: np.ndarray
    detf: np.ndarray
    detf_err: np.ndarray
    p10: np.ndarray
    p50: np.ndarray
    p90: np.ndarray
    recommendation: dict | None
    nominal: np.ndarray | None = None  # DETF (N) of the case itself at each value, the curve the band surrounds
    notes: tuple[str, ...] = ()

    def bands(self) -> pd.DataFrame:
        """One row per swept value: value (SI), p10_N, p50_N, p90_N, mean_N."""
        return pd.DataFrame({"value": self.values, "p10_N": self.p10, "p50_N": self.p50, "p90_N": self.p90,
                             "mean_N": self.detf.mean(axis=0), "nominal_N": self.nominal})

    def samples(self) -> pd.DataFrame:
        """One row per sample: its varied inputs (SI) and its DETF at each value."""
        df = pd.DataFrame(self.inputs, columns=list(self.vary))
        for j, v in enumerate(self.values):
            df[f"detf_N@{v:g}"] = self.detf[:, j]
        return df


def uncertainty(case: Case, vary: dict, samples: int, param: str, values, seed: int | None = None,
                executor=None, progress=None, cancel=None, baselines=None) -> Uncertainty:
    """DETF versus `param` for `samples` Latin-hypercube samples of `vary` ({dotted key: (low, high)}, SI),
    each input uniform on its range. `seed` None draws one (reported in the result, so the study can be
    repeated exactly)."""
    if samples < 2:
        raise InputError(f"--samples {samples}: need at least 2 samples for percentiles")
    if not vary:
        raise InputError("--vary: give at least one KEY=LOW:HIGH")
    for key, (lo, hi) in vary.items():
        if not hi > lo:
            raise InputError(f"--vary {key}: need HIGH > LOW")
    values = np.asarray(grid_axis(values, dimension_of(param), f"--values {param}"), dtype=float)
    # Only each run's DETF is used: the tool runs drop their time series as they finish (tool_series=False).
    check_study_work(case.with_value(param, float(values.max())), (samples + 1) * len(values),
                     f"--samples {samples} × {len(values)} values (+ the case's own curve)", tool_series=False)
    if seed is None:
        seed = int(np.random.SeedSequence().entropy % 2**31)
    keys = list(vary)
    lo = np.array([vary[k][0] for k in keys])
    hi = np.array([vary[k][1] for k in keys])
    inputs = lo + latin_hypercube(samples, len(keys), seed) * (hi - lo)
    cases = []
    for row in inputs:
        sample = case.with_values(dict(zip(keys, map(float, row))))
        cases += [sample.with_value(param, float(v)) for v in values]
    cases += [case.with_value(param, float(v)) for v in values]  # the nominal curve, in the same call
    if executor is None:
        from engine.parallel.executors import LocalExecutor

        executor = LocalExecutor()
    found = study.detf_runs(cases, executor, progress, cancel, baselines, tool_series=False)
    nominal = np.array([d.value for d in found[samples * len(values):]])
    found = found[:samples * len(values)]
    detf = np.array([d.value for d in found]).reshape(samples, len(values))
    err = np.array([d.error for d in found]).reshape(samples, len(values))
    # Linear interpolation between order statistics: monotone in the percentile, so P10 <= P50 <= P90.
    p10, p50, p90 = np.percentile(detf, [10, 50, 90], axis=0)
    rec = None
    if param == study.placement_key(case) and len(values) > 1:
        wavelength = study.quarter_wave_lines(case, float(values.max()))["wavelength_m"]
        # The simulation's own noise at each value (median block-averaging error over the samples) sets the
        # plateau slack, as for a single sweep; the spread over the samples is what P10 already accounts for.
        rec = study.recommend_placement(values, p10, np.median(err, axis=0), wavelength,
                                        min_distance=placement_limit(case)[0])
        k = int(np.flatnonzero(values == rec["distance_m"])[0])
        rec.update(p10_N=float(p10[k]), p50_N=float(p50[k]), p90_N=float(p90[k]),
                   reason=(f"Judged by P10 over {samples} samples of {', '.join(keys)} (the DETF that 9 in 10 "
                           f"of the sampled inputs exceed): " + rec["reason"]
                           + f" There P50 is {p50[k] / 1e3:.2f} kN and P90 {p90[k] / 1e3:.2f} kN."))
    notes = tuple(dict.fromkeys(n for d in found for n in d.tool.notes))
    return Uncertainty(param=param, values=values, vary=dict(vary), seed=seed, inputs=inputs, detf=detf,
                       detf_err=err, p10=p10, p50=p50, p90=p90, recommendation=rec, nominal=nominal, notes=notes)


def parse_vary(case: Case, items) -> dict:
    """['KEY=LOW:HIGH', ...] (units allowed, bare numbers SI) -> {key: (low, high)} in SI; InputError naming
    the item otherwise. (The CLI's --vary and the dashboard's box.)"""
    from engine.case import dimension_of, numeric_keys
    from engine.units import shorten, to_si

    vary = {}
    keys = numeric_keys(case)
    for text in items:
        text = text.strip()
        if "=" not in text or text.count(":") != 1:
            raise InputError(f"--vary {shorten(text)!r}: expected KEY=LOW:HIGH, e.g. hole.friction_open=0.25:0.40")
        key, spec = (p.strip() for p in text.split("=", 1))
        if key not in keys:
            raise InputError(f"--vary {shorten(key)!r}: not a numeric key of the case")
        dim = dimension_of(key)
        dim = "dimensionless" if dim == "count" else dim
        bounds = []
        for part in spec.split(":"):
            part = part.strip()
            try:
                part = float(part)
            except ValueError:
                pass
            bounds.append(to_si(part, dim, f"--vary {key}"))
        vary[key] = tuple(bounds)
    return vary
