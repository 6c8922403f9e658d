"""`detf simulate` on a case with several tools (`oscillators: [...]`): the set's DETF, and what each tool
adds over the set without it, in the JSON and on stderr, in the output units; a bad item refused by name."""
import json

import pytest

from conftest import STUDY_CASE
from support.cli import detf

FT = 0.3048
KLBF = 4448.2216152605


def two_tool_case(tmp_path, **upper):
    """The study case with its tool as oscillators[0] and a second one (450 m, 180° out of phase, or
    `upper`), 4 s fixed runs; the survey file resolved from the shipped case's folder."""
    doc = json.loads(STUDY_CASE.read_text())
    tool = doc.pop("oscillator")
    doc["oscillators"] = [tool, dict(tool, **({"distance_from_bit": 450, "phase": 180} | upper))]
    doc["survey"]["file"] = str(STUDY_CASE.parent / doc["survey"]["file"])
    doc["numerics"] = dict(doc.get("numerics", {}), duration=4, transient=2)
    path = tmp_path / "two.json"
    path.write_text(json.dumps(doc))
    return path


def test_simulate_reports_the_set_and_what_each_tool_adds(tmp_path):
    """Field units: the set's DETF (detf_klbf), and per tool its place (ft), phase (deg) and what it adds
    (klbf) = the set's mean WOB − the mean WOB of the set without it; stderr says the same in words."""
    r = detf("simulate", two_tool_case(tmp_path), "--units", "field")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    tools = out["tools"]
    assert [t["label"] for t in tools] == ["oscillators[0]", "oscillators[1]"]
    assert tools[1]["distance_from_bit_ft"] == pytest.approx(450 / FT)
    assert tools[1]["phase_deg"] == pytest.approx(180.0)
    for t in tools:
        assert t["adds_klbf"] == pytest.approx(out["mean_wob_with_tool_klbf"] - t["mean_wob_without_it_klbf"])
        assert 0 < t["adds_klbf"] < out["detf_klbf"] and t["adds_err_klbf"] > 0
    assert out["distance_from_bit_ft"] == pytest.approx(201 / FT)  # the lowest tool's placement
    assert f"DETF of the set of 2 tools against no tool: {out['detf_klbf']:.2f}" in r.stderr
    assert f"oscillators[1] at 1476 ft from the bit adds {tools[1]['adds_klbf']:.2f}" in r.stderr


def test_a_one_tool_case_prints_no_shares(tmp_path):
    """The `oscillator` form's output is as before: no `tools` block, no extra runs."""
    doc = json.loads(STUDY_CASE.read_text())
    doc["survey"]["file"] = str(STUDY_CASE.parent / doc["survey"]["file"])
    doc["numerics"] = dict(doc.get("numerics", {}), duration=3, transient=2)
    path = tmp_path / "one.json"
    path.write_text(json.dumps(doc))
    r = detf("simulate", path)
    assert r.returncode == 0, r.stderr
    assert "tools" not in json.loads(r.stdout) and "the set without" not in r.stderr


def test_overlapping_tools_are_refused_naming_the_item(tmp_path):
    r = detf("simulate", two_tool_case(tmp_path, distance_from_bit=205))
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1].startswith("detf: error: oscillators[1].distance_from_bit: 205 m "
                                                         "puts the tool inside oscillators[0]")
