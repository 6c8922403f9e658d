"""The Rig data tab in real Chromium against `panel serve`: a case and a drilling log uploaded as a user would,
Analyse, the summary, the four plots and Use this friction; the console stays clean."""
from __future__ import annotations

import json
import re

import pytest

from browser.test_app_browser import LOAD_TIMEOUT, RUN_TIMEOUT, open_app, tab
from support import rig_log as R

pytestmark = pytest.mark.browser

CASE_DROPPER = ".detf-case-dropper input.detf-drop-input"


def test_rig_data_tab_analyses_an_uploaded_log(page, server_url, tmp_path):
    cols, _ = R.drilling_log(start=1750.0, stands=2)
    log = tmp_path / "rig log.csv"
    R.write_csv(log, cols, "field")
    doc = R.case_document(float(cols["hole_depth"].max()))
    doc["oscillator"] = {"distance_from_bit": "100 m", "force_amplitude": "20 kN", "frequency": "15 Hz",
                         "shock_tool_stiffness": "2e7 N/m"}
    case = tmp_path / "rigwell.json"
    case.write_text(json.dumps(doc))
    page.set_default_navigation_timeout(LOAD_TIMEOUT)
    open_app(page, server_url)
    page.locator(CASE_DROPPER).set_input_files(str(case))
    page.get_by_text("opened: Rig-data test well").first.wait_for(timeout=30_000)
    tab(page, "Rig data")
    page.locator(".detf-rig-upload input.detf-drop-input").set_input_files(str(log))
    page.get_by_text(re.compile(r"samples from rig log\.csv")).first.wait_for(timeout=30_000)
    page.locator(".detf-rig-analyse button").click()
    page.get_by_text("Friction log:").first.wait_for(timeout=RUN_TIMEOUT)
    for words in ("Sliding:", "Block weight 3"):  # 350 kN of block and top drive
        page.get_by_text(words).first.wait_for(timeout=5_000)
    page.get_by_text(re.compile(r"^Done in [\d.]+ s")).first.wait_for(timeout=30_000)  # after the plots' update
    page.wait_for_timeout(1500)
    page.screenshot(path="/tmp/rig.png", full_page=True)
    page.locator(".detf-rig-use button").click()
    page.get_by_text(re.compile(r"Open-hole friction factor 0\.\d+ from the drilling log set in the case")).first \
        .wait_for(timeout=30_000)
    assert not page.detf_errors, page.detf_errors


def test_real_witsml_log_uploads_in_chunks(page, server_url, tmp_path):
    """The 3.75 MB Volve WITSML log (above the server's 2 MB websocket message) uploads in chunks and is read,
    its 10 000 samples and its name shown."""
    import gzip

    from conftest import REPO

    xml = tmp_path / "GenTime.xml"
    xml.write_bytes(gzip.decompress(
        (REPO / "tests" / "data" / "rigdata" / "volve_F-9A_GenTime_00002.witsml1411.xml.gz").read_bytes()))
    page.set_default_navigation_timeout(LOAD_TIMEOUT)
    open_app(page, server_url)
    tab(page, "Rig data")
    page.locator(".detf-rig-upload input.detf-drop-input").set_input_files(str(xml))
    page.get_by_text(re.compile(r"10,000 samples from GenTime\.xml \(WITSML 1\.4\.1\.1 log 'GenTime'")).first \
        .wait_for(timeout=60_000)
    assert not page.detf_errors, page.detf_errors
