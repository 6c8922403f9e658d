"""The tool as the rig runs it: flow rate sets frequency and force, catalogue tools, the mean
pump-open force, static vs kinetic friction, the DETF basis, and where the gain comes from."""
import numpy as np
import pytest

from engine import study
from engine.well import hydraulics
from engine.case import parse_case
from engine.errors import InputError

from conftest import deep, short, straight_case

HYD = {"flow_rate_ref": "500 gpm", "frequency_ref": "16 Hz", "pressure_drop_ref": "500 psi",
       "density_ref": "10 ppg", "pump_open_area": "0.0129 m^2", "flow_rate_min": "400 gpm", "flow_rate_max": "650 gpm"}


def hydraulic_case(study_case, **changes):
    """The study case with its frequency and force taken from a hydraulics block instead."""
    doc = deep(study_case.document)
    for k in ("frequency", "force_amplitude"):
        doc["oscillator"].pop(k)
    doc["oscillator"]["hydraulics"] = dict(HYD)
    case = parse_case(doc)
    return case.with_values(changes) if changes else case


def test_flow_sets_frequency_linearly_and_force_quadratically(study_case):
    """f = f_ref Q/Q_ref and F = ½ Δp_ref (ρ/ρ_ref)(Q/Q_ref)² A_po: 1.4 × the flow gives 1.4 × the frequency and
    1.96 × the force (to round-off), and doubling the mud density doubles the force, not the frequency."""
    a = hydraulic_case(study_case, **{"mud.flow_rate": 0.025})
    b = a.with_value("mud.flow_rate", 0.035)
    assert b.oscillator.frequency / a.oscillator.frequency == pytest.approx(1.4, rel=1e-12)
    assert b.oscillator.force_amplitude / a.oscillator.force_amplitude == pytest.approx(1.96, rel=1e-12)
    heavy = a.with_value("mud.density", 2 * a.mud.density)
    assert heavy.oscillator.force_amplitude == pytest.approx(2 * a.oscillator.force_amplitude, rel=1e-12)
    assert heavy.oscillator.frequency == a.oscillator.frequency
    # The reference point itself: at Q_ref and ρ_ref the data-sheet figures come back.
    h = a.tool
    ref = a.with_values({"mud.flow_rate": "500 gpm", "mud.density": "10 ppg"})
    assert ref.oscillator.frequency == pytest.approx(16.0, rel=1e-12)
    assert ref.tool.pressure_drop == pytest.approx(500 * 6894.757, rel=1e-6)
    assert ref.oscillator.force_amplitude == pytest.approx(0.5 * 500 * 6894.757 * 0.0129, rel=1e-6)
    assert "hydraulics" in h.sources["frequency"] and "hydraulics" in h.sources["force_amplitude"]


def test_explicit_frequency_and_force_win_over_hydraulics(study_case):
    """Given values override the hydraulic model, and the summary says so; the pulse is still reported."""
    c = hydraulic_case(study_case, **{"oscillator.frequency": 18.0, "oscillator.force_amplitude": 26e3})
    assert c.oscillator.frequency == 18.0 and c.oscillator.force_amplitude == 26e3
    assert c.tool.sources["frequency"] == "case file" and c.tool.sources["force_amplitude"] == "case file"
    assert c.tool.pressure_drop > 0
    # ... and removing the explicit value returns to the derived one.
    back = c.with_value("oscillator.frequency", "none")
    assert back.oscillator.frequency == pytest.approx(16.0 * 0.030 / (500 * 3.785411784e-3 / 60), rel=1e-9)


def test_flow_outside_the_tool_range_is_a_warning_naming_the_range(study_case):
    c = hydraulic_case(study_case, **{"mud.flow_rate": 0.015})
    assert any("outside the tool's flow range 25.2–41.0 L/s" in n for n in c.notes)
    assert not any("outside" in n for n in hydraulic_case(study_case).notes)


def test_frequency_needs_a_value_or_hydraulics(study_case):
    doc = deep(study_case.document)
    doc["oscillator"].pop("frequency")
    with pytest.raises(InputError, match="oscillator.frequency: missing required key"):
        parse_case(doc)
    doc["oscillator"]["catalogue"] = "no-such-tool"
    with pytest.raises(InputError, match="oscillator.catalogue: 'no-such-tool' is not in data/tools.json"):
        parse_case(doc)


def test_catalogue_tool_supplies_geometry_and_hydraulics_with_sources(study_case):
    """A catalogue reference fills what the case leaves out (geometry, spring, hydraulics) and names itself as
    the source; its geometry is no longer reported as an assumed default (its missing mean pressure drop is). Every catalogue figure has a source text."""
    doc = deep(study_case.document)
    for k in ("frequency", "force_amplitude", "shock_tool_stiffness"):
        doc["oscillator"].pop(k)
    doc["oscillator"]["catalogue"] = "osc-675"
    c = parse_case(doc)
    assert c.oscillator.od == pytest.approx(0.172) and c.oscillator.shock_tool_stiffness == 2e7
    assert c.tool.sources["linear_mass"].startswith("catalogue:")
    assert not any("oscillator.linear_mass not given" in n for n in c.notes)
    assert any("mean pressure drop not given: assumed ½" in n for n in c.notes)  # the catalogue has none
    assert c.oscillator.frequency == pytest.approx(16 * 0.030 / (500 * 3.785411784e-3 / 60), rel=1e-9)
    for key, rec in hydraulics.load_catalogue().items():
        for field in ("od", "id", "length", "shock_tool_length", "mass", "flow_rate_ref", "frequency_ref",
                      "pressure_drop_ref", "shock_tool_stiffness", "pump_open_area"):
            assert rec["sources"].get(field), (key, field)
    assert hydraulics.tools_for_hole(0.2159) == ["osc-675"]  # 8½" hole: the 6¾" tool only


def test_assumed_tool_geometry_is_reported_every_time(study_case, tmp_path):
    """The study case gives no tool geometry: the defaults are reported on load, after an edit and after a
    save and reload (the saved document keeps only what the user gave)."""
    from engine.case import load_case, save_case

    def assumed(case):
        return any("oscillator.linear_mass not given: assumed 150" in n for n in case.notes)

    assert assumed(study_case)
    edited = study_case.with_value("oscillator.frequency", 18.0)
    assert assumed(edited)
    save_case(edited, tmp_path / "c.json")
    assert assumed(load_case(tmp_path / "c.json"))


def test_pump_open_force_is_a_static_pair_across_the_shock_tool(study_case):
    """Δp_mean·A_po acts down on the shock tool's lower end and up on its top: in the static soft-string state
    the tension inside the shock tool exceeds the tension just below it by exactly F_po, and in the lumped
    model's static state the shock-tool element carries F_po more than without the force; the hookload and the
    tension outside the tool are unchanged (an internal pair). The model's loads carry the pair too."""
    c = hydraulic_case(study_case)
    f = c.tool.pump_open_force
    assert f == pytest.approx(c.tool.mean_pressure_drop * 0.0129, rel=1e-12) and f > 5e3
    off = c.with_value("oscillator.hydraulics.pump_open_force", False)
    assert off.tool.pump_open_force == 0.0
    td, td0 = study.torque_drag(c), study.torque_drag(off)
    osc = c.oscillator
    md_low = c.bit_depth - osc.pulser_distance
    i = int(np.argmin(np.abs(td.md - md_low)))
    jump = td.tension[i] - td.tension[i + 1]  # across the shock tool's lower end (grid point i holds the value above)
    jump0 = td0.tension[i] - td0.tension[i + 1]
    assert jump - jump0 == pytest.approx(f, rel=1e-9)
    assert td.hookload == pytest.approx(td0.hookload, abs=1e-6 * f)
    m, m0 = study.build_model(c), study.build_model(off)
    j = int(np.argmin(np.abs(m.md - (c.bit_depth - osc.distance_from_bit - osc.length))))  # shock tool's top
    assert m.tension0[j] - m0.tension0[j] == pytest.approx(f, rel=1e-9)
    assert m.hookload == pytest.approx(m0.hookload, abs=1e-6 * f)
    assert m.load[j + 1] - m0.load[j + 1] == pytest.approx(f) and m.load[j] - m0.load[j] == pytest.approx(-f)
    assert m.pump_open_force == f


def _stiction_model(ratio_static):
    """An unstretched straight string whose every node carries 1.2 × its kinetic friction capacity, off bottom."""
    from dataclasses import replace

    case = straight_case(mu=0.3, fixed_bit=False)
    m = study.build_model(case, with_tool=False)
    fric = np.full_like(m.fric, 500.0)
    return replace(m, fric=fric, fric_static=ratio_static * fric, load=1.2 * fric, u0=np.zeros_like(m.u0))


@pytest.mark.parametrize("ratio,moves", [(1.0, True), (1.5, False)])
def test_static_friction_holds_a_string_that_kinetic_friction_would_let_slide(ratio, moves):
    """Each node is loaded to 1.2 × μ_k's capacity from rest. With μ_s = μ_k it slides (every node moves);
    with μ_s = 1.5 μ_k it holds, not by a single bit of a float, over 2000 steps: a node at rest is tested
    against μ_s, the bit too (it is off bottom: a free node with friction)."""
    from support.kernels import initial_state, run_kernel

    m = _stiction_model(ratio)
    u, v, state = initial_state(m)
    state[1], state[2] = 0.0, 10.0
    run_kernel(m, u, v, state, 2000)
    if moves:
        assert np.all(v > 0)
    else:
        assert np.max(np.abs(u)) == 0.0 and np.max(np.abs(v)) == 0.0


def test_static_friction_ratio_reaches_the_model_and_the_numpy_twin(study_case):
    """hole.static_friction_ratio scales the capacity of nodes at rest (Model.fric_static); the kernel and its
    NumPy twin agree step by step with μ_s = 1.3 μ_k on the study case with the tool running (stick-slip)."""
    from support.kernels import kernel_and_twin

    c = study_case.with_value("hole.static_friction_ratio", 1.3)
    m = study.build_model(c)
    np.testing.assert_allclose(m.fric_static, 1.3 * m.fric, rtol=1e-15)
    u, v, ur, vr, wob_k, wob_r = kernel_and_twin(m)
    assert np.max(np.abs(v - vr)) <= 1e-9 * (np.max(np.abs(vr)) + 1e-12)
    np.testing.assert_allclose(wob_k, wob_r, rtol=1e-9, atol=1e-6)
    assert np.any(vr == 0.0) and np.any(vr != 0.0)  # some nodes stuck, some slid: both branches ran
    with pytest.raises(InputError, match="hole.static_friction_ratio"):
        study_case.with_value("hole.static_friction_ratio", 0.8)


@pytest.fixture(scope="module")
def both_bases(study_case):
    c = short(study_case, duration=20.0, transient=5.0)
    base = study.simulate(c, with_tool=False, diagnostics=True)
    on_wob = study.detf(c, baseline=base, diagnostics=True)
    on_hook = study.detf(c.with_value("study.detf_basis", "hookload"), baseline=base, diagnostics=True)
    return c, on_wob, on_hook


def test_detf_bases(both_bases):
    """'static_wob': each run starts from the static state at the target WOB (its own hookload). 'hookload':
    the tool run keeps the baseline's hookload, so its static WOB is lower by the tool's own static penalty
    (extra weight and wall friction) and so is the DETF; the baseline is the same run for both."""
    c, on_wob, on_hook = both_bases
    assert on_wob.tool.static_wob == pytest.approx(c.drilling.wob)
    assert on_hook.tool.hookload == pytest.approx(on_hook.baseline.hookload, abs=1.0)
    assert on_hook.tool.static_wob < c.drilling.wob - 1e3
    assert on_wob.value - on_hook.value > 1e3
    assert study.baseline_key(c) == study.baseline_key(c.with_value("study.detf_basis", "hookload"))


def test_friction_release_integral_equals_the_detf(both_bases):
    """The mean force balance of each run closes exactly (bookkeeping, 1e-6 of the WOB), and the physical
    statement: on the 'hookload' basis the friction released along the string integrates to the DETF within
    its error bar (the rest — the tool's weight along the hole in the lateral, mud drag, the pulser's mean —
    is tens of newtons); on 'static_wob' the driller's extra slack-off (the hookload change) adds to it."""
    _, on_wob, on_hook = both_bases
    for d in (on_wob, on_hook):
        for r in (d.tool, d.baseline):
            assert r.friction.balance() == pytest.approx(r.mean_wob, rel=1e-6)
        g = study.friction_release(d)
        assert g.budget["balance_N"] == pytest.approx(d.value, rel=1e-6)
        assert g.released.max() > 50.0  # N/m: near the tool the wall friction (~100 N/m) is largely freed
        assert g.sliding_tool.max() <= 1.0 and g.sliding_baseline.min() >= 0.0
    g = study.friction_release(on_hook)
    assert abs(g.budget["released_total_N"] - on_hook.value) <= 2 * on_hook.error + 50.0
    g = study.friction_release(on_wob)
    assert abs(g.budget["released_total_N"] - g.budget["hookload_change_N"] - on_wob.value) <= 2 * on_wob.error + 50.0


def test_diagnostics_runs_are_accuracy_controlled_and_still_close(study_case):
    """Without numerics.duration the friction diagnostics come from accuracy-controlled runs too (they were
    fixed at max_duration, 120 s each, 4x the work of the DETF the dashboard shows): the runs stop where the
    plain DETF's do, the force balance of each still closes exactly over the averaged window (which starts at a
    check point), the friction budget closes on the DETF, and the DETF keeps its numerical-error estimate."""
    case = study_case.with_value("numerics.element_length", 8.0)
    plain = study.detf(case)
    d = study.detf(case, diagnostics=True)
    for r, p in ((d.tool, plain.tool), (d.baseline, plain.baseline)):
        assert r.duration == p.duration < case.numerics.max_duration
        assert r.friction.balance() == pytest.approx(r.mean_wob, rel=1e-6)
        assert abs(r.mean_wob - p.mean_wob) <= 2 * p.mean_wob_err  # the window starts at most a check later
    assert study.friction_release(d).budget["balance_N"] == pytest.approx(d.value, rel=1e-6)
    assert np.isfinite(d.numerical_error)


def test_placement_in_the_drillers_words(study_case):
    """At 201 m the tool's lower end sits on the connection above joint 22 (3 HWDP + 19 DP of 9.14 m = 201.08 m),
    in the lateral (90°), MD 4134 − 201 = 3933 m."""
    p = study.placement_words(study_case)
    assert p["joints_below"] == 22 and p["md_m"] == pytest.approx(3933.0)
    assert p["inclination_deg"] == pytest.approx(90.0, abs=0.5)
    assert "joint 22" in p["text"] and "3 × 5in HWDP + 19 × 5in DP" in p["text"]
