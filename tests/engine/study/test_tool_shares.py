"""What each of several tools adds over the set without it (`study.tool_shares`), and the DETF of the set."""
import copy

import pytest

from engine import study
from engine.case import parse_case


def with_tools(case, *more):
    """`case` with its tool as `oscillators[0]` and `more` items after it."""
    doc = copy.deepcopy(case.document)
    doc["oscillators"] = [doc.pop("oscillator"), *more]
    return parse_case(doc)


def inert_tool(case, distance):
    """A 'tool' that is only the pipe it replaces: no force, the pipe's OD, ID, linear mass and E, and a
    shock-tool spring as stiff as 4 m of that pipe (EA / 4 m); placed `distance` m from the bit."""
    pipe = case.string[1]  # the 5" DP from 27 m to 2276 m above the bit
    assert pipe.name == "5in DP"
    return {"distance_from_bit": distance, "force_amplitude": 0.0, "frequency": 15.0,
            "shock_tool_stiffness": pipe.axial_stiffness / 4.0, "length": 8.0, "shock_tool_length": 4.0,
            "od": pipe.od, "id": pipe.id, "linear_mass": pipe.linear_mass, "youngs_modulus": pipe.youngs_modulus}


@pytest.fixture(scope="module")
def short_study(study_case):
    return study_case.with_values({"numerics.duration": 4.0, "numerics.transient": 2.0})


def test_an_inert_second_tool_adds_nothing_and_the_real_one_adds_the_detf(short_study):
    """The study tool at 201 m plus an inert stand-in at 1000 m (module helper: the pipe itself, as a tool).
    The run without the stand-in has nodes where its ends were, so it is the set's model to rounding:
    the stand-in adds < 0.01 N (measured 8e-9 N). The run without the real tool is the baseline's string
    with the stand-in in it: the real tool adds the set's DETF to 1e-4 (the baseline has no nodes at the
    stand-in; measured 0.02 N of 38.35 kN), and the one-tool DETF is the set's to the same 1e-4 (0.08 N)."""
    case = with_tools(short_study, inert_tool(short_study, 1000.0))
    d = study.detf(case)
    shares = study.tool_shares(case, d.tool, d.baseline)
    assert shares.labels == ("oscillators[0]", "oscillators[1]")
    assert abs(shares.adds(1)) < 0.01
    assert shares.adds(0) == pytest.approx(d.value, rel=1e-4)
    assert d.value == pytest.approx(study.detf(short_study).value, rel=1e-4)
    assert shares.adds_error(0) > 0


def test_one_tool_adds_its_detf_without_more_runs(short_study):
    """With one tool the set without it is the baseline: no run is made, and what it adds is the DETF."""
    d = study.detf(short_study)
    shares = study.tool_shares(short_study, d.tool, d.baseline)
    assert shares.without == (d.baseline,) and shares.adds(0) == d.value and shares.labels == ("oscillator",)


def test_the_set_without_a_tool_keeps_the_sets_mesh(short_study):
    """A 30 Hz second tool sets the set's mesh (λ/80 at 30 Hz, half the 15 Hz tool's); the case without it
    keeps that element length (pinned in its numerics), so what the tool adds is not a change of mesh."""
    upper = dict(short_study.document["oscillator"], distance_from_bit=600.0, frequency=30.0)
    case = with_tools(short_study, upper)
    h = study.element_length(case)[0]
    assert h == pytest.approx(0.5 * study.element_length(short_study)[0])
    reduced = study.without_tool_case(case, 1)
    assert len(reduced.oscillators) == 1 and reduced.oscillator.frequency == 15.0
    assert study.element_length(reduced)[0] == h


def test_a_placement_sweep_of_the_lowest_tool_gets_the_lines_and_the_recommendation(short_study):
    """With two tools (the lower listed second), a sweep of the lower tool's distance (`placement_key`:
    oscillators.1.distance_from_bit) is a placement sweep: quarter-wave lines and a recommendation (never
    closer than the 75 m limit); a sweep of the upper tool's is a plain parameter sweep."""
    upper = dict(short_study.document["oscillator"], distance_from_bit=450.0)
    doc = copy.deepcopy(short_study.document)
    doc["oscillators"] = [upper, doc.pop("oscillator")]
    case = parse_case(doc)
    assert study.placement_key(case) == "oscillators.1.distance_from_bit"
    assert study.placement_key(short_study) == "oscillator.distance_from_bit"
    s = study.sweep(case, "oscillators.1.distance_from_bit", [50.0, 100.0, 150.0, 200.0])
    assert s.overlay["peaks_m"] and s.recommendation["distance_m"] in (100.0, 150.0)
    other = study.sweep(case, "oscillators.0.distance_from_bit", [400.0, 500.0])
    assert other.overlay is None and other.recommendation is None
