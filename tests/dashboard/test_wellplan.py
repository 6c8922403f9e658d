"""What a driller meets on a real well plan, without a browser: a report made after an edit says it is stale,
nothing of one well leaks into the next (open, reset, new survey), the case's name and survey source follow
the surveys, and the messages belong to what the user just did.

The app runs the real engine on the study case shortened to 3 s of simulated time with few sweep points
(`quick_app`), as in test_app.py.
"""
from __future__ import annotations

import json

import pytest

from conftest import DATA
from dashboard import exports
from dashboard.runs.cache import RESULTS
from test_app import quick_app

SURVEYS = DATA / "surveys"


@pytest.fixture(scope="module")
def ran():
    """An app after one Run; tests that edit it put the edit back."""
    RESULTS.clear()
    a = quick_app()
    assert a.run(blocking=True) and a.runner.status.startswith("Done"), a.runner.status
    return a


@pytest.fixture
def app():
    return quick_app()


def _hookloads(app) -> bytes:
    """Hookloads made from the study case's μ = 0.3 broomstick curve (kN), as a rig would upload them."""
    view = app.torque_drag
    view.step = 500.0
    assert view.draw(), app.session.alert
    chart = view.chart
    deep = chart[(chart["friction_open"] == 0.3) & (chart["bit_depth"] > 2500)]
    rows = ["Bit depth (m),Hookload (kN),Mode"]
    rows += [f"{float(r['bit_depth'])!r},{float(r[m]) / 1e3!r},{m}" for _, r in deep.iterrows()
             for m in ("pickup", "slackoff")]
    return ("\n".join(rows) + "\n").encode()


# ------------------------------------------------------------------------------------------ 1. stale report
def test_a_report_made_after_an_edit_is_stamped_stale_and_results_exports_are_refused(ran):
    """Run, then change the slide WOB: the report says STALE at its top, in a mark that prints on every page
    (a fixed element in the print style) and beside the recommendation and the WOB table, naming the change
    in display units; each results export (WOB, placement, sweep, any format) is refused with a message that
    says what changed and what to do. Putting the WOB back makes the report current again."""
    s = ran.session
    wob = s.case.drilling.wob
    assert "STALE" not in exports.report_html(s).decode()
    assert s.update({"drilling.wob": wob + 10e3})
    try:
        page = exports.report_html(s).decode()
        assert "class='stale-mark'" in page and "position: fixed" in exports.REPORT_CSS
        assert page.count("Slide WOB (target)") >= 3  # top banner, every-page mark, recommendation, WOB table
        assert f"{wob / 1e3:g} kN → {wob / 1e3 + 10:g} kN" in page
        for plot in ("wob", "placement", "sweep"):
            for fmt in ("csv", "png"):
                with pytest.raises(Exception, match="inputs changed since this run .*Slide WOB.*press Run"):
                    exports.export(plot, fmt, s)
        # The export button answers with the same words in the message box.
        from dashboard.common import ExportBar

        bar = ExportBar("wob", s)
        bar.fmt = "csv"
        assert b"press Run" in bar._bytes().getvalue() and "Slide WOB" in s.alert
        assert "Slide WOB (target)" in ran.results.summary.object.replace("\\", "")  # the Results tab too
        # Not results: the string and trajectory exports still go.
        assert exports.export("string", "csv", s)
    finally:
        assert s.update({"drilling.wob": wob})
    assert "STALE" not in exports.report_html(s).decode()
    assert exports.export("wob", "csv", s)


def test_a_placement_sweep_stays_current_when_only_the_tools_position_changes(ran):
    """The placement sweep varies the tool's distance from the bit: moving the tool leaves it current (its
    export goes), while the WOB comparison at the old position is stale."""
    s = ran.session
    d = s.case.oscillator.distance_from_bit
    assert s.update({"oscillator.distance_from_bit": d + 20.0})
    try:
        assert not s.is_stale("placement") and s.is_stale("detf")
        assert exports.export("placement", "csv", s)
        with pytest.raises(Exception, match="Distance from bit"):
            exports.export("wob", "csv", s)
    finally:
        assert s.update({"oscillator.distance_from_bit": d})


# ------------------------------------------------------------------------------------------ 2. case change
def _fitted(app):
    view = app.torque_drag
    assert view.load_measured(_hookloads(app), "rig.csv")
    assert view.calibrate(), app.session.alert
    assert not view.use_button.disabled


@pytest.mark.parametrize("change", ["reset", "open", "survey"])
def test_a_case_change_drops_the_old_wells_fit_points_results_and_messages(app, change):
    """Fit friction on one well, then change the case (back to the study case, open a case file, upload
    another survey): the T&D tab's measured points, fit, chart and upload are gone, "Use these friction
    factors" is off and writes nothing, the results are gone, and the message is about the change."""
    s, view = app.session, app.torque_drag
    _fitted(app)
    s.result_cases = {"detf": s.case}  # the old well's run (its results are dropped with it)
    saved = s.case_bytes()
    friction = s.case.hole.friction_open
    dropper = app.trajectory.upload
    if change == "reset":
        app.reset()
        words = "Study case restored"
    elif change == "open":
        assert s.load_case_bytes(saved, "other_well.json"), s.alert
        words = "opened"
    else:
        assert s.upload_survey((SURVEYS / "mwd_contractor_m.csv").read_bytes(), "mwd_contractor_m.csv"), s.alert
        words = "loaded"
    assert view.measured is None and view.fit is None and view.fitted is None and view.chart is None
    assert view.use_button.disabled and not view.use_fit()
    assert s.case.hole.friction_open == friction
    assert "Upload measured hookloads" in view.fit_text.object
    assert view.upload.value is None
    assert app.trajectory.upload is not dropper  # the survey dropper is a new, empty one
    assert s.detf is None and s.placement is None and s.sweep is None and s.result_cases == {}
    assert words in s.alert


def test_a_case_change_stops_a_run_of_the_old_well(app):
    """A run going when another case is opened is cancelled: its results would belong to the old well."""
    RESULTS.clear()
    assert app.session.update({"numerics.duration": 3.05})  # a case no earlier test ran: no cache hit
    saved = app.session.case_bytes()
    assert app.run()
    assert app.session.load_case_bytes(saved, "other_well.json"), app.session.alert
    assert app.runner.wait(120)
    assert app.session.detf is None and app.session.placement is None


# ------------------------------------------------------------------------------------------ 3. name and source
def test_each_new_survey_renames_the_case_until_the_user_types_a_name(app):
    """A first survey names the case after its file, a second survey after its own file; once the user has
    typed a name, a further survey keeps it. The description says which survey the case is on."""
    s = app.session
    assert s.upload_survey((SURVEYS / "mwd_contractor_m.csv").read_bytes(), "mwd_contractor_m.csv"), s.alert
    assert s.case.name == "mwd_contractor_m"
    assert s.upload_survey((SURVEYS / "gyro_units_row.tsv").read_bytes(), "gyro_units_row.tsv"), s.alert
    assert s.case.name == "gyro_units_row" and "gyro_units_row.tsv" in s.case.document["description"]
    app.trajectory.name_box.value = "Well 7/11-A4"
    assert s.case.name == "Well 7/11-A4"
    assert s.upload_survey((SURVEYS / "survey_las20.las").read_bytes(), "survey_las20.las"), s.alert
    assert s.case.name == "Well 7/11-A4" and "survey_las20.las" in s.case.document["description"]


def test_a_saved_case_keeps_its_surveys_file_name_and_notes(app):
    """Save a case after a survey upload, open it again: the survey's file name and the reader's notes come
    back (Trajectory tab and report), not 'case saved.json'; the description is the survey's, not the
    study's; the next survey renames a case that still bears its survey's name."""
    s = app.session
    assert s.upload_survey((SURVEYS / "compass_survey_report_ft.csv").read_bytes(),
                           "compass_survey_report_ft.csv"), s.alert
    notes = list(s.survey_notes)
    assert notes
    saved = s.case_bytes()
    doc = json.loads(saved)
    assert doc["survey"]["source"] == "compass_survey_report_ft.csv" and doc["survey"]["notes"] == notes
    assert "reconstructed" not in doc["description"].lower()
    app.reset()
    assert s.load_case_bytes(saved, "detf_case_compass.json"), s.alert
    assert s.survey_source == "compass_survey_report_ft.csv" and s.survey_notes == notes
    page = exports.report_html(s).decode()
    assert "compass_survey_report_ft.csv: " in page and "detf_case_compass.json" not in page
    assert all(n.split(" ")[0] in page for n in notes)
    assert "compass_survey_report_ft.csv" in app.trajectory.source.object.replace("\\", "")
    assert s.upload_survey((SURVEYS / "mwd_contractor_m.csv").read_bytes(), "mwd_contractor_m.csv"), s.alert
    assert s.case.name == "mwd_contractor_m"


# ------------------------------------------------------------------------------------------ 7. messages
def test_messages_belong_to_the_last_action(app):
    """"Study case restored" goes when a case is opened; the extension warning of a survey goes with "Use
    the last station as the bit depth"; a warning goes when the user presses Run."""
    s = app.session
    saved = s.case_bytes()
    app.reset()
    assert "restored" in s.alert
    assert s.load_case_bytes(saved, "other.json")
    assert "restored" not in s.alert and "opened" in s.alert
    short = "MD,Inc,Azi\n0,0,0\n1000,30,30\n2000,60,30\n3000,88,30\n3834,90,30\n"  # bit at 4134 m
    assert s.upload_survey(short.encode(), "short.csv"), s.alert
    assert "below the last station" in s.alert
    assert s.use_last_station_as_bit_depth(), s.alert
    assert "below the last station" not in s.alert
    s.notify("warning", "Nothing to export: no WOB comparison yet: press Run first")
    assert app.run(blocking=True)
    assert "Nothing to export" not in s.alert


def test_a_blank_frequency_follows_the_flow_rate_again(app):
    """With a catalogue tool the frequency follows the flow rate; a typed frequency overrides it, and
    blanking the box gives the frequency back to the flow rate (no 'a value is needed')."""
    osc = app.oscillator
    options = [k for k in osc.tool_pick.options.values() if k]
    assert options, "no catalogue tool fits the study hole"
    assert osc.pick_tool(options[0]), app.session.alert
    following = app.session.case.oscillator.frequency
    assert osc.type_text("frequency", f"{following + 3:g}"), app.session.alert
    assert app.session.case.oscillator.frequency == pytest.approx(following + 3)
    assert osc.type_text("frequency", ""), app.session.alert
    assert app.session.case.oscillator.frequency == pytest.approx(following)
    assert "frequency" not in app.session.case.document["oscillator"]


@pytest.mark.parametrize("text", ["20 furlongs", "5 kilo", "3 lbs/gal/s"])
def test_a_unit_that_does_not_exist_is_worded_for_the_driller(app, text):
    """A unit typed that pint does not know is refused in words (which unit, what to type), not with pint's
    exception name or the case's internal key."""
    assert not app.oscillator.type_text("force", text)
    alert = app.session.alert
    assert "Error" not in alert and "oscillator." not in alert, alert
    assert "Force amplitude" in alert


# ------------------------------------------------------------------------------------------ 4. recommendation
def test_the_recommendation_gives_md_inclination_and_joints_and_apply_moves_the_tool_to_a_connection(ran):
    """The results and the report give the recommended placement's MD, inclination and joint count (the
    engine's placement words for the tool moved there), not only the current position's; Apply recommended
    moves the tool to the connection nearest the recommendation (a whole number of joints of 9.14 m from the
    bit in the study's string) and says so; pressed again there, it is off."""
    from engine import study

    s, view = ran.session, ran.results
    rec = s.placement.recommendation
    before = s.case.oscillator.distance_from_bit
    moved = s.case.with_values({"oscillator.distance_from_bit": rec["distance_m"]})
    words = study.placement_words(moved, "si")
    expected_md = f"MD {words['md_m']:,.0f} m"
    assert expected_md in view.summary.object.replace("\\", "")
    assert f"inclination {words['inclination_deg']:.1f}°" in view.summary.object.replace("\\", "")
    page = exports.report_html(s).decode()
    assert expected_md in page and f"joint {words['joints_below']} from the bit" in page
    if abs(rec["distance_m"] - before) > 0.5:
        assert expected_md not in study.placement_words(s.case, "si")["text"]
    assert not view.apply_button.disabled
    try:
        assert s.apply_recommended(), s.alert
        d = s.case.oscillator.distance_from_bit
        assert d == pytest.approx(words["distance_from_bit_m"] - words["offset_m"])
        assert abs(d - rec["distance_m"]) <= 9.14 / 2 + 1e-9
        at = study.placement_words(s.case, "si")
        assert abs(at["offset_m"]) < 1e-6 and "at the connection above joint" in at["text"]
        assert "recommended placement" in s.alert and f"joint {at['joints_below']}" in s.alert
        assert view.apply_button.disabled
    finally:
        assert s.update({"oscillator.distance_from_bit": before})


# ------------------------------------------------------------------------------------------ 5. field units
def test_every_box_shows_its_quantity_by_one_rounding_rule(app):
    """In field units each number box shows its value with the decimals of its unit's rule (DECIMALS: ppg
    to 2, gpm to 0, ft to 1, ...), not five significant digits of a conversion (10.432 ppg, 554.76 gpm);
    the typed-unit note follows the same rule."""
    from dashboard import units as U

    app.session.units = "field"
    checked = 0
    for form in (app.operation, app.oscillator, app.trajectory):
        for name in form.FIELDS:
            dim = form._dimension(name)
            if dim in ("choice", "bool", "count"):
                continue
            rule = U.decimals(dim, "field")
            if rule is None or getattr(form, name) is None:
                continue
            text = form.widget(name).value
            assert len(text.partition(".")[2]) <= rule, (name, text, rule)
            assert float(text) == pytest.approx(getattr(form, name), abs=0.5 * 10 ** -rule + 1e-12), name
            checked += 1
    assert checked >= 10
    assert app.operation.widget("mud_density").value == U.fmt_number(app.operation.mud_density, decimals=2)
    assert app.operation.type_text("flow_rate", "35 L/s")
    assert "as 555 gpm" in app.session.alert and app.operation.widget("flow_rate").value == "555"


def test_the_tools_pulse_and_frequency_read_in_the_display_units(app):
    """The catalogue tool's line gives its pulse as a pump pressure (bar in SI, psi in field; never MPa) and
    its frequency by the rule (two decimals at most)."""
    import re

    osc = app.oscillator
    key = next(k for k in osc.tool_pick.options.values() if k)
    assert osc.pick_tool(key), app.session.alert
    for system, unit in (("si", "bar"), ("field", "psi")):
        app.session.units = system
        text = osc._tool.object
        assert "MPa" not in text and re.search(rf"pulse [\d,.]+ {unit}", text), text
        hz = re.search(r"Runs at \*\*([\d.]+) Hz", text).group(1)
        assert len(hz.partition(".")[2]) <= 2, text


def test_the_string_diagram_reads_od_in_pipe_units_with_a_legend_and_colours_by_kind(app):
    """The string diagram's OD axis is in inches in field units (mm in SI), it has a legend of the parts'
    kinds, and each kind keeps its colour when the rows are reordered."""
    import holoviews as hv

    from dashboard.plots.well import string_diagram
    from engine import study

    segs = study.segments_of(app.session.case, True)

    def colours(obj):
        rect = next(el for el in obj if isinstance(el, hv.Rectangles))
        return dict(hv.Store.lookup_options("bokeh", rect, "style").kwargs["cmap"])

    field = string_diagram(segs, "field", "bokeh", 201.0)
    fig = hv.render(field, backend="bokeh")
    assert fig.yaxis[0].axis_label == "OD (in)" and fig.legend and fig.legend[0].items
    assert fig.y_range.end == pytest.approx(max(s.component.od for s in segs) / 0.0254 / 2 * 1.35)
    assert hv.render(string_diagram(segs, "si", "bokeh", 201.0), backend="bokeh").yaxis[0].axis_label == "OD (mm)"
    reordered = string_diagram(list(reversed(segs)), "si", "bokeh", 201.0)
    assert colours(reordered) == colours(field)
    mpl = string_diagram(segs, "field", "matplotlib", 201.0)
    assert {el.label for el in mpl if isinstance(el, hv.Rectangles)} == {s.component.kind for s in segs}


def test_the_placement_range_boxes_follow_the_rounding_rule_and_sweep_the_exact_values(app):
    """The placement range in field units reads 246.1 ft (not 246.062992…), a study block's 2040 m reads
    6692.9 ft, and an untouched range still sweeps the exact SI ends; the same rule after a unit switch back."""
    from dashboard import units as U

    place = app.placement_settings
    app.session.units = "field"
    place.apply_study({"placement_start": 75.0, "placement_stop": 2040.0, "placement_step": 655.0})
    assert (place.start, place.stop) == (246.1, 6692.9)
    assert place.spec()["values"][0] == 75.0 and place.spec()["values"][-1] == 2040.0
    sweep = app.sweep_settings
    sweep.key = "drilling.rop_ref"  # a default range in another unit: 2-12 m/h -> 6.6-39.4 ft/h
    assert (sweep.start, sweep.stop) == (6.6, 39.4) and sweep.spec()["values"][0] == pytest.approx(2 / 3600)
    app.session.units = "si"
    assert (place.start, place.stop) == (75.0, 2040.0)
    for box in (place.start, place.stop, sweep.start, sweep.stop):
        assert len(repr(box).partition(".")[2]) <= U.decimals("length", "si"), box


def test_the_reports_case_table_reads_as_the_boxes_do(app):
    """In field units the report's inputs are in field units with the boxes' rounding (10.43 ppg, 476 gpm,
    659.4 ft), the string table by the same rule (lengths to 0.1 ft, pipe sizes to 0.001 in), never SI units."""
    import re

    from dashboard import units as U

    s = app.session
    s.units = "field"
    page = exports.report_html(s).decode()
    case_table = page[page.index("<h2>Case</h2>"):page.index("<h2>Survey: what the reader found")]
    cells = dict(re.findall(r"<tr><td>([^<]+)</td><td>([^<]+)</td></tr>", case_table))
    assert cells["Mud density"] == U.shown(s.case.mud.density, "density", "field") == "10.43 ppg"
    assert cells["Flow rate"] == app.operation.widget("flow_rate").value + " gpm"
    assert cells["Distance from bit"] == app.oscillator.widget("distance").value + " ft"
    assert not re.search(r"\d (kg/m³|L/s|kN|mm)\b", case_table), case_table
    string_table = page[page.index("String from the bit up"):page.index("<h2>Case</h2>")]
    assert re.search(r"<td class=num>6,781\.0</td>", string_table) and "<td class=num>4.276</td>" in string_table


def test_the_string_export_and_the_reports_pulse_are_in_field_units(app):
    """The string export's OD axis (SVG and CSV) is in inches in field units, and the report gives the
    catalogue tool's pulse and mean drop in psi (bar in SI), never MPa."""
    from dashboard import units as U

    s = app.session
    assert s.update({"oscillator.catalogue": "osc-675"}), s.alert
    s.units = "field"
    assert "OD (in)" in exports.export("string", "svg", s).decode()
    assert "OD (in)" in exports.export("string", "csv", s).decode().splitlines()[0]
    for system, unit in (("field", "psi"), ("si", "bar")):
        s.units = system
        page = exports.report_html(s).decode()
        pulse = U.shown(s.case.tool.pressure_drop, "pump_pressure", system)
        assert f"Pulse (peak to peak)</td><td>{pulse}</td>" in page and pulse.endswith(unit) and "MPa" not in page


# ------------------------------------------------------------------------------------------ 6. plots fit
def test_the_static_profile_follows_the_bit_to_a_shallower_depth(app):
    """The page's static profile (both linked panels, rendered to bokeh as the browser gets them) spans
    0-4134 m with the bit at 4134 m, and 0-2691 m after the bit moves to 2691 m (it kept 0-4134 m)."""
    from bokeh.document import Document
    from bokeh.models import Plot

    root = app.profile.__panel__().get_root(Document())

    def ranges():
        return [(f.x_range.start, f.x_range.end) for f in root.select({"type": Plot})]

    assert ranges() == [(0, pytest.approx(4134.0))] * 2
    assert app.session.update({"bit_depth": 2691.0}), app.session.alert
    assert ranges() == [(0, pytest.approx(2691.0))] * 2


def test_plan_and_section_keep_their_width_and_the_bit_inside_the_frame(app):
    """Plan view and vertical section put their legends below the axes (beside them, a legend took half of
    a half-page plot) and leave a margin round the path, so the bit's marker at the end of a survey is drawn
    whole; the PNG export's legends sit below each panel, not over the next."""
    import holoviews as hv
    from bokeh.models import Legend

    from dashboard.plots.well import trajectory_plots

    s = app.session
    text = "MD,Inc,Azi\n0,0,0\n1000,30,30\n2000,60,30\n3000,88,30\n4134,90,30\n"  # the bit at the last station
    assert s.upload_survey(text.encode(), "to_the_bit.csv"), s.alert
    plan, section, _ = trajectory_plots(s.trajectory, "si", "bokeh", bit_depth=s.case.bit_depth)
    for obj in (plan, section):
        fig = hv.render(obj, backend="bokeh")
        assert any(isinstance(m, Legend) for m in fig.below) and not any(isinstance(m, Legend) for m in fig.right)
        bit = next(el for el in obj if el.label == "bit")
        bx, by = float(bit.dimension_values(0)[0]), float(bit.dimension_values(1)[0])
        for lo, hi, v in ((fig.x_range.start, fig.x_range.end, bx), (fig.y_range.start, fig.y_range.end, by)):
            lo, hi = min(lo, hi), max(lo, hi)
            assert lo + 0.02 * (hi - lo) < v < hi - 0.02 * (hi - lo), (lo, v, hi)
    mpl = trajectory_plots(s.trajectory, "si", "matplotlib", bit_depth=s.case.bit_depth)[0]
    assert hv.Store.lookup_options("matplotlib", mpl, "plot").kwargs["legend_position"] == "bottom"


# ------------------------------------------------------------------------------------------ also
def test_the_librarys_oscillator_inserted_in_the_string_comes_with_a_warning(app):
    """The library's oscillator can go into the string table, but there it is dead weight (no pulse): the
    insert says so, and where the tool that pulses is set."""
    view = app.string
    name = next(n for n, e in view.library.items() if e.get("kind") == "oscillator")
    assert view.insert(name, -1), app.session.alert
    assert app.session.alert_kind == "warning" and "does not pulse" in app.session.alert
    assert "Oscillator & operation" in app.session.alert


def test_placing_further_up_is_worded_by_the_numbers():
    """A sweep whose last point is 1.4 % above the recommendation's DETF (the plateau rule passes over end
    points, so its own gain is 0): the words give that gain and its share, never 'gains nothing'."""
    from dashboard import sentences

    rec = {"distance_m": 150.0, "detf_N": 34000.0, "detf_err_N": 200.0, "plateau_min_N": 33000.0,
           "window_m": 60.0, "gain_further_up_N": 0.0, "peak_distance_m": 450.0, "peak_detf_N": 34476.0,
           "peak_window_min_N": 33500.0, "min_distance_m": 75.0}
    head, text = sentences.recommendation(rec, "si")
    assert "gains nothing" not in text
    assert "further up gains at most 0.48 kN (+1.4 %)" in text, text
    rec.update(peak_distance_m=100.0)  # the highest value nearer the bit: not 'further up'
    assert "further up gains at most 0.00 kN (+0.0 %)" in sentences.recommendation(rec, "si")[1]
