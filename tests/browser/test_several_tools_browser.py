"""A case with two tools in a real browser: open it, pick tool 2, move it, Run, and read both tools on the Results
tab and in the downloaded report.

The case is data/cases/study_two_tools.json as the dashboard's Save writes it (survey inline: an opened case may
not name a survey file), with short runs (3 s simulated, 1 s discarded) and few sweep points in its `study`
block, which the dashboard's sweep settings take from an opened case."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from browser.test_app_browser import LOAD_TIMEOUT, RUN_TIMEOUT, open_app, set_number, tab

pytestmark = pytest.mark.browser

REPO = Path(__file__).resolve().parents[2]
CASE_DROPPER = ".detf-case-dropper input.detf-drop-input"


def short_two_tool_case(path: Path) -> Path:
    from engine.case import load_case

    doc = load_case(REPO / "data" / "cases" / "study_two_tools.json").document
    doc["numerics"] = dict(doc["numerics"], duration=3.0, transient=1.0)
    doc["study"] = {"placement_start": 100.0, "placement_stop": 250.0, "placement_step": 50.0,
                    "sweep_param": "drilling.wob", "sweep_values": [50e3, 70e3]}
    path.write_text(json.dumps(doc))
    return path


def test_two_tools_open_edit_run_and_report(page, server_url, tmp_path, shots):
    """Open the two-tool case; the Oscillator tab's selector names both tools; tool 2 selected and moved to 300 m
    moves it alone; Run gives the DETF of the set and what each tool adds on the Results tab, and the report
    has a row per tool, with no `oscillators[i]` anywhere."""
    open_app(page, server_url)
    page.locator(CASE_DROPPER).set_input_files(str(short_two_tool_case(tmp_path / "study_two_tools.json")))
    page.get_by_text("opened: Study well with two oscillators").first.wait_for(timeout=LOAD_TIMEOUT)
    tab(page, "Oscillator & operation")
    select = page.locator(".detf-tool-select select")
    select.wait_for(timeout=10_000)
    assert select.locator("option").all_inner_texts() == ["Tool 1 (lower), 201 m from the bit",
                                                           "Tool 2 (upper), 276 m from the bit"]
    select.select_option(label="Tool 2 (upper), 276 m from the bit")
    box = page.locator(".detf-distance input").first
    page.wait_for_function("(el) => el.value === '276'", arg=box.element_handle(), timeout=10_000)
    set_number(page, "detf-distance", 300)
    page.locator(".detf-tool-select option", has_text="Tool 2 (upper), 300 m from the bit").wait_for(
        state="attached", timeout=10_000)
    select.select_option(index=0)
    page.wait_for_function("(el) => el.value === '201'", arg=box.element_handle(), timeout=10_000)  # tool 1 stays
    shots(page, "several_tools_01_oscillator_tab")

    page.get_by_role("button", name="Run", exact=True).click()
    page.get_by_text("Done in").wait_for(timeout=RUN_TIMEOUT)
    tab(page, "Results")
    page.get_by_text("DETF of the 2 tools (201 m and 300 m from the bit)").wait_for(timeout=10_000)
    for name in ("Tool 1 (lower), 201 m from the bit: adds", "Tool 2 (upper), 300 m from the bit: adds"):
        page.get_by_text(name).wait_for(timeout=10_000)
    shots(page, "several_tools_02_results")

    with page.expect_download(timeout=90_000) as dl:
        page.get_by_text("One-page report (HTML)").click()
    report = Path(dl.value.path()).read_text()
    table = report.split("<table class='tools'>", 1)[1].split("</table>", 1)[0]
    assert "<td>Tool 1 (lower)</td>" in table and "<td>Tool 2 (upper)</td>" in table
    assert "<td>300</td>" in table and "<td>201</td>" in table and table.count(" kN</td>") == 2  # what each adds
    assert "oscillators[" not in report and "STALE" not in report
    assert page.detf_errors == []
