"""The dashboard in a real browser (Chromium via pytest-playwright) against a real `panel serve` process.

Each test opens a fresh page (a new session), shortens the runs through the UI itself (Advanced numerics:
1 s discarded, 3 s simulated; 4 placements; 2 sweep points) and checks what a user would see. Screenshots
go to /tmp/detf-browser/ (DETF_SCREENSHOTS).
"""
from __future__ import annotations

import re
import time
from pathlib import Path

import pytest
from playwright.sync_api import expect

pytestmark = pytest.mark.browser

DATA = Path(__file__).resolve().parents[1] / "data"
GOOD = DATA / "surveys" / "mwd_contractor_m.csv"
LAS = DATA / "surveys" / "survey_las20.las"
BAD = DATA / "dashboard" / "md_not_increasing.csv"
LOAD_TIMEOUT = 90_000
RUN_TIMEOUT = 150_000


def open_app(page, url):
    """Open the app and start collecting console errors, page errors, failed requests and any request
    leaving the server (a rig site has no internet) into page.detf_errors."""
    errors = []
    host = url.split("/")[2]
    page.on("console", lambda m: errors.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
    page.on("requestfailed", lambda r: errors.append(f"request failed: {r.url} ({r.failure})"))
    page.on("request", lambda r: errors.append(f"external request: {r.url}")
            if r.url.startswith("http") and r.url.split("/")[2] != host else None)
    page.detf_errors = errors
    page.goto(url)
    page.get_by_text("Press Run to simulate the case").wait_for(timeout=LOAD_TIMEOUT)
    return page


def tab(page, name):
    page.locator(".bk-tab", has_text=name).first.click()  # bokeh tabs carry no ARIA role
    page.wait_for_timeout(400)


def set_number(page, css_class, value):
    box = page.locator(f".{css_class} input").first
    box.fill(str(value))
    box.press("Enter")
    page.wait_for_timeout(300)


def quick_settings(page, frequency=None, duration=3):
    """Short runs, set through the UI the way a user would (transient before duration: it must stay shorter)."""
    tab(page, "Oscillator & operation")
    page.get_by_text("Advanced: numerics").click()
    page.wait_for_timeout(300)
    set_number(page, "detf-transient", 1)
    set_number(page, "detf-duration", duration)
    set_number(page, "detf-placement-count", 4)
    if frequency is not None:
        set_number(page, "detf-frequency", frequency)
    tab(page, "Parameter sweep")
    set_number(page, "detf-sweep-count", 2)


def run_and_wait(page):
    page.get_by_role("button", name="Run", exact=True).click()
    page.get_by_text("Done in").wait_for(timeout=RUN_TIMEOUT)


def test_page_loads_without_console_errors(page, server_url, shots):
    """The page loads on the study case, ready to run, and the console stays clean (all assets local)."""
    open_app(page, server_url)
    page.get_by_role("button", name="Run", exact=True).wait_for()
    for name in ("Trajectory", "String", "Oscillator & operation", "Parameter sweep", "Static profile",
                 "Torque & drag", "Where the gain comes from", "Design map & uncertainty", "Results"):
        tab(page, name)
    page.wait_for_timeout(1000)
    shots(page, "01_loaded")
    assert page.detf_errors == []


def test_survey_upload_good_then_bad(page, server_url, shots):
    """A contractor's MWD export uploads and its stations show; then a file with MD going backwards is
    refused with a message naming the row, and the previous (good) trajectory stays."""
    open_app(page, server_url)
    tab(page, "Trajectory")
    dropper = page.locator(".detf-survey-dropper input.detf-drop-input")
    dropper.set_input_files(str(GOOD))
    page.get_by_text("Survey 'mwd_contractor_m.csv' loaded").wait_for(timeout=30_000)
    page.get_by_text("mwd_contractor_m.csv —").wait_for()
    shots(page, "02_survey_good")
    dropper.set_input_files(str(BAD))
    alert = page.get_by_text("refused, previous trajectory kept")
    alert.wait_for(timeout=30_000)
    text = alert.inner_text()
    assert "row" in text and "MD" in text
    assert page.get_by_text("mwd_contractor_m.csv —").is_visible()
    shots(page, "03_survey_bad")
    assert page.detf_errors == []


def test_las_survey_is_accepted_at_the_upload_box(page, server_url, shots):
    """A LAS 2.0 survey (browsers give .las no MIME type) passes the upload box and its stations show;
    the dropper is not refusing it by type."""
    open_app(page, server_url)
    tab(page, "Trajectory")
    page.locator(".detf-survey-dropper input.detf-drop-input").set_input_files(str(LAS))
    page.get_by_text("Survey 'survey_las20.las' loaded").wait_for(timeout=30_000)
    page.get_by_text("survey_las20.las —").wait_for()
    assert not page.get_by_text("File is of invalid type").is_visible()
    shots(page, "02b_survey_las")
    assert page.detf_errors == []


def test_out_of_range_and_units_in_number_boxes(page, server_url, shots):
    """Friction 2 typed in a box gives the engine's red message and the box reverts to 0.35; '13.5klbf' in
    Slide WOB (kN) becomes 60.05 kN with a note; field units show rounded values (659.4 ft)."""
    open_app(page, server_url)
    tab(page, "Oscillator & operation")
    set_number(page, "detf-friction-open", 2)
    page.get_by_text("is above the allowed maximum 1 (SI). Allowed: 0 to 1").wait_for(timeout=10_000)
    page.wait_for_timeout(300)
    assert page.locator(".detf-friction-open input").first.input_value() == "0.35"
    shots(page, "08_out_of_range")
    set_number(page, "detf-wob", "13.5klbf")
    page.get_by_text("as 60.05 kN").wait_for(timeout=10_000)
    assert page.locator(".detf-wob input").first.input_value() == "60.05"
    page.get_by_text("Field (ft, klbf)").click()
    expect(page.locator(".detf-distance input").first).to_have_value("659.4", timeout=15_000)
    shots(page, "08_field_units")
    assert page.detf_errors == []


def round_trip(page, value=2, switch_tab=True):
    """Seconds for a server round trip: type an out-of-range friction and wait for the server's refusal.
    (The tabs are prebuilt, so only an answer computed by the server proves the websocket is alive.)
    `switch_tab=False`: the page is already on the Oscillator & operation tab (a ping repeated at 4 Hz)."""
    if switch_tab:
        tab(page, "Oscillator & operation")
    box = page.locator(".detf-friction-open input").first
    box.fill(str(value))
    t0 = time.perf_counter()
    box.press("Enter")
    # The message names the value typed, so each round trip waits for its own answer.
    page.get_by_text(f"Friction, open hole: {float(value)} is above the allowed maximum 1 (SI)").first.wait_for(
        timeout=30_000)
    return time.perf_counter() - t0


def test_oversized_survey_is_refused_without_dropping_the_connection(page, server_url, tmp_path):
    """A 6 MB file is refused in the browser (limit 5 MB) with a message, and the server still answers this
    session (a round trip through a number box). The server-side cap is tested without a browser
    (tests/dashboard/test_hostile_input.py: a client that skips the browser's check)."""
    big = tmp_path / "huge_survey.csv"
    big.write_bytes(b"MD,Inc,Azi\n" + b"0,0,0\n" * (6 * 1024 * 1024 // 6))
    sent = []  # bytes of each websocket message the page sends from the upload on
    page.on("websocket", lambda ws: ws.on("framesent", lambda frame: sent.append(len(frame))))
    open_app(page, server_url)
    tab(page, "Trajectory")
    page.wait_for_timeout(500)
    sent.clear()
    page.locator(".detf-survey-dropper input.detf-drop-input").set_input_files(str(big))
    page.get_by_text("'huge_survey.csv' refused, previous trajectory kept: more than 5 MB").wait_for(timeout=20_000)
    page.get_by_text("— 150 stations").first.wait_for(timeout=5_000)  # the study survey kept
    page.wait_for_timeout(1000)
    assert sum(sent) < 100_000, sum(sent)  # refused before a part was sent (a part is 500 kB)
    assert round_trip(page) < 10


def test_run_shows_results_and_exports_download(page, server_url, shots):
    """Run completes with progress, the four plot families get data, and exports download: the placement
    plot as PNG and the one-page report as HTML."""
    open_app(page, server_url)
    quick_settings(page)
    shots(page, "04_settings")
    run_and_wait(page)
    page.get_by_text("Recommended placement:").wait_for()
    page.get_by_text("DETF at 201 m:").wait_for()
    assert page.locator("canvas").count() >= 2
    page.wait_for_timeout(800)
    shots(page, "05_results")
    with page.expect_download(timeout=60_000) as dl:
        page.locator(".detf-export-placement").click()
    png = Path(dl.value.path()).read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n", dl.value.suggested_filename
    assert dl.value.suggested_filename.endswith(".png")
    with page.expect_download(timeout=60_000) as dl:
        page.get_by_text("One-page report (HTML)").click()
    report = Path(dl.value.path()).read_text()
    assert "Recommended placement" in report and "<svg" in report
    for name in ("Parameter sweep", "Static profile"):
        tab(page, name)
        page.wait_for_timeout(800)
        shots(page, f"06_{name.split()[0].lower()}")
    # After switching tabs, exports still download (here the static profile's CSV, then the placement's).
    page.locator("select:visible").filter(has_text="PNG image").first.select_option(label="CSV data")
    page.wait_for_timeout(500)
    with page.expect_download(timeout=60_000) as dl:
        page.locator(".detf-export-profile").click()
    assert dl.value.suggested_filename.endswith(".csv"), dl.value.suggested_filename
    tab(page, "Results")
    with page.expect_download(timeout=60_000) as dl:
        page.locator(".detf-export-placement").click()
    assert dl.value.suggested_filename.endswith(".png")
    # A unit switch and back, and the study case restored: still no console error or failed request.
    # A wait, not a timing (bench_dashboard.py measures the switch): at load 7-8 it took 4-11 s on this
    # machine before and after the switch was batched, most of it in the browser.
    page.get_by_text("Field (ft, klbf)").click()
    page.get_by_text("klbf with the tool").wait_for(timeout=30_000)
    page.get_by_text("SI (m, kN)").click()
    page.get_by_text("kN with the tool").wait_for(timeout=30_000)
    page.get_by_role("button", name="Back to the study case").click()
    page.get_by_text("Study case restored").wait_for(timeout=10_000)
    page.wait_for_timeout(800)
    shots(page, "06_after_reset")
    assert page.detf_errors == []


@pytest.mark.slow  # a two-session load measurement (≈ 10-25 s): in CI's slow run
def test_two_sessions_run_at_once(browser, server_url, shots):
    """Two browser sessions run different studies at the same time; the second's widget round trips stay
    short while the runs are in flight, and both finish.

    The bound is generous for a loaded 2-core machine (2 s, or twice the idle round trip) and still far below
    what a session saw when a run's results were published by rebuilding its HoloViews plots on the shared
    event loop: about 5 s on a quiet machine, 13 s on a loaded one."""
    pages = []
    for freq in (17, 19):
        context = browser.new_context(viewport={"width": 1400, "height": 900})
        p = open_app(context.new_page(), server_url)
        quick_settings(p, frequency=freq, duration=30)  # runs of some seconds: round trips overlap them
        pages.append(p)
    a, b = pages
    idle = round_trip(b, 3)  # b's tab built (tabs are built on first visit) and its idle round trip known
    a.get_by_role("button", name="Run", exact=True).click()
    a.get_by_text(re.compile(r"\(step \d/2\)")).first.wait_for(timeout=30_000)  # a's run has started
    b.get_by_role("button", name="Run", exact=True).click()
    t0 = time.time()
    # While runs are in flight, b's session answers widget edits promptly: the event loop is not held by the
    # solver threads nor by a run's results arriving. Measured until the first run ends (at least once).
    busy = [round_trip(b)]
    while len(busy) < 8 and not any(p.get_by_text("Done in").count() for p in pages):
        busy.append(round_trip(b, 4 + len(busy)))
    assert max(busy) < max(2.0, 2 * idle), (busy, idle)
    for p in pages:
        p.get_by_text("Done in").wait_for(timeout=RUN_TIMEOUT)
    shots(a, "07_session_a")
    shots(b, "07_session_b")
    for p in pages:
        assert p.detf_errors == []
        p.context.close()
    assert time.time() - t0 < RUN_TIMEOUT / 1000


SAMPLER = """() => {
    // Every 20 ms: points on the placement plot, samples on the WOB plot, and whether a run goes on (Run is
    // disabled while it does), read from the page's Bokeh models.
    const doc = Bokeh.documents[0];
    const models = [...(doc._all_models ? doc._all_models.values() : doc.all_models)];
    const run = models.find(m => m.label === "Run");
    const pts = doc.get_model_by_name("detf-placement-points"), wob = doc.get_model_by_name("detf-wob-tool");
    window.__detf_samples = [];
    window.__detf_sampler = setInterval(() => window.__detf_samples.push(
        [pts.data.x.length, wob.data.x.length, run.disabled]), 20);
}"""


def test_run_streams_the_wob_comparison_first_then_each_placement_point(page, server_url):
    """A Run draws its results as they finish: while it goes on the WOB comparison is on screen first, then the
    placement curve fills in (some but not all of its 16 points shown at some moment), and at the end all 16.
    Read from the page's own Bokeh models, sampled every 20 ms; no clock is asserted. (The accuracy-controlled
    runs of the study case end at different times, so the points arrive over a second or more; before the
    results streamed, the plots stayed as they were until the whole Run ended.)"""
    open_app(page, server_url)
    tab(page, "Oscillator & operation")
    set_number(page, "detf-frequency", 16.5)  # a case no other test runs: not a cache hit
    tab(page, "Results")
    page.evaluate(SAMPLER)
    page.get_by_role("button", name="Run", exact=True).click()
    page.get_by_text("Done in").wait_for(timeout=RUN_TIMEOUT)
    page.wait_for_timeout(500)
    samples = page.evaluate("() => { clearInterval(window.__detf_sampler); return window.__detf_samples; }")
    running = [(n, w) for n, w, busy in samples if busy]
    assert running, "no sample while the run went on"
    assert samples[-1][0] == 16, samples[-1]  # the whole curve at the end
    partial = [n for n, w in running if 0 < n < 16]
    assert partial, f"the placement curve never showed some but not all points while running: {sorted(set(running))}"
    # The WOB comparison was on screen before the first placement point.
    assert all(w > 0 for n, w in running if n > 0), sorted(set(running))
    assert any(w > 0 and n == 0 for n, w in running), sorted(set(running))
    assert page.detf_errors == []


def _colourful_fraction(locator, spread: int = 12) -> float:
    """Share of a pane's screenshot pixels that are coloured (max − min channel > spread; greys have 0): a
    placeholder (white, grey hint, black axes) has almost none; a filled heat map or a pale band has many."""
    import io

    import numpy as np
    from PIL import Image

    img = Image.open(io.BytesIO(locator.screenshot())).convert("RGB")
    px = np.asarray(img, dtype=int).reshape(-1, 3)
    return float(np.mean(px.max(axis=1) - px.min(axis=1) > spread))


def test_design_map_and_uncertainty_band_render(page, server_url, shots):
    """The Design map tab: a 3 × 2 map and a 3-sample uncertainty study on short runs; the heat map (colour
    grid) and the band appear where the placeholders were, the summary names the best cell and the P10
    placement, runs are said to go to this machine, and the console stays clean."""
    page.set_default_navigation_timeout(LOAD_TIMEOUT)  # seven tabs are built at load: slow on a loaded machine
    open_app(page, server_url)
    quick_settings(page)
    tab(page, "Design map & uncertainty")
    page.get_by_text(re.compile(r"Runs go to:.*this machine")).wait_for()
    heat, band = page.locator(".detf-heat-map").first, page.locator(".detf-band").first
    heat.locator("canvas").first.wait_for(timeout=LOAD_TIMEOUT)
    page.wait_for_timeout(800)
    assert _colourful_fraction(heat) < 0.01 and _colourful_fraction(band) < 0.01
    set_number(page, "detf-map-x-count", 3)
    set_number(page, "detf-map-y-count", 2)
    set_number(page, "detf-map-samples", 3)
    page.get_by_role("button", name="Run map").click()
    page.get_by_text("Done in").wait_for(timeout=RUN_TIMEOUT)  # the map's status (the main one says Ready)
    page.get_by_text("Best cell:").wait_for(timeout=30_000)
    page.get_by_role("button", name="Run uncertainty").click()
    page.get_by_text("Judged by P10").wait_for(timeout=RUN_TIMEOUT)
    page.wait_for_timeout(1500)
    shots(page, "10_design_map")
    assert _colourful_fraction(heat) > 0.2  # the colour grid fills most of the pane
    assert _colourful_fraction(band) > 0.05  # the P10–P90 band fills part of the plot
    assert page.detf_errors == []


def test_survey_upload_shows_its_progress_and_offers_cancel(page, server_url):
    """A survey upload says where it is (parts received, reading, then read in N s, with the bar) beside a
    Cancel button that is live only while the upload goes on; the trajectory is the new survey's after it."""
    open_app(page, server_url)
    tab(page, "Trajectory")
    status = page.locator(".detf-upload-status-survey").first
    cancel = page.locator(".detf-cancel-upload-survey button").first
    assert cancel.is_disabled()
    page.locator(".detf-survey-dropper input.detf-drop-input").set_input_files(str(GOOD))
    page.get_by_text("mwd_contractor_m.csv —").wait_for(timeout=60_000)
    shown = lambda: status.evaluate("el => (el.shadowRoot || el).innerHTML")  # noqa: E731 (text in its shadow root)
    deadline = time.time() + 10
    while "read in" not in shown() and time.time() < deadline:
        page.wait_for_timeout(100)
    text = shown()
    assert "read in" in text, text
    assert 'value="100"' in text and "mwd_contractor_m.csv" in text
    assert cancel.is_disabled()
    assert page.detf_errors == []
