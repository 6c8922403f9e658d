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
from engine.transient.steppers import warm_fields

PLACE = "oscillator.distance_from_bit"
PLACEMENTS = [75.0, 125.0, 175.0, 225.0, 275.0, 325.0]


@pytest.fixture(scope="module")
def case():
    return load_case(STUDY_CASE).with_values({"numerics.element_length": 8.0, "oscillator.frequency": 18.0,
                                              "oscillator.force_amplitude": 26e3})


def test_warm_fields_carry_the_pilots_tensions_and_velocities(case):
    """Mapped onto a run with the tool elsewhere (another mesh), each element carries the pilot's tension at
    its middle and each node the pilot's velocity at its MD; onto the pilot's own model, its own fields."""
    pilot = setup.build_model(case.with_value(PLACE, 100.0), True)
    other = setup.build_model(case.with_value(PLACE, 300.0), True)
    rng = np.random.default_rng(1)
    u = pilot.u0 + 1e-4 * np.cumsum(rng.standard_normal(pilot.n_nodes))
    v = 0.01 * rng.standard_normal(pilot.n_nodes)
    state = np.array([12.5, 1.0, u[-1] + 1e-5, 0.0])
    u0, v0, s0 = warm_fields(pilot, u, v, state, pilot)
    assert np.allclose(u0, u, rtol=0, atol=1e-12) and np.array_equal(v0, v)
    u1, v1, s1 = warm_fields(pilot, u, v, state, other)
    mid = lambda m: 0.5 * (m.md[1:] + m.md[:-1])  # noqa: E731
    assert np.allclose(other.k * np.diff(u1), np.interp(mid(other), mid(pilot), pilot.k * np.diff(u)),
                       rtol=1e-9, atol=1e-6)
    assert np.allclose(v1, np.interp(other.md, pilot.md, v))
    assert s1[0] == 12.5 and s1[2] - u1[-1] == pytest.approx(1e-5)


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
