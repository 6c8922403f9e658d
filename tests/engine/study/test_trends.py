"""Rung 6 of the validation ladder: the study's trends (SPEC, "What the study found"), on the shipped case.

Runs of 30 s averaged after 10 s (DETF block errors ~0.03 kN). Sweeps use both cores. Where our model
departs from the study's words, the test states what the model shows and the docstring says how it
differs (see docs/model.md, "Physics notes").
"""
import numpy as np
import pytest

from engine import study

from conftest import short


@pytest.fixture(scope="module")
def case(study_case):
    # 2 m elements: the mesh these trends (and the physics notes in docs/model.md) were established on. The default
    # mesh is now chosen per frequency (λ/80); on it the 4e7 N/m frequency curve is flat within ~60 N over
    # 18–25 Hz and its argmax flips between 18 and 25 Hz on a 5 N difference (below the ~30 N sampling error).
    return short(study_case, duration=30.0, transient=10.0, **{"numerics.element_length": 2.0})


@pytest.fixture(scope="module")
def placement_case(case):
    """The study's placement settings: 26 kN, 18 Hz."""
    return case.with_values({"oscillator.force_amplitude": 26e3, "oscillator.frequency": 18.0})


def curve(result, series=None):
    t = result.table if series is None else result.table[result.table["series"] == series]
    return t["value"].to_numpy(), t["detf_N"].to_numpy()


def test_1_detf_rises_with_open_hole_friction_then_levels_off(case):
    """Trend 1: μ_open 0.15 -> 0.45 with μ_cased = μ_open − 0.1. DETF rises over 0.15–0.30, and the change over
    0.30–0.45 is less than a third of that rise (levels off)."""
    mus = [0.15, 0.20, 0.25, 0.30, 0.35, 0.40, 0.45]
    d = [study.detf(case.with_values({"hole.friction_open": m, "hole.friction_cased": m - 0.1})).value for m in mus]
    rise = d[3] - d[0]
    assert rise > 0 and np.all(np.diff(d[:4]) > 0)
    assert abs(d[6] - d[3]) < rise / 3


def test_2_detf_rises_quickly_then_slowly_with_force(case):
    """Trend 2: force 5–40 kN. DETF increases with force throughout, and the slope falls as force grows beyond
    10 kN (each later slope below the one before, the last below 70 % of the steepest). Below ~5 kN the
    model shows a threshold — too little force to break the wall friction near the tool — see docs/model.md."""
    forces = [5e3, 10e3, 20e3, 30e3, 40e3]
    f, d = curve(study.sweep(case, "oscillator.force_amplitude", forces))
    slopes = np.diff(d) / np.diff(f)
    assert np.all(slopes > 0)
    assert np.all(np.diff(slopes[1:]) < 0)
    assert slopes[-1] < 0.7 * slopes.max()


def test_3_detf_falls_almost_linearly_with_rop(case, placement_case):
    """Trend 3: ROP_ref 2–15 m/h. DETF falls monotonically and a straight line explains > 95 % of its variance;
    on the placement curve a higher ROP shifts every point down while the shape stays (correlation > 0.98)."""
    rops = np.array([2.0, 4.0, 6.5, 9.0, 12.0, 15.0]) / 3600
    r, d = curve(study.sweep(case, "drilling.rop_ref", list(rops)))
    assert np.all(np.diff(d) < 0)
    fit = np.polyval(np.polyfit(r, d, 1), r)
    assert 1 - np.sum((d - fit) ** 2) / np.sum((d - d.mean()) ** 2) > 0.95
    res = study.sweep(placement_case, "oscillator.distance_from_bit", list(np.arange(75.0, 451.0, 25.0)),
                      series=("drilling.rop_ref", [4 / 3600, 9 / 3600]))
    _, slow = curve(res, 4 / 3600)
    _, fast = curve(res, 9 / 3600)
    assert np.all(fast < slow)
    assert np.corrcoef(slow, fast)[0, 1] > 0.98


def test_4_critical_shock_tool_stiffness(case):
    """Trend 4: stiffness 2.5e6–1e8 N/m. DETF rises sharply up to a critical stiffness between 0.5e7 and 3e7
    N/m; beyond 2e7 it changes by less than half of that rise. (The study says "little beyond"; our model
    declines gently past its maximum, ~10 % by 1e8 — docs/model.md.)"""
    ks = [2.5e6, 5e6, 1e7, 2e7, 4e7, 1e8]
    k, d = curve(study.sweep(case, "oscillator.shock_tool_stiffness", ks))
    critical = k[np.argmax(d)]
    assert 0.5e7 <= critical <= 3e7
    rise = d.max() - d[0]
    assert rise > 0.15 * d.max()
    assert np.max(np.abs(d[k >= 2e7] - d[k == 2e7])) < rise / 2


def test_5_optimal_frequency_and_stiffness_shifts_it(case):
    """Trend 5: frequency 8–30 Hz for 2e7 and 4e7 N/m. With 2e7 N/m there is an interior optimum, DETF
    declining above it; the optimum lies at 15–25 Hz (the study: 15–20 Hz; ours sits just below the
    pulser-on-shock-spring resonance, which depends on the unpublished tool mass — docs/model.md); the stiffer tool
    moves the optimum to a higher frequency."""
    freqs = [8.0, 10.0, 12.0, 15.0, 18.0, 20.0, 22.0, 25.0, 30.0]
    res = study.sweep(case, "oscillator.frequency", freqs, series=("oscillator.shock_tool_stiffness", [2e7, 4e7]))
    f, soft = curve(res, 2e7)
    _, stiff = curve(res, 4e7)
    best = int(np.argmax(soft))
    assert 0 < best < len(f) - 1
    assert 15.0 <= f[best] <= 25.0
    assert soft[-1] < soft[best] - 5 * res.table["detf_err_N"].max()
    assert f[int(np.argmax(stiff))] > f[best]


def test_6_placement_pattern(placement_case):
    """Trend 6: placement 40–450 m every 10 m (26 kN, 18 Hz). A local maximum near the bit (50–110 m), a
    minimum at 110–160 m at least 25 % below it, and a steady plateau over 250–350 m (range within 5 % of its
    mean) at least 30 % above the minimum. With a 4e7 N/m shock tool, 155 m beats 128 m (the study's example).
    (The study's plateau is higher than its near-bit peak; ours is ~8 % lower — docs/model.md.)"""
    distances = list(np.arange(40.0, 451.0, 10.0)) + [128.0, 155.0]
    res = study.sweep(placement_case, "oscillator.distance_from_bit", sorted(distances),
                      series=("oscillator.shock_tool_stiffness", [2e7, 4e7]))
    x, d = curve(res, 2e7)
    near = (x >= 50) & (x <= 110)
    mid = (x >= 110) & (x <= 160)
    plateau = (x >= 250) & (x <= 350)
    i_max = np.flatnonzero(near)[np.argmax(d[near])]
    assert 0 < i_max < len(x) - 1 and d[i_max] > d[i_max - 1] and d[i_max] > d[i_max + 1]
    d_min = d[mid].min()
    assert d_min < 0.75 * d[i_max]
    assert np.ptp(d[plateau]) < 0.05 * d[plateau].mean()
    assert d[plateau].mean() > 1.3 * d_min
    x4, d4 = curve(res, 4e7)
    assert d4[x4 == 155.0][0] > d4[x4 == 128.0][0]


def test_fixed_bit_overestimates_detf(case):
    """A fixed-bit boundary (no ROP, bit glued) overestimates DETF compared with the moving bit (SPEC)."""
    moving = study.detf(case).value
    fixed = study.detf(case.with_value("numerics.bit_model", "fixed")).value
    assert fixed > moving
