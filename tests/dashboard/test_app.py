"""Dashboard components without a browser: build the app, set parameters, trigger runs, assert on state.

The real engine runs (no mocks), on the study case shortened to 3 s of simulated time with 1 s discarded,
and with few sweep points, so each run takes a second or two. Physics is not judged here (the engine's
tests do that): these tests check that the dashboard asks the engine the right questions, shows the
answers in the right units, and keeps its state when the user makes a mistake.
"""
from __future__ import annotations

import io
import json
import re
import time
import xml.etree.ElementTree as ET
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from conftest import DATA
from dashboard import exports
from dashboard import units as U
from dashboard.plots.results import placement, sweep_curve, wob_series
from dashboard.plots.style import decimate
from dashboard.plots.well import section_azimuth
from dashboard.runs.cache import RESULTS
from dashboard.runs.jobs import Job, detf_job, sweeps_job
from dashboard.app import App
from dashboard.state import QUANTITIES
from engine.case import parse_case
from engine.readers.tables import MAX_SURVEY_BYTES
from engine.units import SYSTEMS, UNITS

SURVEYS = DATA / "surveys"
DASH_DATA = DATA / "dashboard"
QUICK = {"numerics.transient": 1.0, "numerics.duration": 3.0}
GOOD_SURVEYS = ["mwd_contractor_m.csv", "compass_survey_report_ft.csv", "gyro_units_row.tsv",
                "semicolon_decimal_comma.csv", "survey_title_block.xlsx", "survey_whitespace.txt", "survey_las20.las"]


def quick_app() -> App:
    """The app on the study case, with short runs and few sweep points (4 placements, 3 frequencies)."""
    app = App()
    assert app.session.update(QUICK), app.session.alert
    app.placement_settings.param.update(start=75.0, stop=300.0, count=4)
    app.sweep_settings.key = "oscillator.frequency"  # choosing a key resets the range: set the range after
    app.sweep_settings.param.update(start=12.0, stop=20.0, count=3)
    return app


@pytest.fixture
def app():
    RESULTS.clear()
    return quick_app()


@pytest.fixture(scope="module")
def ran_app():
    """An app after one Run (shared by the read-only tests below)."""
    RESULTS.clear()
    a = quick_app()
    assert a.run(blocking=True)
    assert a.runner.status.startswith("Done"), a.runner.status
    return a


# ------------------------------------------------------------------------------------------ building, units
def test_app_builds_on_the_study_case_ready_to_run():
    """The app opens on the shipped study case: its trajectory, static profile and a template exist, with no
    results and no error message yet."""
    a = App()
    template = a.template()
    assert template is not None
    s = a.session
    assert "Study well" in s.case.name
    assert s.trajectory.md[-1] == pytest.approx(4434.0)
    assert s.profile.hookload > 0
    assert s.detf is None and s.placement is None and s.alert == ""
    assert a.oscillator.distance == pytest.approx(201.0)
    assert a.runner.status.startswith("Ready")


def test_unit_switch_converts_the_display_and_keeps_the_case_si(app):
    """Switching to field units shows 201 m as 659.4 ft and 20 kN as 4.5 klbf, relabels the inputs,
    and leaves the case (SI) untouched; editing in field units stores SI."""
    key = app.session.case.key
    app.session.units = "field"
    assert app.oscillator.distance == pytest.approx(201 / 0.3048)
    assert app.oscillator.force == pytest.approx(20.0 * 0.224809, rel=1e-5)
    assert "(ft)" in app.oscillator.param.distance.label
    assert "(ppg)" in app.operation.param.mud_density.label
    assert app.session.case.key == key
    app.oscillator.distance = 500.0  # ft
    assert app.session.case.oscillator.distance_from_bit == pytest.approx(152.4)
    app.session.units = "si"
    assert app.oscillator.distance == pytest.approx(152.4)


def test_display_factors_round_trip():
    """Every display unit converts to SI and back exactly (to 1e-12), and the known factors hold."""
    for dim in UNITS:
        for system in SYSTEMS:
            assert U.from_display(U.to_display(123.456, dim, system), dim, system) == pytest.approx(123.456, rel=1e-10)
    assert U.factor("length", "field") == pytest.approx(1 / 0.3048)
    assert U.factor("density", "field") == pytest.approx(1 / 119.826, rel=1e-4)  # ppg
    assert U.factor("dls", "si") == pytest.approx(np.degrees(1) * 30)


def test_edit_is_applied_in_si_and_a_bad_value_keeps_the_case(app):
    """26 kN typed in the force box becomes 26000 N in the case. A placement beyond the string (30 km) is
    refused with the engine's message naming the key, the case is kept and the box snaps back."""
    app.oscillator.force = 26.0
    assert app.session.case.oscillator.force_amplitude == pytest.approx(26000.0)
    key = app.session.case.key
    app.oscillator.distance = 30000.0
    assert app.session.case.key == key
    assert app.session.alert_kind == "danger"
    assert "Distance from bit" in app.session.alert and "oscillator." not in app.session.alert
    assert app.oscillator.distance == pytest.approx(201.0)


def test_transient_longer_than_duration_is_refused(app):
    """The engine's cross-check (transient < duration) reaches the user as a message; nothing changes."""
    app.operation.transient = 10.0
    assert "Start-up discarded" in app.session.alert
    assert app.session.case.numerics.transient == pytest.approx(1.0)
    assert app.operation.transient == pytest.approx(1.0)


# ------------------------------------------------------------------------------------------ runs
def test_run_produces_all_four_plot_families(ran_app):
    """One Run gives the WOB comparison, the placement sweep (with overlay and recommendation) and the
    parameter sweep; with the static profile, all four plot families have data."""
    s = ran_app.session
    assert s.detf is not None and np.isfinite(s.detf.value)
    assert len(s.detf.tool.time) == 600  # 3 s at 5 ms
    assert list(s.placement.table["value"]) == pytest.approx([75.0, 150.0, 225.0, 300.0])
    assert s.placement.recommendation["distance_m"] >= 75.0
    assert s.placement.overlay["peaks_m"]
    assert list(s.sweep.table["value"]) == pytest.approx([12.0, 16.0, 20.0])
    assert s.profile.md.size > 100
    wob = wob_series(s.detf, "si", transient=1.0)
    curves = [el for el in wob if type(el).__name__ == "Curve"]
    assert {c.label for c in curves} == {"with tool", "without tool"}
    tool = next(c for c in curves if c.label == "with tool")
    assert tool.dimension_values("wob").max() == pytest.approx(s.detf.tool.wob.max() / 1e3)
    place = placement(s.placement, "field")
    assert any(type(el).__name__ == "ErrorBars" for el in place)
    assert any(type(el).__name__ == "VLine" for el in place)
    # The live plots received the results: the page's WOB figure holds the tool's series (decimated, in kN).
    shown = ran_app.results.wob.fig.tool.data["y"]
    assert max(shown) == pytest.approx(s.detf.tool.wob.max() / 1e3)
    assert len(ran_app.results.place.fig.points.data["x"]) == 4


def test_rerun_of_an_unchanged_case_is_served_from_the_cache(ran_app):
    """Re-running the same case takes no engine run: every job is a cache hit (well under a second)."""
    hits = RESULTS.hits
    t0 = time.perf_counter()
    assert ran_app.run(blocking=True)
    assert time.perf_counter() - t0 < 0.5
    assert RESULTS.hits >= hits + 3
    assert "from cache" in ran_app.runner.status


def test_the_runs_two_sweeps_share_a_pool_but_are_cached_each(app):
    """The Run's placement and parameter sweeps are one job (their runs through one pool of workers), each
    cached on its own: a new parameter-sweep range reruns only that sweep, the placement sweep comes back from
    the cache as the same object, and rows streamed from the second sweep do not show as the first's."""
    assert app.run(blocking=True) and app.runner.status.startswith("Done"), app.runner.status
    placement, sweep = app.session.placement, app.session.sweep
    app.sweep_settings.param.update(start=14.0, stop=22.0, count=3)
    assert app.run(blocking=True) and app.runner.status.startswith("Done"), app.runner.status
    assert app.session.placement is placement
    assert app.session.sweep is not sweep and list(app.session.sweep.table["value"]) == [14.0, 18.0, 22.0]
    case = app.session.case
    job = sweeps_job(case, [("placement", {"key": "oscillator.distance_from_bit", "values": [100.0, 200.0],
                                            "series": None}),
                            ("sweep", {"key": "oscillator.frequency", "values": [12.0], "series": None})], "x")
    shown = job.partial([("sweep", sweep.table.iloc[0].to_dict())])
    assert set(shown) == {"sweep"} and len(shown["sweep"].table) == 1


def test_background_run_reports_progress_and_finishes(app):
    """Run without blocking: the runner is busy in a thread, reports intermediate progress, and ends with
    results and 100 %."""
    seen, texts = [], []
    app.runner.param.watch(lambda e: seen.append(e.new), "progress")
    app.runner.param.watch(lambda e: texts.append(e.new), "status")
    assert app.run()
    assert app.runner.running
    assert app.runner.wait(120)
    assert not app.runner.running and app.runner.progress == 100
    assert app.session.placement is not None
    assert any(0 < p < 100 for p in seen), seen
    # Intermediate progress in simulated seconds ("…: 12 of ~40 simulated s") was shown.
    assert any(re.search(r": \d+ of ~\d+ simulated s", t) for t in texts), texts
    assert app.runner.status.startswith("Done in"), app.runner.status


def test_cancel_stops_the_run_and_keeps_previous_results(ran_app):
    """Cancel during a (new) run: the run stops, the message says so, and the old results stay."""
    a = ran_app
    old = a.session.placement
    # Long enough (about 25 runs of 120 s) that the run cannot be over before Cancel reaches it.
    a.session.update({"oscillator.force_amplitude": 31000.0, "numerics.duration": 120.0})
    assert a.run()
    time.sleep(0.3)
    assert a.runner.running
    a.runner.cancel()
    assert a.runner.wait(60)
    assert "cancelled" in a.runner.status.lower()
    assert a.session.placement is old
    a.session.update({"oscillator.force_amplitude": 20000.0, "numerics.duration": 3.0})


def test_a_second_run_while_running_is_refused(app):
    """Pressing Run twice does not start two runs: the second is refused with a message."""
    assert app.run()
    assert not app.run()
    assert "in progress" in app.session.alert
    app.runner.cancel()
    app.runner.wait(60)


def test_two_sessions_run_at_once():
    """Two sessions (two apps) run their studies in parallel threads and both finish: nothing global blocks."""
    RESULTS.clear()
    a, b = quick_app(), quick_app()
    b.session.update({"oscillator.frequency": 18.0})
    assert a.run() and b.run()
    assert a.runner.running and b.runner.running
    assert a.runner.wait(180) and b.runner.wait(180)
    assert a.session.placement is not None and b.session.placement is not None
    assert a.session.detf.value != b.session.detf.value


def test_parameter_sweep_with_a_family_of_curves(app):
    """Sweep frequency for two stiffnesses (20 and 40 MN/m): the table has one row per (stiffness, value)
    and the plot one curve per stiffness."""
    app.sweep_settings.param.update(start=14.0, stop=18.0, count=2, series_key="oscillator.shock_tool_stiffness",
                                    series_values="20, 40")
    assert app.run_sweep(blocking=True)
    t = app.session.sweep.table
    assert sorted(set(t["series"])) == pytest.approx([2e7, 4e7])
    assert len(t) == 4
    curves = [el for el in sweep_curve(app.session.sweep) if type(el).__name__ == "Curve"]
    assert len(curves) == 2 and "20 MN/m" in curves[0].label


def test_bad_sweep_settings_give_a_message(app):
    app.sweep_settings.param.update(series_key="oscillator.shock_tool_stiffness", series_values="twenty")
    assert not app.run_sweep(blocking=True)
    assert "not a list of numbers" in app.session.alert


# ------------------------------------------------------------------------------------------ uploads, case file
@pytest.mark.parametrize("name", GOOD_SURVEYS)
def test_good_survey_exports_upload(app, name):
    """Each planning-package / contractor export in tests/data/surveys replaces the trajectory (bit depth
    kept), and the preview table shows its stations."""
    data = (SURVEYS / name).read_bytes()
    assert app.session.upload_survey(data, name), app.session.alert
    s = app.session
    assert s.survey_source == name
    assert s.alert_kind in ("success", "warning"), s.alert
    if s.alert_kind == "warning":  # the bit is >100 m below the last station: said, with the length
        assert "below the last station" in s.alert and " m below" in s.alert
    assert s.trajectory.md[-1] <= s.case.bit_depth
    assert len(app.trajectory.table.value) == len(s.trajectory.md)


def test_upload_through_the_widget_decodes_text(app):
    """The file dropper hands text files over as str: the view re-encodes them for the reader."""
    text = (SURVEYS / "mwd_contractor_m.csv").read_text()
    app.trajectory._on_upload(SimpleNamespace(new={"mwd_contractor_m.csv": text}))
    assert app.session.survey_source == "mwd_contractor_m.csv"


@pytest.mark.parametrize("name, words", [("bad_non_numeric_inc.csv", ["line", "Inc"]),
                                         ("bad_no_md_column.csv", ["measured depth"]),
                                         ("bad_single_row.csv", ["two stations"]),
                                         ("md_not_increasing.csv", ["row", "MD"])])
def test_bad_survey_is_refused_and_the_previous_trajectory_stays(app, name, words):
    """A bad file gets a message naming the row or column; the trajectory and case are unchanged."""
    path = SURVEYS / name if (SURVEYS / name).exists() else DASH_DATA / name
    before = app.session.case.key, app.session.trajectory
    assert not app.session.upload_survey(path.read_bytes(), name)
    assert (app.session.case.key, app.session.trajectory) == before
    assert app.session.alert_kind == "danger"
    assert "previous trajectory kept" in app.session.alert
    for w in words:
        assert w.lower() in app.session.alert.lower(), app.session.alert


def test_oversized_upload_is_refused_with_a_message(app):
    """A file beyond MAX_SURVEY_BYTES is refused with its size and the limit in the message."""
    big = b"MD,Inc,Azi\n" + b"0,0,0\n" * (MAX_SURVEY_BYTES // 6 + 10)
    key = app.session.case.key
    assert not app.session.upload_survey(big, "huge.csv")
    assert "MB" in app.session.alert and app.session.case.key == key


def test_case_file_round_trip(app):
    """Save case -> open case gives the same case (same content hash); the file is the engine's format."""
    app.session.update({"oscillator.frequency": 18.0})
    data = app.session.case_bytes()
    assert parse_case(json.loads(data)).key == app.session.case.key
    other = App()
    assert other.session.load_case_bytes(data, "saved.json"), other.session.alert
    assert other.session.case.key == app.session.case.key
    assert other.oscillator.frequency == pytest.approx(18.0)


def test_bad_case_file_is_refused(app):
    key = app.session.case.key
    assert not app.session.load_case_bytes(b"{not json", "broken.json")
    assert "not a JSON case file" in app.session.alert
    doc = json.loads(app.session.case_bytes())
    doc["mud"]["density"] = "99 kg"
    assert not app.session.load_case_bytes(json.dumps(doc).encode(), "wrong.json")
    assert "Mud density" in app.session.alert and app.session.case.key == key


# ------------------------------------------------------------------------------------------ string table
def test_string_table_edits(app):
    """Editing joints of the 5" DP row changes its length; a string too long for the hole is refused and
    the table shows the case again; inserting a library component and removing it work."""
    view = app.string
    cols = view.table.value.columns
    joints_col = next(c for c in cols if c == "Joints")
    view._on_edit(SimpleNamespace(column=joints_col, row=1, value=200, old=246))
    assert app.session.case.document["string"][1]["joints"] == 200
    key = app.session.case.key
    view._on_edit(SimpleNamespace(column=joints_col, row=1, value=900, old=200))
    assert app.session.case.key == key and "string" in app.session.alert
    assert view.table.value.iloc[1]["Joints"] == 200
    n = len(app.session.case.string)
    assert view.insert("6.75in MWD collar", 0)
    assert app.session.case.string[1].name == "6.75in MWD collar"
    assert view.remove(1) and len(app.session.case.string) == n
    assert "Total length" in view.totals.object


# ------------------------------------------------------------------------------------------ exports
@pytest.mark.parametrize("name", list(exports.PLOTS))
def test_exports_are_valid_files(ran_app, name):
    """Each plot exports as PNG (magic bytes), SVG (parses as XML), standalone HTML (with bokeh inline)
    and CSV (parses with pandas, units in the header)."""
    s = ran_app.session
    png = exports.export(name, "png", s)
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    root = ET.fromstring(exports.export(name, "svg", s))
    assert root.tag.endswith("svg")
    page = exports.export(name, "html", s).decode()
    assert "<html" in page.lower() and "Bokeh" in page and "cdn.bokeh.org" not in page
    frame = pd.read_csv(io.BytesIO(exports.export(name, "csv", s)))
    assert len(frame) > 0 and frame.notna().all().all()


def test_csv_is_in_display_units(ran_app):
    s = ran_app.session
    s.units = "field"
    try:
        frame = pd.read_csv(io.BytesIO(exports.export("placement", "csv", s)))
        assert "Distance from bit (ft)" in frame.columns and "DETF (klbf)" in frame.columns
        assert frame["Distance from bit (ft)"].iloc[0] == pytest.approx(75 / 0.3048)
    finally:
        s.units = "si"


def test_export_before_a_run_says_so(app):
    with pytest.raises(Exception, match="press Run"):
        exports.export("wob", "png", app.session)
    app.results.__panel__()  # the view builds without results, and says what to do
    assert app.results.summary.object.startswith("Press **Run** to simulate the case")


def test_report_is_one_printable_page_with_the_answer(ran_app):
    """The report names the recommendation, embeds the placement and WOB plots as SVG and lists the case."""
    page = exports.report_html(ran_app.session).decode()
    assert "Recommended placement" in page and page.count("<svg") >= 2
    assert "@media print" in page and "Shock-tool stiffness" in page and "5in HWDP" in page
    ET.fromstring(page[page.index("<svg"):page.index("</svg>") + 6])


def test_decimation_keeps_the_extremes():
    """Min-max decimation of 100 000 samples to 2 000 keeps the global max and min exactly."""
    t = np.linspace(0, 10, 100_000)
    y = np.sin(2 * np.pi * 15 * t) + 0.01 * t
    x2, y2 = decimate(t, y, 2000)
    assert len(x2) <= 2000 and y2.max() == y.max() and y2.min() == y.min()
    assert np.all(np.diff(x2) > 0)


# ------------------------------------------------------------------------------------------ trial fixes
def test_cancel_mid_run_publishes_nothing_and_resets_the_progress_bar(ran_app):
    """A run's results are published as a set: when a later job of the run is cancelled, the WOB comparison
    that its first job already computed is NOT shown (it would mix two runs with the old placement curve);
    the previous results all stay and the progress bar goes back to 0."""
    from engine import study

    a = ran_app
    old = (a.session.detf, a.session.placement, a.session.sweep)
    assert a.session.update({"oscillator.force_amplitude": 23000.0})

    def cancelled(progress, cancel):
        raise study.Cancelled()
    jobs = [detf_job(a.session.case), Job("Placement sweep", "placement", cancelled, 1)]
    assert a.runner.start(jobs, blocking=True)
    assert "cancelled" in a.runner.status.lower()
    assert (a.session.detf, a.session.placement, a.session.sweep) == old
    assert a.runner.progress == 0 and not a.runner.running
    a.session.update({"oscillator.force_amplitude": 20000.0})


@pytest.mark.parametrize("name, text, key", [("friction_open", "2", "hole.friction_open"),
                                             ("mud_density", "100", "mud.density"),
                                             ("wob_threshold", "80", "drilling.wob_ref"),
                                             ("force", "-10", "oscillator.force_amplitude"),
                                             ("frequency", "0", "oscillator.frequency")])
def test_out_of_range_number_shows_the_engine_message_then_reverts(app, name, text, key):
    """An out-of-range value typed in a number box reaches the engine (no widget bound swallows it): the
    red alert carries the engine's message naming the input (with the allowed range in display units for a
    bound), the case is unchanged and the box shows the previous value again."""
    form = app.oscillator if name in app.oscillator.FIELDS else app.operation
    before_key = app.session.case.key
    box = form.widget(name)
    before_text = box.value
    assert form.param[name].bounds is None  # soft bounds only
    box.value = text  # what the browser sends
    assert app.session.alert_kind == "danger"
    assert QUANTITIES[key][0] in app.session.alert and "previous value" in app.session.alert, app.session.alert
    assert key not in app.session.alert  # the input's label, not the case's internal key
    assert app.session.case.key == before_key
    assert box.value == before_text
    if name in ("friction_open", "mud_density", "force", "frequency"):
        assert "Allowed:" in app.session.alert


def test_units_typed_into_a_number_box_are_converted_not_dropped(app):
    """'13.5klbf' in Slide WOB (kN) is converted (60.05 kN, shown in the box and in a note), never read as
    13.5 kN; a unit of the wrong dimension or garbage is refused with a message."""
    box = app.operation.widget("wob")
    box.value = "13.5klbf"
    assert app.session.case.drilling.wob == pytest.approx(13.5 * 4448.2216, rel=1e-6)
    assert box.value == "60.05"
    assert app.session.alert_kind == "info" and "60.05 kN" in app.session.alert
    key = app.session.case.key
    box.value = "13.5 kg"
    assert app.session.alert_kind == "danger" and "Slide WOB (target)" in app.session.alert
    box.value = "abc"
    assert app.session.alert_kind == "danger" and app.session.case.key == key
    assert box.value == "60.05"
    app.session.units = "field"
    dist = app.oscillator.widget("distance")
    dist.value = "100 m"
    assert app.session.case.oscillator.distance_from_bit == pytest.approx(100.0)
    assert dist.value == "328.1"


def test_unit_round_trip_rounds_the_display_and_leaves_the_case_unchanged(app):
    """Field units show values by each quantity's rounding rule (659.4 ft, 4.5 klbf: one decimal of a foot,
    two of a klbf, trailing zeros dropped; not 659.448818898); a SI -> field -> SI
    switch writes nothing back: case.key and the sweep ranges are unchanged and the boxes show 201, 20."""
    key = app.session.case.key
    specs = app.placement_settings.spec(), app.sweep_settings.spec()
    app.session.units = "field"
    assert app.oscillator.widget("distance").value == "659.4"
    assert app.oscillator.widget("force").value == "4.5"
    assert app.placement_settings.start == 246.1 and app.placement_settings.stop == 984.3  # the ft rule: 0.1
    app.session.units = "si"
    assert app.session.case.key == key
    assert (app.placement_settings.spec(), app.sweep_settings.spec()) == specs
    assert app.oscillator.widget("distance").value == "201"
    assert app.oscillator.widget("force").value == "20"


def test_recommendation_text_is_in_the_display_units(ran_app):
    """The headline and the recommendation are worded by the dashboard from the engine's numbers: in field
    units they read ft and klbf (no kN, no m), the mean WOBs carry units and the error is not '0.00'."""
    s = ran_app.session
    s.units = "field"
    try:
        text = ran_app.results.summary.object
        assert " ft from the bit" in text and "klbf" in text and " kN" not in text and " m " not in text
        assert "klbf with the tool" in text and "klbf without" in text
        assert "± 0.00 " not in text
        report = exports.report_html(s).decode()
        assert "klbf" in report[report.index("Recommended placement"):][:600]
    finally:
        s.units = "si"
    from dashboard.sentences import pm
    assert pm(34_430.0, 13.3, "force", "field") == "7.74 ± 0.003 klbf"


def test_placement_family_has_a_legend_and_the_recommendation_names_its_curve(app):
    """With a second parameter (two shock-tool stiffnesses) the placement plot labels each curve with its
    value and unit (a legend, as in the parameter sweep), and the recommendation says which curve it uses."""
    app.placement_settings.param.update(series_key="oscillator.shock_tool_stiffness", series_values="20, 40")
    assert app.run(blocking=True), app.session.alert
    place = placement(app.session.placement, "si", current=201.0)
    labels = {el.label for el in place if type(el).__name__ == "Curve"}
    assert labels == {"Shock-tool stiffness 20 MN/m", "Shock-tool stiffness 40 MN/m"}
    assert any(el.label == "recommended (first curve)" for el in place)
    assert place.opts.get("plot", "bokeh").kwargs["legend_position"] == "right"
    assert "for Shock-tool stiffness 20 MN/m" in app.results.summary.object


def test_plot_labels_sit_outside_the_data(ran_app):
    """Labels are in head/footroom: the WOB means and 'start-up' above or below all WOB samples; on the
    placement plot 'recommended' is above every DETF ± error, on another row than 'current'."""
    s = ran_app.session
    wob = wob_series(s.detf, "si", transient=1.0)
    w = np.concatenate([s.detf.tool.wob, s.detf.baseline.wob]) / 1e3
    texts = {el.text: el.y for el in wob if type(el).__name__ == "Text"}
    for t, y in texts.items():
        if t.startswith("mean") or t.startswith("start-up"):
            assert y > w.max() or y < w.min(), t
    place = placement(s.placement, "si", current=201.0)
    t = s.placement.table
    top = ((t["detf_N"] + t["detf_err_N"]).max()) / 1e3
    texts = {el.text.strip(): el.y for el in place if type(el).__name__ == "Text"}
    rec = next(y for k, y in texts.items() if k.startswith("recommended"))
    cur = next(y for k, y in texts.items() if k.startswith("current"))
    assert rec > top and cur > top and rec != cur


def test_html_export_loads_nothing_from_the_network(ran_app):
    """A standalone HTML export links no CDN (no Panel CSS, bootstrap or MathJax): every script is inline."""
    import re

    page = exports.export("placement", "html", ran_app.session).decode()
    tags = re.findall(r"<(?:script|link|img)\b[^>]*>", page)
    assert not [t for t in tags if re.search(r"\b(src|href)\s*=", t)], tags
    assert "bootstrap.min.css" not in page and "loading.css" not in page


def test_survey_extended_far_below_the_last_station_is_a_warning(app):
    """A survey ending 300 m above the bit loads, as a yellow warning naming the extension length."""
    text = "MD,Inc,Azi\n0,0,0\n1000,30,30\n2000,60,30\n3000,88,30\n3834,90,30\n"  # bit at 4134 m
    assert app.session.upload_survey(text.encode(), "short.csv"), app.session.alert
    assert app.session.alert_kind == "warning"
    assert "300 m below the last station" in app.session.alert


def test_dropper_accepts_any_type_and_is_cleared_after_a_refusal(app):
    """The dropper has no type filter (browsers give .las none); after a refused file the dropper is a new,
    empty one (no 'sent' beside the red refusal); a wrong extension is refused by name."""
    view = app.trajectory
    assert view.upload.accept == "" and view.upload.max_bytes == 5 * 2**20
    first = view.upload
    bad = (DASH_DATA / "md_not_increasing.csv").read_bytes()
    view._on_upload(SimpleNamespace(new={"md_not_increasing.csv": bad}))
    assert app.session.alert_kind == "danger"
    assert view.upload is not first and view.upload_box.objects == [view.upload]
    view._on_upload(SimpleNamespace(new={"photo.png": b"xx"}))
    assert ".png is not a survey export" in app.session.alert
    las = (SURVEYS / "survey_las20.las").read_text()
    view.upload.value = {"survey_las20.las": las}
    view._on_upload(SimpleNamespace(new={"survey_las20.las": las}))
    assert app.session.survey_source == "survey_las20.las"


def test_string_errors_use_table_rows_and_joints_must_be_whole(app):
    """Engine messages 'string[0].od' read 'row 1 (at the bit), OD (mm)'; 2.5 joints is refused with a
    message (not truncated to 2); Insert with no row selected asks for a selection and changes nothing."""
    from dashboard.views.string import row_wording
    from engine.errors import InputError

    od = InputError("string[0].od: 300 mm does not fit", key="string[0].od", row=0)
    assert row_wording(str(od), od, "si").startswith("row 1 (at the bit), OD (mm)")
    length = InputError("string[2].length: bad", key="string[2].length", row=2)
    assert row_wording(str(length), length).startswith("row 3, Length (m)")
    view = app.string
    key = app.session.case.key
    view._on_edit(SimpleNamespace(column="Joints", row=1, value=np.float64(2.5), old=246))
    assert app.session.case.key == key and "whole number" in app.session.alert and "row 2" in app.session.alert
    assert "2.5 is not a whole number" in app.session.alert and "np.float64" not in app.session.alert
    view.table.selection = []
    assert view._insert_clicked() is False
    assert "Select a row" in app.session.alert and app.session.case.key == key
    records = view._records()
    records[0]["od"] = 0.5
    assert not view._set_string(records)
    assert "row 1 (at the bit)" in app.session.alert and "string[0]" not in app.session.alert


def test_string_table_headers_and_library_text_follow_the_units(app):
    """Column titles wrap instead of being cut (units visible); in field units pipe sizes have 3 decimals (4.276 in); the
    library description is in the session's units (mm in SI, in in field)."""
    view = app.string
    assert view.table._configuration["columnDefaults"]["headerWordWrap"] is True
    assert app.trajectory.table._configuration["columnDefaults"]["headerWordWrap"] is True
    view.library_item = "5in DP 19.5ppf S-135 NC50"
    assert "108.6 mm" in view.source.object and " in " not in view.source.object.split("*Source")[0]
    app.session.units = "field"
    assert view.table.formatters["ID (in)"].format == "0.000"
    assert "4.276 in" in view.source.object


def test_distance_inside_the_mwd_limit_is_a_yellow_note(app):
    """A placement under 75 m is accepted (the engine allows it) with a warning about the MWD limit."""
    box = app.oscillator.widget("distance")
    box.value = "50"
    assert app.session.case.oscillator.distance_from_bit == pytest.approx(50.0)
    assert app.session.alert_kind == "warning" and "inside the 75 m MWD limit" in app.session.alert


def test_vertical_section_azimuth_box_shows_the_value_used(app):
    """With the azimuth left blank the box shows the azimuth the plot uses (towards the bit), e.g. '30.0'."""
    view = app.trajectory
    az = section_azimuth(app.session.trajectory)
    assert f"{az:.1f}" in view.azimuth_box.placeholder
    view.azimuth_box.value = "45"
    assert view.vs_azimuth == 45.0
    view.azimuth_box.value = "400"
    assert app.session.alert_kind == "danger" and view.vs_azimuth == 45.0


# ------------------------------------------------------------------------------------------ the well-plan output
SHORT_SURVEY = "MD,Inc,Azi\n0,0,0\n1000,30,30\n2000,60,30\n3000,88,30\n3834,90,30\n"  # 300 m above the bit


def test_profile_marker_follows_every_edit(app):
    """Item 1: the static profile's oscillator marker moves with the edit that moved the tool: 201 -> 350 m
    from the bit puts the dash-dot line at MD = bit depth − 350 m in the same update (it lagged one edit); a
    shorter bit depth moves it with the bit and the profile ends at the new bit."""
    view = app.profile
    box = app.oscillator.widget("distance")
    box.value = "350"
    bit = app.session.case.bit_depth
    for live in (view.top, view.bottom):
        assert live.pipe.data["tool_md"] == pytest.approx(bit - 350.0)
        assert live.pipe.data["td"] is app.session.profile
    assert app.session.upload_survey(SHORT_SURVEY.encode(), "short.csv")
    assert app.session.use_last_station_as_bit_depth()
    for live in (view.top, view.bottom):
        assert live.pipe.data["tool_md"] == pytest.approx(3834.0 - 350.0)
        assert live.pipe.data["td"].md[-1] == pytest.approx(3834.0)


def test_case_name_box_names_the_report_and_the_exports(ran_app):
    """Item 2: the name box sets the case's name (saved in the case file); the report header, the export
    file names and the report carry it, with the survey's source file and the reader's notes."""
    a = ran_app
    old = a.session.case
    try:
        a.trajectory.name_box.value = "Well A-12 <lateral>"
        assert a.session.case.name == "Well A-12 <lateral>"
        assert json.loads(a.session.case_bytes())["name"] == "Well A-12 <lateral>"
        assert exports.filename("placement", "png", a.session) == "detf_placement_Well_A_12_lateral.png"
        assert a.trajectory.export_bar.download.filename == "detf_trajectory_Well_A_12_lateral.png"
        page = exports.report_html(a.session).decode()
        assert "Well A-12 &lt;lateral&gt;" in page and "<lateral>" not in page
        assert "Survey:" in page and "study case (reconstructed profile)" in page
        a.trajectory.name_box.value = ""
        assert a.session.case.name == "Well A-12 <lateral>" and a.session.alert_kind == "danger"
    finally:
        a.session._accept(old)


def test_uploaded_survey_renames_a_study_named_case_and_shows_its_source_in_the_report(app):
    """Item 2: after another well's survey the case is no longer called after the study well (it takes the
    file's name until the user types one), and the report names the survey file and the reader's notes."""
    data = (SURVEYS / "mwd_contractor_m.csv").read_bytes()
    assert app.session.upload_survey(data, "mwd_contractor_m.csv"), app.session.alert
    assert app.session.case.name == "mwd_contractor_m"
    assert app.trajectory.name_box.value == "mwd_contractor_m"
    page = exports.report_html(app.session).decode()
    assert "Study well" not in page
    assert "mwd_contractor_m.csv" in page
    import html

    for note in app.session.survey_notes:
        assert html.escape(note) in page


def test_placement_family_legend_reaches_the_report_png(ran_app):
    """Item 3: with a curve family the report's placement figure (matplotlib) has a legend naming each
    curve with its value and unit."""
    import holoviews as hv

    place = placement(_family_sweep(), "si", "matplotlib", current=201.0)
    exports.load_matplotlib()
    fig = hv.renderer("matplotlib").get_plot(place).state
    legend = fig.axes[0].get_legend()
    assert legend is not None
    texts = [t.get_text() for t in legend.get_texts()]
    assert "Shock-tool stiffness 20 MN/m" in texts and "Shock-tool stiffness 40 MN/m" in texts


def _family_sweep():
    """A placement sweep with two shock-tool stiffnesses, made of numbers (no run needed to test drawing)."""
    from dashboard.state import STUDY_CASE
    from engine import study
    from engine.case import load_case

    rows = [dict(value=v, series=k, detf_N=3e4 + 10 * v + k / 1e4, detf_err_N=100.0, wob_tool_N=9e4,
                 wob_baseline_N=6e4, rop_tool_m_s=1e-3, rop_baseline_m_s=1e-3)
            for k in (2e7, 4e7) for v in (75.0, 150.0, 225.0, 300.0)]
    table = pd.DataFrame(rows)
    overlay = study.quarter_wave_lines(load_case(STUDY_CASE), 300.0)
    first = table[table["series"] == 2e7]
    rec = study.recommend_placement(first["value"], first["detf_N"], first["detf_err_N"], overlay["wavelength_m"])
    return study.Sweep(key="oscillator.distance_from_bit", values=(75.0, 150.0, 225.0, 300.0),
                       series_key="oscillator.shock_tool_stiffness", table=table, overlay=overlay,
                       recommendation=rec)


def test_survey_upload_offers_the_last_station_as_the_bit_depth(app):
    """Item 4: a survey ending 300 m above the study's bit (4134 m) says how far the trajectory is extended
    and offers its last station (3834 m) as the bit depth; one click sets it and the offer goes away."""
    view = app.trajectory
    assert view.bit_button.disabled
    assert app.session.upload_survey(SHORT_SURVEY.encode(), "short.csv")
    assert "300 m below the last station" in app.session.alert and "extended" in app.session.alert
    assert not view.bit_button.disabled and "3,834.0 m" in view.bit_button.label
    view.bit_button.clicks += 1
    assert app.session.case.bit_depth == pytest.approx(3834.0)
    assert view.bit_button.disabled
    assert app.trajectory.bit_depth == pytest.approx(3834.0)


def test_trajectory_and_string_have_export_bars_and_the_stations_csv(app):
    """Item 5: the Trajectory and String tabs each carry an Export bar (as the sidebar promises), and the
    stations CSV has MD, inc, azi, TVD, N, E, DLS and the vertical section (on the azimuth the plot uses)."""
    assert app.trajectory.export_bar.plot == "trajectory" and app.string.export_bar.plot == "string"
    for view in (app.trajectory, app.string):
        layout = view.__panel__()
        assert any(obj is view.export_bar.download for obj in layout.select(type(view.export_bar.download)))
    frame = pd.read_csv(io.BytesIO(exports.export("trajectory", "csv", app.session)))
    az = section_azimuth(app.session.trajectory)
    vs_col = "Vertical section (m)"
    assert list(frame.columns) == ["MD (m)", "Inc (deg)", "Azi (deg)", "TVD (m)", "North (m)", "East (m)",
                                   "DLS (°/30m)", vs_col]
    traj = app.session.trajectory
    assert frame[vs_col].to_numpy() == pytest.approx(traj.vertical_section(az))


def test_at_gauge_component_goes_into_the_string(app):
    """Item 6: a stabiliser as wide as the hole (215.9 mm) is accepted in the string table."""
    records = app.string._records()
    records.insert(0, {"name": "8.5in near-bit stabiliser", "kind": "stabiliser", "od": 0.2159, "id": 0.0714,
                       "length": 1.5, "linear_mass": 150.0})
    assert app.string._set_string(records), app.session.alert
    assert app.session.case.string[0].od == app.session.case.hole.bit_diameter


def test_saved_case_keeps_the_study_setup_and_open_case_restores_it(app):
    """Item 7: Save case writes a `study` block with the placement range (start/stop/step), the swept
    parameter with its values and the curve families; Open case in a new session shows the same settings,
    so Run makes the same plots. The study block stays out of the session's case (same cache key)."""
    app.placement_settings.param.update(start=100.0, stop=400.0, count=7,
                                        series_key="oscillator.shock_tool_stiffness", series_values="20, 40")
    app.sweep_settings.param.update(key="hole.friction_open")
    app.sweep_settings.param.update(start=0.2, stop=0.4, count=3, series_key="oscillator.frequency",
                                    series_values="15, 18")
    doc = json.loads(app.case_download.callback().getvalue())
    assert doc["study"] == {"placement_start": 100.0, "placement_stop": 400.0, "placement_step": 50.0,
                            "placement_series_param": "oscillator.shock_tool_stiffness",
                            "placement_series_values": [2e7, 4e7],
                            "sweep_param": "hole.friction_open", "sweep_values": pytest.approx([0.2, 0.3, 0.4]),
                            "series_param": "oscillator.frequency", "series_values": [15.0, 18.0]}
    other = App()
    assert other.session.load_case_bytes(json.dumps(doc).encode(), "saved.json"), other.session.alert
    assert other.session.case.key == app.session.case.key
    assert other.placement_settings.spec() == app.placement_settings.spec()
    assert other.sweep_settings.spec() == app.sweep_settings.spec()
    assert other.sweep_settings.series_values == "15, 18"


def test_sweep_legend_sits_outside_the_data(ran_app):
    """A parameter sweep's legend is placed right of the axes (bokeh and matplotlib), so it never covers a
    point (inside, at the top right, it hid the 22 Hz point of a frequency sweep)."""
    s = ran_app.session
    exports.load_matplotlib()
    for backend in ("bokeh", "matplotlib"):
        obj = sweep_curve(s.sweep, "si", backend)
        assert obj.opts.get("plot", backend).kwargs["legend_position"] == "right"


def test_las3_file_is_refused_with_what_to_do(app):
    """A LAS 3.0 file (surveys in an ~Inclinometry section) is refused with 'LAS 3 survey sections are not
    supported; export LAS 2 or CSV', not with an error about an unrelated section's line; the trajectory stays."""
    las3 = ("~Version\nVERS.                 3.0 : CWLS LOG ASCII STANDARD - VERSION 3.0\nWRAP.                  NO :\n"
            "DLM .               COMMA : DELIMITING CHARACTER\n~Well\nSTRT .M 0.0 :\nSTOP .M 1000.0 :\n"
            "~Inclinometry_Definition\nMD  .M :\nINC .DEG :\nAZI .DEG :\n~Inclinometry_Data | Inclinometry_Definition\n"
            "0,0,0\n500,10,30\n1000,20,30\n")
    before = app.session.case.key
    assert not app.session.upload_survey(las3.encode(), "well_las3.las")
    assert "LAS 3 survey sections are not supported; export LAS 2 or CSV" in app.session.alert
    assert app.session.case.key == before


@pytest.mark.parametrize("name, text, words", [("frequency", "80", "Frequency 80 Hz is outside the usual 5 Hz to 60 Hz"),
                                               ("force", "250", "Force amplitude 250 kN is outside the usual 1 kN to 200 kN"),
                                               ("rop_ref", "300", "Reference ROP 300 m/h is outside the usual 0.1 m/h to 200 m/h")])
def test_implausible_values_are_accepted_with_a_warning_in_display_units(app, name, text, words):
    """Values a driller would not expect (80 Hz, 250 kN, 300 m/h) are accepted (the model runs them) with a
    yellow warning giving the usual range in display units; in field units the range is in klbf."""
    form = app.oscillator if name in app.oscillator.FIELDS else app.operation
    form.widget(name).value = text
    assert app.session.alert_kind == "warning" and words in app.session.alert, app.session.alert
    app.session.units = "field"
    app.oscillator.widget("force").value = "60"  # klbf = 267 kN
    assert "klbf" in app.session.alert and "to 44.96 klbf" in app.session.alert, app.session.alert


def test_a_late_profile_never_overwrites_a_newer_edit(app):
    """Served, the static profile of an edit is computed in the background. Two quick placement edits
    (250 m, then 300 m) whose profiles come back in the wrong order: the page ends with the 300 m profile
    and marker, never the late 250 m one; the boxes show the last value typed."""
    pending = []
    app.session.background = lambda compute, apply: pending.append((compute, apply))
    box = app.oscillator.widget("distance")
    box.value = "250"
    box.value = "300"
    assert box.value == "300" and app.session.case.oscillator.distance_from_bit == 300.0
    assert len(pending) == 2
    for compute, apply in reversed(pending):  # the newer one first, the older one late
        apply(compute())
    bit = app.session.case.bit_depth
    assert app.session.profile_case.oscillator.distance_from_bit == 300.0
    assert app.profile.top.pipe.data["tool_md"] == pytest.approx(bit - 300.0)
    assert box.value == "300"


def test_an_edit_redraws_only_what_it_changes_and_a_hidden_tab_catches_up(app):
    """An edit that leaves the static profile as it was (force amplitude: not in the profile) sends the profile
    views nothing; an edit that moves it (the tool 201 -> 350 m) while the Torque & drag tab is hidden is
    drawn there when the tab is shown: its oscillator marker at MD bit − 350 m, not one edit behind.
    (Redraws counted through the views' pipes; before, every edit redrew both profile views, shown or not.)"""
    app.main()  # the tabs: the results tab shown, Torque & drag hidden
    td = app.torque_drag
    sent = {"profile": 0, "td": 0}
    app.profile.top.pipe.add_subscriber(lambda **kw: sent.__setitem__("profile", sent["profile"] + 1))
    td.profile_live.pipe.add_subscriber(lambda **kw: sent.__setitem__("td", sent["td"] + 1))
    app.oscillator.type_text("force", "5 klbf")
    assert app.session.case.oscillator.force_amplitude == pytest.approx(22241.1, abs=0.1)
    assert sent == {"profile": 0, "td": 0}
    app.oscillator.type_text("distance", "350")
    bit = app.session.case.bit_depth
    assert app.profile.top.pipe.data["tool_md"] == pytest.approx(bit - 350.0)  # the static profile view
    assert sent["td"] == 0  # hidden: not drawn yet
    app.tabs.active = [title for title, _ in app.tab_list()].index("Torque & drag")
    assert sent["td"] == 1 and td.profile_live.pipe.data["tool_md"] == pytest.approx(bit - 350.0)


def test_report_words_the_placement_as_the_engine_does_in_the_display_units(app):
    """The report's placement sentence is the engine's (`study.placement_words`, as the CLI and the gain tab
    say it), in the session's units: with the tool 201 m = 659 ft from the bit, on the connection above joint
    22 (3 HWDP + 19 DP), in field units the report says '659 ft above the bit (MD 12,904 ft …'."""
    import html

    from engine import study

    app.session.units = "field"
    page = exports.report_html(app.session).decode()
    words = study.placement_words(app.session.case, "field")["text"]
    assert words.startswith("659 ft above the bit (MD 12,904 ft, inclination 90.0°)")
    assert "joint 22 from the bit (3 × 5in HWDP + 19 × 5in DP)" in words
    assert html.escape(words) in page


def test_text_updates_send_the_text_not_new_stylesheets():
    """Rendered in the template (a Bokeh document, as served), an edit's texts (the tool line on the
    Oscillator tab, the message box) update their text and keep the stylesheets they were drawn with. Panel's
    own Markdown added the theme's sheets (4 -> 7, bootstrap.min.css among them) on its first update, which
    cost the browser ~0.2-0.4 s of restyling on a session's first edit."""
    import panel as pn
    from bokeh.document import Document

    app = App()
    doc = Document()
    app.template().server_doc(doc)
    app.load_tab([title for title, _ in app.tab_list()].index("Oscillator & operation"))
    (tool, _), = app.oscillator._tool._models.values()
    alert = next(m for m in doc.models if "detf-alert" in (getattr(m, "css_classes", None) or []))
    before = {id(m): list(m.stylesheets) for m in (tool, alert)}
    with pn.io.hold(doc):
        assert app.oscillator.type_text("force", "5 klbf")
    assert "22.24 kN" in tool.text and "22.24 kN" in alert.text  # the texts did change
    assert {id(m): list(m.stylesheets) for m in (tool, alert)} == before


def test_report_says_what_a_blank_numerics_input_means():
    """A blank input in the report's case table is worded by what the engine does with it (it said 'from mud'
    for every blank: the mesh and the run length too)."""
    import re as _re

    app = App()
    case = app.session.case
    assert case.numerics.duration is None and case.numerics.element_length is None
    html = exports.report_html(app.session).decode()
    cells = dict(_re.findall(r"<tr><td>([^<]+)</td><td>([^<]*)</td></tr>", html))
    assert cells["Simulated time"] == "accuracy-controlled"
    assert cells["Element length"].startswith("auto")


def test_the_assumed_tool_geometry_is_worded_in_the_page_units_not_by_case_keys(ran_app):
    """The study's tool gives no geometry: the Oscillator tab and the report say what was assumed by the
    inputs' labels and in the page's units (the note said 'oscillator.length not given: assumed 8 (SI)')."""
    s = ran_app.session
    for system, length, od in (("si", "Tool length 8 m", "Tool OD 172 mm"), ("field", "Tool length 26.2 ft",
                                                                           "Tool OD 6.772 in")):
        s.units = system
        try:
            tab = plain_text(ran_app.oscillator._tool.object)
            notes = exports.report_html(s).decode()
            notes = notes[notes.index("<h2>Notes</h2>"):]
            for text in (tab, notes):
                assert length in text and od in text and "Not given, assumed" in text
                assert "oscillator." not in text and "(SI)" not in text
            assert "force_amplitude" not in tab
        finally:
            s.units = "si"


def plain_text(markdown: str) -> str:
    """A Markdown pane's text as read on the page (its backslash escapes gone)."""
    return re.sub(r"\\(.)", r"\1", markdown)


def test_a_hidden_tab_redraws_when_shown_not_at_each_unit_switch():
    """Off screen, the Rig data, Gain and Design map views keep a unit switch's redraw until their tab is
    shown (a switch redrew every tab's plots, also of tabs never opened); shown, they catch up once."""
    app = App()
    app.main()  # the tabs: the first is shown, the others hidden
    titles = [title for title, _ in app.tab_list()]
    views = {"Rig data": (app.rig_data, lambda v: [p.object for p in v.panes.values()]),
             "Where the gain comes from": (app.gain, lambda v: [v.plot.object])}
    before = {name: get(view) for name, (view, get) in views.items()}
    app.session.units = "field"
    for name, (view, get) in views.items():
        assert all(a is b for a, b in zip(get(view), before[name])), name  # not redrawn while hidden
        app.load_tab(titles.index(name))
        assert all(a is not b for a, b in zip(get(view), before[name])), name  # redrawn when shown
