"""Several tools in one string in the case file (`oscillators: [...]`): what is accepted, what the Case holds
(`oscillator` is the lowest tool, `oscillators` every tool in the file's order), and what is refused, by name."""
import copy
import math

import pytest

from engine.case import parse_case
from engine.errors import InputError


def two_tools(study_case, upper=None, **lower):
    """The study case's document with its tool as `oscillators[0]` (changed by `lower`) and a second one
    (`upper`: changes to a copy of it, default 400 m from the bit)."""
    doc = copy.deepcopy(study_case.document)
    tool = doc.pop("oscillator")
    doc["oscillators"] = [dict(tool, **lower), dict(tool, **(upper or {"distance_from_bit": 400.0}))]
    return doc


def refusal(doc) -> InputError:
    with pytest.raises(InputError) as exc:
        parse_case(doc)
    return exc.value


def test_a_list_of_tools_gives_every_tool_and_the_lowest_as_the_oscillator(study_case):
    """Listed upper tool first: `oscillators` keeps the file's order, `oscillator` and `tool` are the lowest
    (what every one-tool path reads), phase is degrees in the file and rad inside (90° = π/2), default 0."""
    doc = two_tools(study_case, upper={"distance_from_bit": 201.0}, distance_from_bit=450.0, phase=90)
    case = parse_case(doc)
    assert [o.distance_from_bit for o in case.oscillators] == [450.0, 201.0]
    assert case.oscillator is case.oscillators[1] and case.tool is case.tools[1]
    assert case.oscillators[0].phase == pytest.approx(math.pi / 2)
    assert case.oscillators[1].phase == 0.0
    assert case.document["oscillators"][0]["phase"] == 90.0  # the document keeps degrees
    assert [case.tool_label(i) for i in range(2)] == ["oscillators[0]", "oscillators[1]"]
    assert parse_case(case.document).oscillators == case.oscillators  # the normalised document round-trips
    # A dotted key reaches an item of the list (what --set and sweeps use).
    moved = case.with_value("oscillators.1.distance_from_bit", "300 m")
    assert moved.oscillators[1].distance_from_bit == 300.0 and moved.oscillator.distance_from_bit == 300.0


def test_one_catalogue_tool_repeated_takes_the_flow_for_each(study_case):
    """A catalogue tool listed twice with its own distance: both follow mud.flow_rate (same frequency, same
    force), each has its own ToolSettings; the out-of-range warning of the shared flow is said once."""
    tool = {"catalogue": "osc-675"}
    doc = copy.deepcopy(study_case.document)
    doc.pop("oscillator")
    doc["oscillators"] = [dict(tool, distance_from_bit=201.0), dict(tool, distance_from_bit=500.0)]
    doc["mud"] = dict(doc["mud"], flow_rate=0.1)  # beyond the tool's range: a warning
    case = parse_case(doc)
    a, b = case.oscillators
    assert a.frequency == b.frequency and a.force_amplitude == b.force_amplitude > 0
    assert len(case.tools) == 2 and case.tools[1].catalogue == "osc-675"
    flow_warnings = [n for n in case.notes if "outside the tool's flow range" in n]
    assert len(flow_warnings) == 1


@pytest.mark.parametrize("change, key, words", [
    ({"distance_from_bit": 205.0}, "oscillators[1].distance_from_bit", "tools must not overlap"),
    ({"distance_from_bit": 5000.0}, "oscillators[1].distance_from_bit", "above surface"),
    ({"catalogue": "no-such-tool"}, "oscillators[1].catalogue", "not in data/tools.json"),
    ({"frequency": None}, "oscillators[1].frequency", "missing required key"),
    ({"od": 0.3}, "oscillators[1].od", "does not fit"),
    ({"phase": "1 kN"}, "oscillators[1].phase", ""),
    ({"colour": "red"}, "oscillators[1].colour", "unknown key"),
])
def test_a_bad_tool_is_refused_naming_its_item(study_case, change, key, words):
    """Each refusal names the item of the list and the key (the message starts with it; InputError.key and
    .row carry it for the dashboard)."""
    upper = {"distance_from_bit": 400.0, **change}
    exc = refusal(two_tools(study_case, upper=upper))
    assert str(exc).startswith(key + ":"), str(exc)
    assert words in str(exc)
    assert exc.key == key and exc.row == 1


def test_touching_tools_are_allowed_and_overlapping_ones_are_not(study_case):
    """The 8 m tool at 201 m ends at 209 m: a second one from 209 m touches it (allowed), from 208.9 m it
    overlaps (refused). The overlap is found whatever order the list gives."""
    assert len(parse_case(two_tools(study_case, upper={"distance_from_bit": 209.0})).oscillators) == 2
    exc = refusal(two_tools(study_case, upper={"distance_from_bit": 201.0}, distance_from_bit=208.9))
    assert str(exc).startswith("oscillators[0].distance_from_bit: 208.9 m puts the tool inside oscillators[1]")


def test_both_forms_or_an_empty_list_are_refused(study_case):
    doc = two_tools(study_case)
    doc["oscillator"] = doc["oscillators"][0]
    assert str(refusal(doc)).startswith("oscillators: give oscillator (one tool) or oscillators")
    doc = two_tools(study_case)
    doc["oscillators"] = []
    assert str(refusal(doc)).startswith("oscillators: expected a list of 1 to")
    doc["oscillators"] = {"distance_from_bit": 201.0}
    assert str(refusal(doc)).startswith("oscillators: expected a list")
