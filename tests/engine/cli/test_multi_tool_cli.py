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


def test_map_of_a_pair_over_the_lower_tools_place_and_the_spacing(tmp_path):
    """`detf map --x oscillators.0.distance_from_bit=... --y spacing=...` (2 × 2 cells, 4 s runs): one row per
    cell, the best and robust cells, the spacing lines (¼λ ≈ 75 m, ½λ ≈ 149 m up to 300 m of spacing at
    15 Hz: the 5" DP's λ ≈ 299 m) and the lower tool's own quarter-wave lines; a wrong --x is refused."""
    case = two_tool_case(tmp_path)
    r = detf("map", case, "--x", "oscillators.0.distance_from_bit=100,200", "--y", "spacing=100m,300m")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["x"] == "oscillators.0.distance_from_bit" and out["y"] == "spacing" and out["cells"] == 4
    assert sorted((row["oscillators.0.distance_from_bit_m"], row["spacing_m"]) for row in out["rows"]) == \
        [(100, 100), (100, 300), (200, 100), (200, 300)]
    lines = out["spacing_lines"]
    assert lines["quarter_wave_m"] == pytest.approx([74.7, 224.2], abs=0.5)
    assert lines["half_wave_m"] == pytest.approx([149.5, 299.0], abs=0.5)
    assert out["quarter_wave"][0]["peaks_m"]
    bad = detf("map", case, "--x", "oscillators.1.distance_from_bit=100,200", "--y", "spacing=100,300")
    assert bad.returncode == 2 and "a spacing map's x axis is the lower tool's distance, " \
        "oscillators.0.distance_from_bit" in bad.stderr
