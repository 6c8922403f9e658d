"""The well-plan output in a real browser: what the screen shows belongs to the case shown.

The plots are read from the page's own Bokeh document (the models BokehJS draws), not from the server's
Python objects: a marker or legend the server computed but the page never got fails these tests.
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest
from playwright.sync_api import expect

from browser.test_app_browser import LOAD_TIMEOUT, open_app, quick_settings, run_and_wait, set_number, tab

pytestmark = pytest.mark.browser

SHORT_SURVEY = "MD,Inc,Azi\n0,0,0\n1000,30,30\n2000,60,30\n3000,88,30\n3834,90,30\n"  # bit at 4134 m: 300 m below

# Every visible Span (HoloViews VLine) of one line dash in the page's Bokeh documents: [location, ...].
SPANS_JS = """(dash) => {
  const out = [];
  for (const doc of Bokeh.documents) for (const m of doc.all_models) {
    if (m.constructor.__name__ !== "Span" || !m.visible) continue;
    const d = Array.isArray(m.line_dash) ? m.line_dash.join(",") : String(m.line_dash);
    if (d === dash) out.push(m.location);
  }
  return out;
}"""
# The labels of every legend item in the page's Bokeh documents.
LEGEND_JS = """() => {
  const out = [];
  for (const doc of Bokeh.documents) for (const m of doc.all_models) {
    if (m.constructor.__name__ !== "Legend" || !m.visible) continue;
    for (const it of m.items) {
      const l = it.label;
      if (l && typeof l === "object" && l.field) {  // one entry per distinct value of the renderer's column
        const col = it.renderers.length ? it.renderers[0].data_source.data[l.field] : [];
        out.push(...new Set(Array.from(col ?? [])));
      } else out.push(l && typeof l === "object" ? (l.value ?? "") : String(l));
    }
  }
  return out;
}"""


def _dashdot(page):
    # Bokeh spells "dashdot" as a dash pattern [6, 4, 2, 4].
    return page.evaluate(SPANS_JS, "6,4,2,4") or page.evaluate(SPANS_JS, "dashdot")


def _wait_for(page, check, timeout=15.0):
    """Poll `check()` until it is true or `timeout` s pass (the page updates asynchronously); its last value."""
    import time

    end = time.time() + timeout
    while True:
        value = check()
        if value or time.time() > end:
            return value
        page.wait_for_timeout(250)


def test_profile_marker_moves_with_the_tool_on_screen(page, server_url, shots):
    """Item 1: moving the tool 201 -> 350 m from the bit moves the static profile's dash-dot oscillator
    marker on screen to MD 4134 − 350 = 3784 m (it stayed at 3933 m, one edit behind)."""
    open_app(page, server_url)
    tab(page, "Static profile")
    assert _wait_for(page, lambda: 3933.0 in _dashdot(page), timeout=60.0), _dashdot(page)
    tab(page, "Oscillator & operation")
    set_number(page, "detf-distance", 350)
    tab(page, "Static profile")
    moved = _wait_for(page, lambda: (lambda m: bool(m) and all(abs(x - 3784.0) < 1e-6 for x in m))(_dashdot(page)))
    shots(page, "i6_01_profile_marker")
    assert moved, _dashdot(page)
    assert page.detf_errors == []


def test_case_name_box_names_the_exports(page, server_url):
    """Item 2: a well name typed on the Trajectory tab goes into the case; the export file names carry it."""
    open_app(page, server_url)
    tab(page, "Trajectory")
    box = page.locator(".detf-case-name input").first
    box.fill("Well A-12")
    box.press("Enter")
    page.wait_for_timeout(800)
    with page.expect_download(timeout=60_000) as dl:
        page.locator(".detf-save-case").first.click()
    assert json.loads(Path(dl.value.path()).read_text())["name"] == "Well A-12"
    assert "Well_A_12" in dl.value.suggested_filename
    assert page.detf_errors == []


def test_placement_family_has_a_legend_on_screen(page, server_url, shots):
    """Item 3: a placement sweep for two shock-tool stiffnesses shows a legend on screen naming each curve
    with its value and unit."""
    open_app(page, server_url)
    quick_settings(page)
    tab(page, "Oscillator & operation")
    page.locator("select:visible", has_text="Shock-tool stiffness").first.select_option(label="Shock-tool stiffness")
    values = page.get_by_placeholder("e.g. 20, 40").locator("visible=true").first
    values.fill("20, 40")
    values.press("Enter")
    page.wait_for_timeout(300)
    run_and_wait(page)
    page.wait_for_timeout(1500)
    shots(page, "i6_03_family_legend")
    labels = page.evaluate(LEGEND_JS)
    assert "Shock-tool stiffness 20 MN/m" in labels and "Shock-tool stiffness 40 MN/m" in labels, labels
    assert page.detf_errors == []


def test_short_survey_offers_its_last_station_as_the_bit_depth(page, server_url, tmp_path, shots):
    """Item 4: a survey ending 300 m above the bit says the trajectory is extended 300 m and offers one
    click to put the bit at the last station (3834 m); the bit-depth box then shows 3834."""
    survey = tmp_path / "short_well.csv"
    survey.write_text(SHORT_SURVEY)
    open_app(page, server_url)
    tab(page, "Trajectory")
    page.locator(".detf-survey-dropper input.detf-drop-input").set_input_files(str(survey))
    page.get_by_text("300 m below the last station").wait_for(timeout=30_000)
    page.get_by_role("button", name="Use the last survey station as the bit depth").click()
    expect(page.locator(".detf-bit-depth input").first).to_have_value("3834", timeout=15_000)
    shots(page, "i6_04_bit_depth")
    assert page.detf_errors == []


def test_trajectory_and_string_tabs_export_their_data(page, server_url):
    """Item 5: the Trajectory tab exports its stations as CSV with TVD, N, E, DLS and the vertical section;
    the String tab has its own Export button."""
    open_app(page, server_url)
    tab(page, "Trajectory")
    page.locator("select:visible").filter(has_text="PNG image").first.select_option(label="CSV data")
    page.wait_for_timeout(500)
    with page.expect_download(timeout=60_000) as dl:
        page.locator(".detf-export-trajectory").first.click()
    header = Path(dl.value.path()).read_text().splitlines()[0]
    for col in ("MD (m)", "TVD (m)", "North (m)", "East (m)", "DLS", "Vertical section"):
        assert col in header, header
    tab(page, "String")
    with page.expect_download(timeout=60_000) as dl:
        page.locator(".detf-export-string").first.click()
    assert dl.value.suggested_filename.endswith(".png")
    assert page.detf_errors == []


def test_open_case_restores_the_sweep_setup(page, server_url, tmp_path):
    """Item 7: a case file with a `study` block (placement 100-400 m every 50 m) opened in the sidebar
    shows that range in the placement-sweep boxes (7 points), so Run makes the same plot again."""
    from engine.case import load_case

    case = load_case(Path(__file__).resolve().parents[2] / "data" / "cases" / "study.json")
    doc = dict(case.document, study={"placement_start": 100.0, "placement_stop": 400.0, "placement_step": 50.0})
    path = tmp_path / "with_study.json"
    path.write_text(json.dumps(doc))
    open_app(page, server_url)
    page.locator(".detf-case-dropper input.detf-drop-input").set_input_files(str(path))
    page.get_by_text("opened").first.wait_for(timeout=LOAD_TIMEOUT)
    tab(page, "Oscillator & operation")
    page.wait_for_timeout(800)
    assert page.locator(".detf-placement-start input").first.input_value() == "100"
    assert page.locator(".detf-placement-stop input").first.input_value() == "400"
    assert page.locator(".detf-placement-count input").first.input_value() == "7"
    assert page.detf_errors == []


def test_apply_recommended_and_a_stale_run_on_screen(page, server_url, shots):
    """After a Run the Results tab gives the recommended placement's MD and joint count and an **Apply
    recommended** button; pressing it puts the tool at that connection (the distance box changes and the
    message says where); a later WOB edit makes the Results tab say which input changed since the run, and
    the downloaded report is stamped STALE with it."""
    open_app(page, server_url)
    quick_settings(page)
    run_and_wait(page)
    tab(page, "Results")
    page.get_by_text("There the tool's lower end is").first.wait_for(timeout=30_000)
    button = page.get_by_role("button", name="Apply recommended")
    expect(button).to_be_enabled(timeout=15_000)
    button.click()
    page.get_by_text("Tool moved to the recommended placement").first.wait_for(timeout=15_000)
    expect(button).to_be_disabled(timeout=15_000)
    tab(page, "Oscillator & operation")
    distance = float(page.locator(".detf-distance input").first.input_value())
    assert abs(distance % 9.14) < 0.05 or abs(distance % 9.14 - 9.14) < 0.05, distance  # whole joints from the bit
    set_number(page, "detf-wob", 70)
    tab(page, "Results")
    page.get_by_text("The inputs changed since this run").first.wait_for(timeout=15_000)
    assert "Slide WOB" in page.get_by_text("The inputs changed since this run").first.text_content()
    with page.expect_download(timeout=120_000) as dl:
        page.get_by_role("button", name="One-page report (HTML)").click()
    report = Path(dl.value.path()).read_text()
    assert "STALE" in report and "Slide WOB (target)" in report
    shots(page, "i21_apply_recommended")
    assert page.detf_errors == []
