"""Warm starts (`engine.transient.runner`): in a batch, one tool run of a case (the pilot) settles from the static
state and the others of that case but for the tool's place start from its settled tension and velocity
fields, mapped onto their own meshes, and say so. The tests fail if the warm start is removed: the warm
sweep simulates fewer seconds than the same sweep started cold, within the accuracy the defaults promise."""
import numpy as np
import pytest

from conftest import STUDY_CASE
from engine import study
from engine.case import load_case
from engine.transient import runner, setup
from engine.transient.steppers import settled_state, warm_from_state

PLACE = "oscillator.distance_from_bit"
PLACEMENTS = [75.0, 125.0, 175.0, 225.0, 275.0, 325.0]


@pytest.fixture(scope="module")
def case():
    return load_case(STUDY_CASE).with_values({"numerics.element_length": 8.0, "oscillator.frequency": 18.0,
                                              "oscillator.force_amplitude": 26e3})


def test_warm_start_carries_the_pilots_shift_at_the_same_distance_from_the_tool(case):
    """Mapped onto a run with the tool elsewhere (another mesh), each element carries its own static tension
    plus the pilot's shift from its static tension at the same distance from the tool, and each node the
    pilot's velocity there; onto the pilot's own model, the pilot's own fields. The run starts at time 0 with
    its tool's phase advanced by ω × the pilot's time (the forcing carries on), the pilot's gap to the hole
    bottom kept."""
    pilot_case, other_case = case.with_value(PLACE, 100.0), case.with_value(PLACE, 300.0)
    pilot = runner.planned_model(pilot_case, True)[0]  # (the time step whole steps per sample, as runs have)
    other = runner.planned_model(other_case, True)[0]
    rng = np.random.default_rng(1)
    u = pilot.u0 + 1e-4 * np.cumsum(rng.standard_normal(pilot.n_nodes))
    v = 0.01 * rng.standard_normal(pilot.n_nodes)
    state = np.array([12.5, 1.0, u[-1] + 1e-5, 0.0])
    tool_p, tool_o = setup.tool_md(pilot_case)[1], setup.tool_md(other_case)[1]
    settled = settled_state(pilot, pilot.u0, u, v, state, tool_p)
    u0, v0, s0, phases = warm_from_state(settled, pilot, tool_p)
    assert np.allclose(u0, u, rtol=0, atol=1e-12) and np.array_equal(v0, v)
    u1, v1, s1, phases1 = warm_from_state(settled, other, tool_o)
    mid = lambda m: 0.5 * (m.md[1:] + m.md[:-1])  # noqa: E731
    offset = tool_o - tool_p
    shift = pilot.k * np.diff(u) - pilot.k * np.diff(pilot.u0)
    assert np.allclose(other.k * np.diff(u1), other.k * np.diff(other.u0)
                       + np.interp(mid(other) - offset, mid(pilot), shift), rtol=1e-9, atol=1e-6)
    assert np.allclose(v1, np.interp(other.md - offset, pilot.md, v))
    assert u1[0] - other.u0[0] == pytest.approx(u[0] - pilot.u0[0])
    assert s1[0] == 0.0 and s1[1] == 1.0 and s1[2] - u1[-1] == pytest.approx(1e-5)
    assert np.allclose(np.sin(phases1), np.sin(other.tool_omegas * 12.5 + other.tool_phases))
    # Another frequency: no warm start.
    assert warm_from_state(settled, runner.planned_model(other_case.with_value("oscillator.frequency", 15.0),
                                                         True)[0], tool_o) is None


def test_a_sweep_warm_starts_from_its_pilot(case, monkeypatch):
    """One worker, six placements: the first settles from rest, the other five are warm started (their
    notes say so) and the sweep simulates fewer seconds than started cold, every DETF within 1 % or 0.3 kN
    of the cold sweep's."""
    warm = study.sweep(case, PLACE, PLACEMENTS, workers=1)
    monkeypatch.setattr(runner, "WARM_MIN_RUNS", 10 ** 9)  # no pilots: every run from its static state
    cold = study.sweep(case, PLACE, PLACEMENTS, workers=1)
    notes = [n for n in warm.notes if n.startswith("warm started")]
    assert len(notes) == 1 and "MD" in notes[0]  # (one sentence, repeated notes are merged)
    assert not any(n.startswith("warm started") for n in cold.notes)
    assert warm.simulated_time < cold.simulated_time
    w, c = warm.table["detf_N"].to_numpy(), cold.table["detf_N"].to_numpy()
    assert np.all(np.abs(w - c) <= np.maximum(0.01 * np.abs(c), 300.0))


def test_the_pilot_is_the_run_with_the_tool_farthest_from_the_bit(case):
    """Of a batch's runs of one case, the one with the tool farthest from the bit settles from rest and the
    others start from its state (their notes name its tool's MD), whatever the order of the requests."""
    order = [125.0, 325.0, 225.0]
    runs = runner.run_batch([runner.RunRequest(case.with_value(PLACE, d).document, True) for d in order])
    warm = [any(n.startswith("warm started") for n in r.notes) for r in runs]
    assert warm == [True, False, True]
    pilot_md = setup.tool_md(case.with_value(PLACE, 325.0))[1]
    assert all(f"tool at MD {pilot_md:.0f} m" in " ".join(r.notes) for r, w in zip(runs, warm) if w)


def test_runs_joining_together_keep_their_own_time_step(case):
    """Two cases whose time steps differ (another tool mass: 8 and 7 steps per sample) in one batch, their
    pilots settling at the same check: each case's warm-started runs step with their own time step, so every
    run is what it is in a batch of its own case alone (an uncertainty study's samples share batches; stepped
    with the other case's time step, runs were off by up to 13 kN)."""
    sets = [[case.with_values({"oscillator.linear_mass": mass, PLACE: d}) for d in (125.0, 225.0, 325.0)]
            for mass in (80.0, 150.0)]
    assert len({runner.planned_model(c, True)[1] for s in sets for c in s}) == 2  # (the time steps differ)
    alone = [runner.run_batch([runner.RunRequest(c.document, True) for c in s]) for s in sets]
    assert alone[0][2].duration == alone[1][2].duration  # the pilots (325 m) settle at the same check
    together = runner.run_batch([runner.RunRequest(c.document, True) for s in sets for c in s])
    for got, want in zip(together, alone[0] + alone[1]):
        assert got.mean_wob == pytest.approx(want.mean_wob, rel=1e-12)
        assert got.duration == want.duration
