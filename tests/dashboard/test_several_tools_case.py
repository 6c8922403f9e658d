"""A case with several tools in the dashboard (`oscillators: [...]`), driven through the Session and the views as
a user would: open it, pick a tool, edit it, add and remove tools, Run, read the Results and the report.

The study's two-tool case (data/cases/study_two_tools.json) names its survey by file, which an opened case may
not (an uploaded case must not read the server's files): it is opened here as the dashboard's own Save writes
it, the survey inline. Runs are shortened (3 s simulated, 1 s discarded) and the sweeps have few points."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest

from conftest import REPO
from dashboard import exports, tools
from dashboard.app import App
from dashboard.runs.cache import RESULTS
from dashboard.sentences import pm
from engine.case import load_case
from engine.well.string import lay_out

TWO_TOOLS = REPO / "data" / "cases" / "study_two_tools.json"
QUICK = {"numerics.transient": 1.0, "numerics.duration": 3.0}


def two_tool_bytes(**changes) -> bytes:
    """study_two_tools.json as the dashboard's Save writes it (survey inline), with `changes` applied."""
    case = load_case(TWO_TOOLS)
    if changes:
        case = case.with_values(changes)
    return json.dumps(case.document).encode()


def opened(quick: bool = False) -> App:
    app = App()
    assert app.session.load_case_bytes(two_tool_bytes(**(QUICK if quick else {})), "study_two_tools.json"), \
        app.session.alert
    return app


def distances(session) -> list[float]:
    return [o.distance_from_bit for o in session.case.oscillators]


def travel_time(case, lo: float, hi: float) -> float:
    """Seconds a bar wave takes from `lo` to `hi` m from the bit (each segment's sqrt(EA/m) speed)."""
    t = 0.0
    for s in lay_out(case.string, case.bit_depth):
        overlap = max(0.0, min(hi, s.top) - max(lo, s.bottom))
        t += overlap / s.component.wave_speed
    return t


def test_a_case_with_several_tools_opens_and_save_keeps_the_list():
    """Open case: both tools, named in the driller's words in the selector; Save case writes the `oscillators`
    list back, and opening the saved file gives the same case."""
    app = opened()
    s, view = app.session, app.oscillator
    assert distances(s) == [201.0, 276.0]
    assert list(view.tool_select.options) == ["Tool 1 (lower), 201 m from the bit",
                                              "Tool 2 (upper), 276 m from the bit"]
    assert view.tool_select.visible and not view.remove_button.disabled
    s.units = "field"  # the names follow the unit switch
    assert list(view.tool_select.options) == ["Tool 1 (lower), 659.4 ft from the bit",
                                              "Tool 2 (upper), 905.5 ft from the bit"]
    s.units = "si"
    saved = json.loads(s.case_bytes())
    assert "oscillator" not in saved and [t["distance_from_bit"] for t in saved["oscillators"]] == [201.0, 276.0]
    key = s.case.key
    assert s.load_case_bytes(s.case_bytes(), "saved.json"), s.alert
    assert s.case.key == key


def test_the_inputs_edit_the_selected_tool_only():
    """Select tool 2: the boxes show its values and an edit moves it alone; select tool 1: its own values. A
    refused edit names the tools as the driller does ('tool 2'), never the case file's `oscillators[1]`."""
    app = opened()
    s, view = app.session, app.oscillator
    view.tool_select.value = 1
    assert s.tool == 1 and view.distance == 276.0
    assert view.type_text("distance", "300"), s.alert
    assert distances(s) == [201.0, 300.0]
    assert "Tool 2 (upper), 300 m from the bit" in view.tool_select.options
    view.tool_select.value = 0
    assert view.distance == 201.0
    assert view.type_text("force", "25 kN"), s.alert
    assert [o.force_amplitude for o in s.case.oscillators] == [25e3, 20e3]
    view.tool_select.value = 1
    assert not view.type_text("distance", "205")  # inside tool 1 (201-209 m)
    assert "tool 2" in s.alert and "tool 1" in s.alert and "oscillators" not in s.alert, s.alert
    assert distances(s) == [201.0, 300.0] and view.distance == 300.0


def test_the_catalogue_pick_and_the_flow_rate_work_per_tool():
    """A catalogue tool picked for tool 2 is tool 2's (its frequency follows the flow rate, tool 1 keeps its
    15 Hz); a typed frequency on tool 2, then a blank box, gives tool 2's frequency back to the flow rate."""
    app = opened()
    s, view = app.session, app.oscillator
    view.tool_select.value = 1
    view.tool_pick.value = "osc-675"
    assert s.case.tools[1].catalogue == "osc-675" and s.case.tools[0].catalogue is None, s.alert
    follows = s.case.oscillators[1].frequency
    assert follows != 15.0 and s.case.oscillators[0].frequency == 15.0
    assert view.type_text("frequency", "18"), s.alert
    assert s.case.oscillators[1].frequency == 18.0
    assert view.type_text("frequency", ""), s.alert
    assert s.case.oscillators[1].frequency == pytest.approx(follows) and "follows the flow rate" in s.alert
    view.tool_select.value = 0
    assert view.tool_pick.value == "" and view.frequency == 15.0  # tool 1 as it was


def test_add_a_tool_a_quarter_wavelength_up_and_remove_it_back_to_one():
    """From the one-tool study case: Add a tool puts a copy of it where a wave from it arrives a quarter period
    later (to the 0.1 m it is rounded to), selected; Remove this tool gives back the one-tool case exactly."""
    app = App()
    s, view = app.session, app.oscillator
    before = s.case
    assert not view.tool_select.visible and view.remove_button.disabled
    view.add_button.clicks += 1
    assert tools.count(s.case) == 2 and s.tool == 1, s.alert
    low, up = distances(s)
    assert low == before.oscillator.distance_from_bit and up > low + before.oscillator.length
    assert travel_time(s.case, low, up) == pytest.approx(1 / (4 * before.oscillator.frequency),
                                                         abs=0.1 / 4000), (low, up)
    assert view.tool_select.visible and view.distance == up and "Added tool 2" in s.alert
    view.remove_button.clicks += 1
    assert "oscillators" not in s.case.document and s.case.key == before.key, s.alert
    assert not view.tool_select.visible and view.remove_button.disabled
    for n in range(2, 7):  # up to the case's six tools, then a message and nothing added
        assert s.add_tool() and tools.count(s.case) == n, s.alert
    assert not s.add_tool() and tools.count(s.case) == 6 and "at most 6 tools" in s.alert
    assert len(view.tool_select.options) == 6 and list(view.tool_select.options)[-1].startswith("Tool 6 (upper)")


def test_a_placement_sweep_leaves_out_what_puts_the_lowest_tool_over_another():
    """The placement sweep moves the lowest tool (the engine's convention): a distance where it would overlap
    tool 2 (276-284 m) is left out, and the sweep's notes say so."""
    RESULTS.clear()
    app = opened(quick=True)
    app.placement_settings.param.update(start=200.0, stop=280.0, count=5)  # 200, 220, 240, 260, 280
    app.sweep_settings.param.update(count=2)
    assert app.run(blocking=True), app.session.alert
    p = app.session.placement
    assert p.key == "oscillator.distance_from_bit" and list(p.table["value"]) == [200.0, 220.0, 240.0, 260.0]
    assert any("tool 1 at 280 m would overlap another tool" in n for n in p.notes), p.notes


@pytest.fixture(scope="module")
def ran():
    """The two-tool case after one Run (shared by the read-only tests below)."""
    RESULTS.clear()
    app = opened(quick=True)
    app.placement_settings.param.update(start=100.0, stop=250.0, count=4)
    app.sweep_settings.param.update(count=2)
    assert app.run(blocking=True), app.session.alert
    return app


def test_run_shows_the_sets_detf_and_what_each_tool_adds(ran):
    """Results: the DETF of the set against no tool, then a line per tool with what it adds over the set
    without it, the numbers of the session's shares."""
    s = ran.session
    text = ran.results.summary.object
    assert s.shares is not None and len(s.shares.without) == 2
    assert f"DETF of the 2 tools (201 m and 276 m from the bit):** {pm(s.detf.value, s.detf.error, 'force', 'si')}" \
        in text, text
    for i, where in enumerate(("Tool 1 (lower), 201 m", "Tool 2 (upper), 276 m")):
        assert f"{where} from the bit: adds {pm(s.shares.adds(i), s.shares.adds_error(i), 'force', 'si')}" in text


def test_the_report_has_a_row_per_tool_and_names_them_as_the_driller(ran):
    """The report's tool table: one row per tool (distance, MD, force, frequency, pressure drop, what it adds),
    the inputs once per tool, and no `oscillators[i]` anywhere."""
    s = ran.session
    page = exports.report_html(s).decode()
    table = re.search(r"<table class='tools'>(.*?)</table>", page).group(1)
    rows = re.findall(r"<tr><td>(Tool \d[^<]*)</td>(.*?)</tr>", table)
    assert [r[0] for r in rows] == ["Tool 1 (lower)", "Tool 2 (upper)"]
    for i, (_, cells) in enumerate(rows):
        values = re.findall(r"<td>([^<]*)</td>", cells)
        osc = s.case.oscillators[i]
        assert values[1] == f"{osc.distance_from_bit:g}" and values[2] == f"{s.case.bit_depth - osc.distance_from_bit:g}"
        assert values[-1] == pm(s.shares.adds(i), s.shares.adds_error(i), "force", "si")
    assert "Tool 2: Distance from bit" in page
    assert "oscillators[" not in page and "oscillators." not in page


def test_the_string_and_the_profile_mark_every_tool(ran):
    """The string diagram and the static profile (as exported) carry a tool marker for each tool."""
    import holoviews as hv

    s = ran.session
    string = exports.figure("string", s, "matplotlib")
    marks = sorted(v.data for v in string.values() if isinstance(v, hv.VLine))
    assert marks == [201.0, 276.0]
    top = exports.figure("profile", s, "matplotlib").values()[0]
    mds = sorted(v.data for v in top.values() if isinstance(v, hv.VLine) and v.data != s.case.hole.casing_shoe)
    assert mds == sorted(s.case.bit_depth - d for d in (201.0, 276.0))


def test_an_edit_of_a_tool_says_which_tool_made_the_results_stale(ran):
    """Moving tool 2 makes the WOB comparison stale, worded 'Tool 2: Distance from bit 276 m → 300 m'; moving
    the lowest tool keeps the placement sweep (it varies that tool's distance), and puts everything back."""
    s, view = ran.session, ran.oscillator
    view.tool_select.value = 1
    try:
        assert view.type_text("distance", "300"), s.alert
        assert "Tool 2: Distance from bit 276 m → 300 m" in s.stale_changes(), s.stale_changes()
        assert s.is_stale("placement")
        assert view.type_text("distance", "276"), s.alert
        view.tool_select.value = 0
        assert view.type_text("distance", "150"), s.alert
        assert not s.is_stale("placement") and s.is_stale("detf")
    finally:
        view.tool_select.value = 0
        view.type_text("distance", "201")
    assert not s.is_stale("detf")


def test_the_pressure_note_names_each_tool_in_the_mwd_band_as_the_driller():
    """Both tools at 15 Hz inside a 14-16 Hz MWD band: the Oscillator tab's pressure note and the budget's
    warnings name 'tool 1' and 'tool 2', never the case file's `oscillators[i]`."""
    from dashboard import budget

    app = opened()
    s = app.session
    assert s.update({"mwd.pulse_frequency_band": "14:16"}), s.alert
    note = app.operation.pressure_note.object
    warned = budget.warnings(s.case, system="si")
    for text in (note, " ".join(warned)):
        assert "tool 1's pulses" in text and "tool 2's pulses" in text, text
        assert "oscillators" not in text, text


def test_back_to_one_tool_a_run_drops_the_sets_shares():
    """After a Run of two tools, Remove this tool and Run again: the one tool's results stand alone (no shares
    of the old set, nothing called stale)."""
    RESULTS.clear()
    app = opened(quick=True)
    app.placement_settings.param.update(start=100.0, stop=250.0, count=2)
    app.sweep_settings.param.update(count=2)
    s = app.session
    assert app.run(blocking=True) and s.shares is not None, s.alert
    s.select_tool(1)
    assert s.remove_tool(), s.alert
    assert app.run(blocking=True), s.alert
    assert s.shares is None and "shares" not in s.result_cases
    assert s.stale_changes(("detf", "placement", "shares")) == []
    assert "inputs changed" not in app.results.summary.object and "What each tool adds" not in app.results.summary.object


def test_a_parameter_sweep_of_a_tool_input_varies_the_lowest_tool():
    """The Parameter sweep tab's frequency sweep with a stiffness series, on two tools: it runs (the engine
    gets the lowest tool's keys) and the Sweep keeps the inputs' keys, as the plots and exports name them."""
    RESULTS.clear()
    app = opened(quick=True)
    app.sweep_settings.key = "oscillator.frequency"
    app.sweep_settings.param.update(start=12.0, stop=18.0, count=2, series_key="oscillator.shock_tool_stiffness",
                                    series_values="15, 25")
    assert app.run_sweep(blocking=True), app.session.alert
    sweep = app.session.sweep
    assert sweep.key == "oscillator.frequency" and sweep.series_key == "oscillator.shock_tool_stiffness"
    assert sorted(set(sweep.table["value"])) == [12.0, 18.0] and len(sweep.table) == 4
    assert exports.export("sweep", "csv", app.session)  # the export names the inputs by their labels


def test_the_two_tool_study_case_opens_from_the_sidebar():
    """The README's two-tool study case (its survey named by file, which an upload may not) opens from the
    sidebar's 'Study case with two tools': both tools, the tool selector, the name, a fresh message; 'Back to the
    study case' gives the one-tool case again."""
    app = App()
    app.two_tools_button.clicks += 1
    case = app.session.case
    assert len(case.oscillators) == 2 and case.name == load_case(TWO_TOOLS).name
    assert sorted(o.distance_from_bit for o in case.oscillators) == pytest.approx([201.0, 276.0])
    assert len(app.oscillator.tool_select.options) == 2 and app.session.alert_kind == "info"
    app.reset_button.clicks += 1
    assert len(app.session.case.oscillators) == 1 and "oscillators" not in app.session.case.document


def test_design_map_and_uncertainty_run_on_a_case_with_two_tools():
    """The Design map tab's map and uncertainty study on the two-tool case: the lowest tool moves (the engine
    refused the one-tool key beside the list: 'give oscillator or oscillators, not both'), a tool input in
    the uncertainty's list varies each tool, and the summary names them in words, not by the case's keys."""
    app = opened(quick=True)
    d = app.design
    d.x_settings.param.update(start=100.0, stop=180.0, count=3)
    d.y_settings.count = 2
    d.samples = 2
    assert d.run_map(blocking=True), app.session.alert
    assert d.results.design_map is not None and d.results.design_map.x_key == "oscillators.0.distance_from_bit"
    assert d.run_uncertainty(blocking=True), app.session.alert
    u = d.results.uncertainty
    assert u is not None and {"oscillators.0.linear_mass", "oscillators.1.linear_mass"} <= set(u.vary)
    summary = d._summary()
    assert "linear mass of tool 2" in summary and "oscillators" not in summary
