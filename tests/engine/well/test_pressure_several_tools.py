"""The pressure budget and the MWD's checks read every tool of `case.oscillators`, not only the lowest: each
tool's mean drop is a term of its own, each tool takes its place in the bore and the annulus, the flow-rate
window is the range every tool accepts, and each tool's frequency and placement are checked against the MWD."""
import copy

import pytest

from engine.case import parse_case
from engine.well import mwd, pressure


def two_tools(study_case, lower=None, upper=None, **doc_changes):
    """The study case's document with its tool as oscillators[0] (at 201 m, changed by `lower`) and the same
    tool again as oscillators[1] (default 276 m from the bit, changed by `upper`)."""
    doc = copy.deepcopy(study_case.document)
    tool = doc.pop("oscillator")
    doc["oscillators"] = [dict(tool, **(lower or {})), dict(tool, **dict({"distance_from_bit": 276.0}, **(upper or {})))]
    doc.update(doc_changes)
    return parse_case(doc)


def tool_terms(b):
    return [t for t in b.terms if t.kind == "tool"]


def test_two_identical_tools_pay_twice_one_tools_drop(study_case):
    """The same tool twice: two tool terms, each equal to the one-tool case's, so the tools' part is exactly
    twice one tool's; the labels name each tool by the case file's name and place."""
    one = pressure.budget(study_case)
    two = pressure.budget(two_tools(study_case))
    (single,) = tool_terms(one)
    pair = tool_terms(two)
    assert len(pair) == 2
    assert [t.pressure for t in pair] == pytest.approx([single.pressure, single.pressure], rel=1e-12)
    assert two.by_kind()["tool"] == pytest.approx(2 * one.by_kind()["tool"], rel=1e-12)
    assert [t.label for t in pair] == ["oscillators[0] at 201 m (mean drop)", "oscillators[1] at 276 m (mean drop)"]
    assert single.label == "oscillator (mean drop)"  # the one-tool form keeps its label


def test_every_tool_takes_its_place_in_the_bore_and_the_annulus(study_case):
    """The second tool replaces its 8 m of pipe: the bore sections are 8 m shorter in all than with one tool,
    and the annulus has a pulser and a shock-tool section for each tool (the tool's OD, not the pipe's)."""
    one = pressure.budget(study_case)
    two = pressure.budget(two_tools(study_case))
    bore = lambda b: sum(t.length for t in b.terms if t.kind == "bore")  # noqa: E731
    length = study_case.oscillator.length
    assert bore(one) - bore(two) == pytest.approx(length, abs=1e-9)
    around = lambda b: [t for t in b.terms if t.kind == "annulus" and "oscillator" in t.label]  # noqa: E731
    assert len(around(one)) == 2 and len(around(two)) == 4
    assert sum(t.length for t in around(two)) == pytest.approx(2 * length, abs=1e-9)


def test_the_flow_window_is_the_range_every_tool_accepts(study_case):
    """Two catalogue tools (6¾ in: 400-650 gpm), the upper with its own maximum 500 gpm: the window's top is
    the lower of the two maxima and says it comes from the tools' maxima; listed the other way round, the same."""
    gpm = 3.785411784e-3 / 60.0
    tool = {"catalogue": "osc-675"}
    narrow = dict(tool, distance_from_bit=300.0, hydraulics={"flow_rate_max": 500 * gpm})
    for items in ([dict(tool, distance_from_bit=201.0), narrow], [narrow, dict(tool, distance_from_bit=201.0)]):
        doc = copy.deepcopy(study_case.document)
        doc.pop("oscillator")
        doc["oscillators"] = items
        win = pressure.flow_window(parse_case(doc))
        assert win["tool_min"] == pytest.approx(400 * gpm, rel=1e-9)
        assert win["tool_max"] == pytest.approx(500 * gpm, rel=1e-9)
        assert win["high"] == pytest.approx(500 * gpm, rel=1e-9)
        assert win["limits"]["high"] == "the lowest of the tools' maximum flows"


def test_each_tools_frequency_is_checked_against_the_mwd_band(study_case):
    """The upper tool at 12 Hz, the lower at 15 Hz: a 11-13 Hz band names only oscillators[1]; a band at the
    lower tool's third harmonic (45 Hz) names only oscillators[0]; a band holding both names both."""
    case = two_tools(study_case, upper={"frequency": 12.0})
    only_upper = mwd.mwd_warnings(case.with_value("mwd.pulse_frequency_band", [11, 13]))
    assert len(only_upper) == 1 and only_upper[0].startswith("oscillators[1]'s pulses at 12 Hz")
    third = mwd.mwd_warnings(case.with_value("mwd.pulse_frequency_band", [44, 46]))
    assert len(third) == 1 and third[0].startswith("oscillators[0]'s pulses at 45 Hz (harmonic 3)")
    both = mwd.mwd_warnings(case.with_value("mwd.pulse_frequency_band", [11, 16]))
    assert [w.split("'s")[0] for w in both] == ["oscillators[0]", "oscillators[1]"]


def test_each_tools_placement_is_checked(study_case):
    """Placement limit 250 m: the lower tool (201 m) is inside it, the upper (276 m) is not; 300 m: both are.
    An MWD at 250 m from the bit: the lower tool is below it."""
    case = two_tools(study_case)
    assert mwd.mwd_warnings(case) == []
    at_250 = mwd.mwd_warnings(case.with_value("mwd.placement_limit", "250 m"))
    assert len(at_250) == 1 and at_250[0].startswith("oscillators[0].distance_from_bit 201 m is closer")
    at_300 = mwd.mwd_warnings(case.with_value("mwd.placement_limit", "300 m"))
    assert [w.split(".")[0] for w in at_300] == ["oscillators[0]", "oscillators[1]"]
    below = mwd.mwd_warnings(case.with_value("mwd.distance_from_bit", "250 m"))
    assert len(below) == 1 and "oscillators[0].distance_from_bit 201 m puts the tool at or below the MWD" in below[0]


def test_frequencies_that_follow_the_flow_scale_with_it(study_case):
    """A catalogue tool's frequency follows the flow (f = f_ref Q/Q_ref): at twice the flow it is twice the
    case's; the study's tool with a given 15 Hz stays at 15 Hz."""
    doc = copy.deepcopy(study_case.document)
    fixed = doc.pop("oscillator")
    doc["oscillators"] = [dict(fixed), {"catalogue": "osc-675", "distance_from_bit": 300.0}]
    case = parse_case(doc)
    f0 = mwd.tool_frequencies(case)
    f2 = mwd.tool_frequencies(case, 2 * case.mud.flow_rate)
    assert f0[0] == f2[0] == 15.0
    assert f2[1] == pytest.approx(2 * f0[1], rel=1e-12)
