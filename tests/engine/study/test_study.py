"""Study-level pieces: block averaging, baseline sharing, quarter-wave lines, the placement advice."""
import numpy as np
import pytest

from engine import study
from engine.transient import runner

from conftest import short


def test_block_mean_error_of_white_noise():
    """For independent samples the block-averaging standard error equals σ/√n within its own sampling
    uncertainty (20 blocks: relative s.e. of the estimate ≈ 1/√(2·19) ≈ 16 %, so allow 50 %)."""
    rng = np.random.default_rng(7)
    x = rng.normal(5.0, 2.0, 100_000)
    mean, err = runner.block_mean(x, 20)
    assert mean == pytest.approx(5.0, abs=4 * 2.0 / np.sqrt(len(x)))
    assert err == pytest.approx(2.0 / np.sqrt(len(x)), rel=0.5)


def test_block_mean_error_grows_for_correlated_samples():
    """A slowly varying signal: the block error is far larger than the naive σ/√n (which would hide it)."""
    t = np.linspace(0, 10, 100_000)
    x = np.sin(2 * np.pi * 0.35 * t) + np.random.default_rng(1).normal(0, 0.1, t.size)
    _, err = runner.block_mean(x, 10)
    assert err > 10 * x.std() / np.sqrt(x.size)


def test_recommendation_prefers_the_plateau_to_a_sharp_peak():
    """A curve with a sharp peak at 100 m (higher than everything) and a plateau from 250 m: the advice is the
    first point whose whole ±λ/8 (±31 m) neighbourhood lies on the plateau — 275 m, since 250 m has the 20 kN
    point at 225 m within reach — not the peak, and never closer than 75 m."""
    d = np.arange(50.0, 451.0, 25.0)
    detf = np.where(d >= 250, 40e3, 20e3)
    detf[d == 100] = 50e3
    r = study.recommend_placement(d, detf, np.full_like(d, 50.0), wavelength=250.0)
    assert r["distance_m"] == 275.0
    assert "100 m" in r["reason"]


def test_quarter_wave_lines_follow_the_travel_time(study_case):
    """The first peak line is where the wave from the bit has travelled a quarter period: through the 27.4 m of
    5" HWDP (c = sqrt(EA/m) = 4.78 km/s) and then 5" DP (4.48 km/s). Computed here by hand from the library
    figures (EA of the tube, adjusted linear mass), to 0.1 m; dips at half periods."""
    import math

    f = 18.0
    o = study.quarter_wave_lines(study_case.with_value("oscillator.frequency", f), 450.0)
    E = 206.8e9
    area = lambda od, idd: math.pi / 4 * ((od * 0.0254) ** 2 - (idd * 0.0254) ** 2)
    c_hw = math.sqrt(E * area(5, 3) / (49.3 * 1.48816394))
    c_dp = math.sqrt(E * area(5, 4.276) / (23.52 * 1.48816394))
    t_hw = 3 * 9.14 / c_hw

    def distance_at(t):
        return c_hw * t if t <= t_hw else 3 * 9.14 + c_dp * (t - t_hw)

    assert 4700 < c_hw < 4850 and 4400 < c_dp < 4550
    np.testing.assert_allclose(o["peaks_m"][:2], [distance_at(1 / (4 * f)), distance_at(3 / (4 * f))], atol=0.1)
    np.testing.assert_allclose(o["dips_m"][:2], [distance_at(1 / (2 * f)), distance_at(1 / f)], atol=0.1)


def test_recommendation_judges_an_edge_peak_by_both_sides():
    """A peak at 75 m that falls to 10 kN at 50 m is fragile even though 50 m is below the limit: the advice
    is the plateau, not 75 m."""
    d = np.arange(50.0, 451.0, 25.0)
    detf = np.full_like(d, 50e3)
    detf[d == 50] = 10e3
    detf[d == 75] = 60e3
    detf[d == 100] = 55e3
    detf[(d > 100) & (d < 250)] = 30e3
    r = study.recommend_placement(d, detf, np.full_like(d, 50.0), wavelength=250.0)
    assert r["distance_m"] >= 250


def test_placement_sweep_shares_one_baseline(study_case):
    """Sweeping the tool's distance needs one baseline (the string without the tool) for all placements;
    a friction sweep needs one per value. Checked by the runs the sweep reports."""
    case = short(study_case, duration=2.0, transient=1.0)
    assert study.sweep(case, "oscillator.distance_from_bit", [100.0, 200.0, 300.0]).runs == 3 + 1
    assert study.sweep(case, "hole.friction_open", [0.3, 0.4]).runs == 2 + 2


def test_cancel_stops_a_run(study_case):
    """Setting the cancel event stops a run at its next chunk with `Cancelled`."""
    import threading

    ev = threading.Event()
    ev.set()
    with pytest.raises(study.Cancelled):
        study.simulate(study_case, cancel=ev)


def test_snapshots_give_node_fields(study_case):
    """Node fields at chosen times: at t = 0.5 s the tension profile is still close to the static one at the
    surface (the hookload, within 1 %), and velocities are finite everywhere."""
    case = short(study_case, duration=1.0, transient=0.5)
    run = study.simulate(case, snapshot_times=(0.5,))
    snap = run.snapshots[0.5]
    assert len(snap["tension"]) == len(snap["md"]) - 1
    assert snap["tension"][0] == pytest.approx(run.hookload, rel=0.01)
    assert np.all(np.isfinite(snap["velocity"]))


def test_engine_does_not_import_the_dashboard_stack():
    """The engine stays free of panel/holoviews/bokeh (STYLE): importing all of it loads none of them."""
    import subprocess
    import sys

    code = ("import sys, engine.study, engine.cli, engine.readers.surveys, engine.case\n"
            "print(sorted(m for m in ('panel', 'holoviews', 'bokeh') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"


def test_sweeps_in_one_pool_give_each_sweep_its_own_answer(study_case):
    """`study.sweeps` runs several sweeps through one pool of workers (the dashboard's placement and frequency
    sweeps): each Sweep is exactly the one `study.sweep` gives alone (a run's result does not depend on its
    batch), the placement one with its recommendation, and rows stream with the index of their sweep."""
    case = short(study_case, duration=3.0, transient=1.0).with_value("numerics.element_length", 8.0)
    specs = [("oscillator.distance_from_bit", [100.0, 200.0, 300.0], None), ("oscillator.frequency", [12.0, 18.0], None)]
    rows = []
    together = study.sweeps(case, specs, workers=2, on_result=lambda s, row: rows.append((s, row["value"])))
    for (key, values, _), got in zip(specs, together):
        alone = study.sweep(case, key, values, workers=1)
        assert got.key == key and list(got.table["value"]) == values
        assert np.array_equal(got.table["detf_N"].to_numpy(), alone.table["detf_N"].to_numpy())
        assert got.runs == alone.runs and got.simulated_time == pytest.approx(alone.simulated_time)
    assert together[0].recommendation is not None and together[1].recommendation is None
    assert sorted(rows) == sorted([(0, v) for v in specs[0][1]] + [(1, v) for v in specs[1][1]])
