"""Uncertainty (engine/study/uq.py) and design maps (engine/study/designmap.py): the Latin hypercube's strata, seeded
reproducibility, ordered percentiles, the robust placement by P10, the map's grid, lines and robust cell.

Runs are short (3 s simulated, 8 m elements); the statistics and the bookkeeping are what is tested.
"""
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from conftest import REPO, STUDY_CASE
from engine import study
from engine.case import load_case
from engine.study.designmap import design_map, robust_region
from engine.errors import InputError
from engine.parallel.executors import LocalExecutor
from engine.study.uq import latin_hypercube, uncertainty

QUICK = {"numerics.duration": 3.0, "numerics.transient": 1.0, "numerics.element_length": 8.0}
VARY = {"hole.friction_open": (0.25, 0.40), "oscillator.linear_mass": (100.0, 200.0),
        "drilling.rop_ref": (3 / 3600, 12 / 3600)}
PLACE = "oscillator.distance_from_bit"


@pytest.fixture(scope="module")
def quick_case():
    return load_case(STUDY_CASE).with_values(QUICK)


@pytest.fixture(scope="module")
def study_u(quick_case):
    return uncertainty(quick_case, VARY, 6, PLACE, [75.0, 125.0, 175.0, 225.0], seed=11, executor=LocalExecutor(2))


def test_latin_hypercube_has_one_point_per_stratum():
    """Each of the d columns of an n-point Latin hypercube puts exactly one point in each of the n strata
    [k/n, (k+1)/n); the same seed gives the same sample, another seed another one."""
    u = latin_hypercube(50, 3, seed=5)
    assert u.shape == (50, 3) and np.all((u >= 0) & (u < 1))
    for k in range(3):
        assert sorted(np.floor(u[:, k] * 50).astype(int)) == list(range(50))
    assert np.array_equal(u, latin_hypercube(50, 3, seed=5))
    assert not np.array_equal(u, latin_hypercube(50, 3, seed=6))


def test_uncertainty_is_reproducible_and_percentiles_ordered(quick_case, study_u):
    """The same seed gives the same inputs and the same DETF bit for bit (also with other thread counts); the
    inputs lie in their ranges; P10 <= P50 <= P90 at every value and they are the sample's percentiles."""
    again = uncertainty(quick_case, VARY, 6, PLACE, [75.0, 125.0, 175.0, 225.0], seed=11, executor=LocalExecutor(1))
    assert np.array_equal(study_u.inputs, again.inputs) and np.array_equal(study_u.detf, again.detf)
    for j, (lo, hi) in enumerate(VARY.values()):
        assert np.all((study_u.inputs[:, j] >= lo) & (study_u.inputs[:, j] <= hi))
    assert np.all(study_u.p10 <= study_u.p50) and np.all(study_u.p50 <= study_u.p90)
    assert np.all(study_u.p10 < study_u.p90)  # the inputs do move DETF
    assert np.allclose(study_u.p50, np.median(study_u.detf, axis=0), rtol=0, atol=1e-9)
    other = uncertainty(quick_case, VARY, 6, PLACE, [75.0, 125.0], seed=12, executor=LocalExecutor(2))
    assert not np.array_equal(other.inputs, study_u.inputs)


def test_each_sample_is_the_case_with_its_inputs(quick_case, study_u):
    """Sample 0's DETF at 125 m equals a plain DETF of the case with sample 0's inputs set: the sample really
    is a full run of the varied case (and friction/ROP change the baseline, so it has its own)."""
    row = dict(zip(VARY, map(float, study_u.inputs[0])))
    d = study.detf(quick_case.with_values(row).with_value(PLACE, 125.0))
    assert d.value == study_u.detf[0, 1]


def test_robust_placement_is_the_p10_recommendation(study_u):
    """The robust recommendation is recommend_placement applied to the P10 curve (≥ 75 m, plateau rule), with
    P10/P50/P90 there and a reason that says it is judged by P10."""
    r = study_u.recommendation
    assert r["distance_m"] >= study.MIN_DISTANCE_FROM_BIT
    k = list(study_u.values).index(r["distance_m"])
    assert r["p10_N"] == study_u.p10[k] and r["p50_N"] == study_u.p50[k] and r["p90_N"] == study_u.p90[k]
    assert r["reason"].startswith("Judged by P10 over 6 samples")
    bands = study_u.bands()
    assert list(bands.columns) == ["value", "p10_N", "p50_N", "p90_N", "mean_N", "nominal_N"] and len(bands) == 4


def test_nominal_curve_is_the_plain_sweep(quick_case, study_u):
    """The curve the band is drawn around is the case's own placement sweep, exactly."""
    plain = study.sweep(quick_case, PLACE, list(study_u.values))
    assert np.array_equal(study_u.nominal, plain.table["detf_N"].to_numpy())


def test_uncertainty_refuses_bad_input(quick_case):
    with pytest.raises(InputError, match="HIGH > LOW"):
        uncertainty(quick_case, {"hole.friction_open": (0.4, 0.3)}, 4, PLACE, [75.0])
    with pytest.raises(InputError, match="at least 2 samples"):
        uncertainty(quick_case, VARY, 1, PLACE, [75.0])


def test_robust_region_on_a_known_grid():
    """A sharp single peak (9 at [1, 1]) beside a broad plateau of 5s: the best cell is the peak, the robust
    cell is the middle of the plateau, whose 3×3 neighbourhood never drops below 5."""
    g = np.array([[0, 0, 0, 5, 5, 5],
                  [0, 9, 0, 5, 5, 5],
                  [0, 0, 0, 5, 5, 5],
                  [0, 0, 0, 5, 5, 5]], dtype=float)
    i, j, score = robust_region(g, np.ones_like(g, dtype=bool))
    assert (i, j) == (1, 4) and score[i, j] == 5.0 and score[1, 1] == 0.0


def test_design_map_grid_lines_and_cells(quick_case):
    """A 4 × 2 placement × frequency map: the grid holds the sweep's DETF per (frequency, placement); each
    row's quarter-wave lines are those of the case at that row's frequency (λ = c/f); the best and robust cells
    lie in the grid at ≥ 75 m."""
    xs, fs = [75.0, 100.0, 125.0, 150.0], [15.0, 20.0]
    m = design_map(quick_case, PLACE, xs, "oscillator.frequency", fs, executor=LocalExecutor(2))
    assert m.detf.shape == (2, 4)
    row = study.sweep(quick_case.with_value("oscillator.frequency", 20.0), PLACE, xs)
    assert np.array_equal(m.detf[1], row.table["detf_N"].to_numpy())
    for line, f in zip(m.lines, fs):
        ref = study.quarter_wave_lines(quick_case.with_value("oscillator.frequency", f), 150.0)
        assert line["peaks_m"] == ref["peaks_m"] and line["wavelength_m"] == pytest.approx(ref["wave_speed_m_s"] / f)
    assert m.best["detf_N"] == m.detf.max() and m.robust["x"] in xs and m.robust["x"] >= 75.0
    f = m.frame()
    assert len(f) == 8 and list(f.columns) == ["x", "y", "detf_N", "detf_err_N"]


def detf_cli(*args):
    return subprocess.run([sys.executable, "-m", "engine", *map(str, args)], capture_output=True, text=True,
                          cwd=REPO, timeout=600)


def test_cli_map_and_uncertainty(tmp_path):
    """docs/cli.md's `detf map` and `detf uncertainty` (shortened runs) exit 0: the map's CSV has a row per
    cell with DETF and its error and the JSON the best cell and robust region; the uncertainty JSON has the
    seed, ordered P10/P50/P90 per placement and a recommendation ≥ 75 m; --seed repeats it exactly."""
    quick = [a for k, v in QUICK.items() for a in ("--set", f"{k}={v}")]
    out = tmp_path / "map.csv"
    r = detf_cli("map", STUDY_CASE, "--x", "oscillator.distance_from_bit=75:125:25", "--y",
                 "oscillator.frequency=15Hz:18Hz:3Hz", *quick, "--out", out)
    assert r.returncode == 0, r.stderr
    grid = pd.read_csv(out)
    assert list(grid.columns) == ["oscillator.distance_from_bit_m", "oscillator.frequency_Hz", "detf_N", "detf_err_N"]
    assert len(grid) == 6
    s = json.loads(r.stdout)
    assert s["best_cell"]["detf_N"] == grid["detf_N"].max()
    assert "oscillator.distance_from_bit_m_range" in s["best_robust_region"] and len(s["quarter_wave"]) == 2
    args = ["uncertainty", STUDY_CASE, "--vary", "hole.friction_open=0.25:0.40", "--vary",
            "oscillator.linear_mass=100:200", "--vary", "drilling.rop_ref=3m/h:12m/h", "--samples", "4", "--param",
            "oscillator.distance_from_bit", "--values", "75:175:50", "--seed", "3", *quick]
    a, b = detf_cli(*args), detf_cli(*args)
    assert a.returncode == 0, a.stderr
    ua = json.loads(a.stdout)
    assert ua == json.loads(b.stdout) and ua["seed"] == 3
    assert ua["vary"]["drilling.rop_ref"] == pytest.approx([3 / 3600, 12 / 3600])
    for row in ua["rows"]:
        assert row["detf_p10_N"] <= row["detf_p50_N"] <= row["detf_p90_N"]
    assert ua["recommendation"]["distance_from_bit_m"] >= 75
    bad = detf_cli("uncertainty", STUDY_CASE, "--vary", "hole.friction_open=0.4", "--param", PLACE,
                   "--values", "75")
    assert bad.returncode == 2 and "KEY=LOW:HIGH" in bad.stderr
