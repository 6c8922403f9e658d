"""Rungs 3–4 of the validation ladder: the axial kernel against exact answers, and its NumPy twin.

The bar: a vertical 1000 m string of 5 in drill pipe (tests/conftest.py), frictionless, undamped, bit fixed,
constant hookload on top — a fixed–free bar for perturbations. Its wave speed is c = sqrt(EA/m).
"""
import math

import numpy as np
import pytest

from engine import study
from engine.transient import dynamics


from conftest import short, straight_case
from support.kernels import NO_ACC, initial_state, kernel_and_twin, run_kernel  # noqa: F401


def wave_speed(case):
    c = case.string[0]
    return math.sqrt(c.axial_stiffness / c.linear_mass)


@pytest.mark.parametrize("variant", ["study", "pump_open", "contact_update", "fixed_bit"])
def test_kernel_matches_numpy_reference_step(study_case, variant):
    """The compiled kernel and the readable NumPy step give the same u, v and WOB after 300 steps of the study
    case with the oscillator running (stick-slip, rock law and all), to 1e-9 relative: both do the same
    arithmetic; only operation order may differ."""
    changes = {"pump_open": {"oscillator.force_model": "pump_open"},
               "contact_update": {"numerics.contact_update": True},
               "fixed_bit": {"numerics.bit_model": "fixed"}}.get(variant, {})
    case = study_case.with_values(changes) if changes else study_case
    m = study.build_model(case, with_tool=True)
    u, v, ur, vr, wob_k, wob_r = kernel_and_twin(m)
    scale = np.max(np.abs(ur - m.u0)) + 1e-12
    assert np.max(np.abs(u - ur)) <= 1e-9 * scale
    assert np.max(np.abs(v - vr)) <= 1e-9 * (np.max(np.abs(vr)) + 1e-12)
    np.testing.assert_allclose(wob_k, wob_r, rtol=1e-9, atol=1e-6)
    assert np.max(np.abs(vr)) > 0  # the test exercised motion, not a string at rest


def test_wave_arrives_at_d_over_c():
    """A pulser 500 m above a fixed bit starts at t = 0: the bit force stays at its static value until the
    wave has travelled 500 m, then changes. Arrival (first change > 1 % of the amplitude) at d/c within 2 %
    (the front's threshold crossing lags by ~0.01/ω; the lumped chain's precursor ahead of the front stays
    below 1e-4 of the amplitude before 0.9 d/c)."""
    case = straight_case()
    m = study.build_model(case, with_tool=True)
    u, v, state = initial_state(m)
    wob, _, _ = run_kernel(m, u, v, state, int(0.3 / m.dt))
    t = (np.arange(len(wob)) + 1) * m.dt
    moved = np.flatnonzero(np.abs(wob - m.wob) > 0.01 * case.oscillator.force_amplitude)
    d = m.md[-1] - m.md[m.osc_node]
    expected = d / wave_speed(case)
    assert t[moved[0]] == pytest.approx(expected, rel=0.02)
    # Ahead of the front only the lumped chain's dispersive precursor, far below the 1 % threshold.
    assert np.all(np.abs(wob[t < 0.9 * expected] - m.wob) < 1e-4 * case.oscillator.force_amplitude)


def test_fixed_free_natural_frequencies():
    """Released from a uniform pre-stretch, the fixed–free bar rings at f_n = (2n − 1) c / 4L. The surface
    velocity's spectrum over 40 s peaks at the first three within 0.5 % (peak located by parabolic
    interpolation; the lumped chain's dispersion error at 2 m elements is < 1e-4 for these modes)."""
    case = straight_case()
    m = study.build_model(case, with_tool=False)
    u, v, state = initial_state(m)
    u += 1e-3 * (m.md / m.md[-1])  # an extra uniform strain, fixed at the bit
    u -= u[-1] - m.u0[-1]
    n = int(40.0 / 0.002)
    steps = max(1, round(0.002 / m.dt))
    _, _, vtop = run_kernel(m, u, v, state, n, steps)
    spec = np.abs(np.fft.rfft(vtop * np.hanning(n)))
    freqs = np.fft.rfftfreq(n, steps * m.dt)
    L, c = m.md[-1], wave_speed(case)
    for mode in (1, 2, 3):
        f_exact = (2 * mode - 1) * c / (4 * L)
        band = (freqs > f_exact * 0.8) & (freqs < f_exact * 1.2)
        j = np.flatnonzero(band)[np.argmax(spec[band])]
        y0, y1, y2 = np.log(spec[j - 1:j + 2])
        f_peak = freqs[j] + 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2) * (freqs[1] - freqs[0])
        assert f_peak == pytest.approx(f_exact, rel=0.005)


def test_energy_is_conserved_without_friction_and_damping():
    """Undamped, frictionless, bit fixed, constant loads: leapfrog conserves E = ½ Σ m v⁻v⁺ + ½ Σ k Δu² − Σ f u
    (velocities at the half steps either side) to round-off — checked over 20 000 steps of a ringing bar with
    the pulser silent, drift < 1e-7 of the oscillation energy."""
    case = straight_case(damping=0.0).with_values({"oscillator.force_amplitude": 0.0})
    m = study.build_model(case, with_tool=True)
    u, v, state = initial_state(m)
    u += 1e-3 * (m.md / m.md[-1])
    u -= u[-1] - m.u0[-1]

    def potential(u):
        return 0.5 * np.sum(m.k * np.diff(u) ** 2) - np.sum(m.load * u)

    energies = []
    v_prev = v.copy()
    for step in range(20000):
        u_before = u.copy()
        run_kernel(m, u, v, state, 1)
        if step > 0:
            energies.append(0.5 * np.sum(m.mass * v_prev * v) + potential(u_before))
        v_prev = v.copy()
    energies = np.array(energies)
    swing = 0.5 * np.sum(m.mass * v_prev**2) + potential(u) - potential(m.u0)
    assert np.ptp(energies) < 1e-7 * abs(swing) + 1e-9


def test_no_tool_run_settles_to_static_sliding_state(study_case):
    """Rung 4: without the oscillator the study case, started at rest from the static slack-off state, slides:
    mean WOB after the start-up equals the target 60 kN within 0.5 %, and the bit drills at the rock law's
    ROP = C (WOB − WOB_th) = 5.96 m/h within 0.5 %."""
    case = short(study_case, duration=20.0, transient=10.0)
    run = study.simulate(case, with_tool=False)
    assert run.mean_wob == pytest.approx(60e3, rel=0.005)
    assert run.rop == pytest.approx(case.drilling.c_rop * (60e3 - 5e3), rel=0.005)


@pytest.mark.slow
def test_surface_feed_averages_to_the_rop(study_case):
    """Over 50 s the surface feeds the string at the bit's ROP within 2 %: the string's length is bounded.
    (The feed itself swings ±20 % with a ~15 s period — the upper string's friction-limited slow mode — so a
    window much shorter than that period would not show it.)"""
    run = study.simulate(short(study_case, duration=60.0, transient=10.0), with_tool=False)
    keep = run.time > 10.0
    assert np.mean(run.top_velocity[keep]) == pytest.approx(run.rop, rel=0.02)


def test_discrete_hookload_matches_soft_string(study_case):
    """The lumped model's static state (friction at its limit on every node) and the continuous soft-string
    slack-off solution give the same hookload to 0.1 % (tributary integration of the same w_c profile)."""
    for with_tool in (False, True):
        m = study.build_model(study_case, with_tool=with_tool)
        td = study.torque_drag(study_case, "slackoff", with_tool=with_tool)
        assert m.hookload == pytest.approx(td.hookload, rel=1e-3)


@pytest.mark.parametrize("ratio,moves", [(0.6, False), (1.2, True)])
def test_stiction_holds_below_breakout_and_slips_above(ratio, moves):
    """Exact Coulomb friction: every node of an unstretched string carries a net load of `ratio` × its friction
    capacity, the bit is off bottom. At 0.6 nothing moves, not by a single bit of a float, over 2000 steps (a
    regularised law would creep); at 1.2 every node slides."""
    from dataclasses import replace

    m = study.build_model(straight_case(mu=0.3, fixed_bit=False), with_tool=False)
    fric = np.full_like(m.fric, 500.0)
    m2 = replace(m, fric=fric, fric_static=fric, load=ratio * fric, u0=np.zeros_like(m.u0))
    u, v, state = initial_state(m2)
    state[1], state[2] = 0.0, 10.0  # off bottom, hole bottom far below
    run_kernel(m2, u, v, state, 2000)
    if moves:
        assert np.all(v > 0)
    else:
        assert np.max(np.abs(u)) == 0.0 and np.max(np.abs(v)) == 0.0


BIT = dict(m=100.0, dt=1e-3, fric=200.0, damp_c=0.0, wob_th=5e3, inv_c_rop=3.3e7)


@pytest.mark.parametrize("force,expected_v,expected_wob,on_bottom", [
    # Drilling: m v = p − dt (WOB_th + J) − dt v / C  =>  v = dt (F − WOB_th − J) / (m + dt / C), WOB = WOB_th + v/C.
    (60e3, 1e-3 * (60e3 - 5e3 - 200.0) / (100.0 + 1e-3 * 3.3e7), None, 1.0),
    # Held still: the force (3 kN) is below WOB_th + J: v = 0 and the bit takes it all (WOB = 3 kN).
    (3e3, 0.0, 3e3, 1.0),
    # Held still at the threshold: 5.1 kN = WOB_th + 100 N, within friction: WOB = WOB_th.
    (5.1e3, 0.0, 5e3, 1.0),
    # Pulled back with 1 kN: friction (200 N) cannot hold it; it lifts off, WOB = 0, v = −dt (1000 − 200)/m.
    (-1e3, -1e-3 * (1e3 - 200.0) / 100.0, 0.0, 0.0),
    # Pulled back with 150 N: friction holds it; WOB = 0, still on bottom.
    (-150.0, 0.0, 0.0, 1.0),
])
def test_bit_law_cases_by_hand(force, expected_v, expected_wob, on_bottom):
    """The set-valued rock law with friction, solved by hand for each branch, from rest on bottom."""
    b = BIT
    v_trial = b["dt"] * force / b["m"]
    v, wob, ob = dynamics.bit_update(v_trial, b["m"], b["dt"], b["fric"], b["damp_c"], b["wob_th"], b["inv_c_rop"],
                                     1.0, False)
    assert v == pytest.approx(expected_v, rel=1e-12, abs=1e-15)
    if expected_wob is None:
        expected_wob = b["wob_th"] + v * b["inv_c_rop"]
    assert wob == pytest.approx(expected_wob, rel=1e-12, abs=1e-9)
    assert ob == on_bottom


def test_bit_landing_impulse_counts_in_the_wob():
    """A bit falling onto the hole bottom at v0 stops within the step (plastic impact): that step's WOB is the
    impulse m v0 / Δt, so ∫ WOB dt over the landing equals the momentum the bit brought. A free bit node
    (no springs, loads or friction) checks it by hand."""
    from dataclasses import replace

    m = study.build_model(straight_case(fixed_bit=False), with_tool=False)
    z = np.zeros_like(m.fric)
    m2 = replace(m, k=np.zeros_like(m.k), load=z, fric=z, damp_c=z)
    u, v, state = initial_state(m2)
    v0 = 0.5
    v[-1] = v0
    state[1], state[2] = 0.0, u[-1] + 0.5 * v0 * m2.dt  # off bottom, half a step above it
    wob, vbit, _ = run_kernel(m2, u, v, state, 3)
    assert wob[0] * m2.dt == pytest.approx(m2.mass[-1] * v0, rel=1e-12)
    assert vbit[0] == 0.0 and state[1] == 1.0
    assert u[-1] == state[2]


def test_mesh_refuses_to_underresolve_the_wavelength(study_case):
    """A 50 m element cannot carry an 18 Hz wave (λ ≈ 250 m needs ≥ 20 points): the mesh is refined to λ/20
    and a note says so."""
    case = study_case.with_values({"numerics.element_length": 50.0, "oscillator.frequency": 18.0})
    m = study.build_model(case, with_tool=True)
    assert any("refined" in n for n in m.notes)
    assert np.max(np.diff(m.md)) <= 250 / 20 * 1.05


def test_time_step_respects_cfl_and_the_shock_tool(study_case):
    """Δt ≤ Δs/c for the pipe elements, and the model stays stable with a very stiff shock tool (Gershgorin
    bound covers every spring): a 1e11 N/m tool still gives finite output."""
    m = study.build_model(study_case, with_tool=True)
    c = study_case.string[1].wave_speed
    assert m.dt <= m.element_length / c
    stiff = short(study_case, duration=1.0, transient=0.5, **{"oscillator.shock_tool_stiffness": 1e11})
    run = study.simulate(stiff, with_tool=True)
    assert np.all(np.isfinite(run.wob))


def test_runs_without_jit():
    """NUMBA_DISABLE_JIT=1 (plain Python kernels, for debugging) still runs a short simulation."""
    import subprocess
    import sys

    from conftest import REPO

    code = ("from engine.case import load_case; from engine import study\n"
            "c = load_case('data/cases/study.json').with_values({'numerics.element_length': 50.0, "
            "'numerics.duration': 0.02, 'numerics.transient': 0.01, 'numerics.sample_interval': 0.0005, "
            "'numerics.blocks': 2})\n"
            "r = study.simulate(c); print(r.mean_wob)\n")
    env = {**__import__("os").environ, "NUMBA_DISABLE_JIT": "1"}
    r = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert float(r.stdout.strip()) > 0
