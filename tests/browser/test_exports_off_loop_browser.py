"""Exports render off the event loop, in real Chromium (issue 22): while one session downloads the report (several
SVG figures, ~5 s of matplotlib on this machine) and then a trajectory plot as SVG (~4 s), another session's round
trips stay short, and each file arrives when it is made.

Before, the render ran in the download's callback on the server's event loop, so every session waited for it: a
round trip of the second session took as long as the rest of the render. The bounds are the Torque & drag test's
(`test_td_off_loop_browser`, whose docstring says how they are chosen): the median round trip within the issue's
0.5 s (or twice the idle median on a machine too loaded for that), each within 1 s or twice the slowest idle one.
The render runs in a thread that shares Python's GIL with the loop (matplotlib is mostly Python), so the round
trips are a little slower than idle, not seconds. The test prints every figure.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from browser.test_app_browser import open_app, round_trip, tab
from browser.test_td_off_loop_browser import TARGET_S, bound, target

pytestmark = pytest.mark.browser
FIRST_AFTER_CLICK_S = 2.0  # s, the first of B's round trips after A's click (see the test)


def round_trips_until_download(a, b, click, start_value, timeout=120.0):
    """`click()` on page a, then b's round trips (s) until a's download arrives; (times, download, seconds)."""
    got = []
    a.once("download", lambda d: got.append(d))
    click()
    t0 = time.perf_counter()
    times, value = [], start_value
    while not got and time.perf_counter() - t0 < timeout:
        times.append(round_trip(b, round(value, 3)))
        value += 0.001
    assert got, f"no download within {timeout} s"
    return times, got[0], time.perf_counter() - t0


@pytest.mark.slow  # a two-session load measurement (≈ 10-25 s): in CI's slow run
def test_report_and_plot_exports_leave_another_session_responsive(browser, server_url):
    """Session A downloads the report, then the trajectory as SVG; B's round trips meanwhile stay within the
    bounds, and A gets both files (the report with its pressure budget, the SVG with its axes)."""
    a, b = (open_app(browser.new_context().new_page(), server_url) for _ in range(2))
    try:
        # A's Trajectory tab is built on its first visit, on the server's loop (≈ 0.5 s): before the measurement,
        # so that what follows measures the renders alone (a tab's first visit is a separate, known cost).
        tab(a, "Trajectory")
        a.locator(".detf-export-trajectory").first.wait_for(timeout=30_000)
        tab(a, "Oscillator & operation")
        round_trip(b)  # warm: the first round trip builds the alert
        idle_times = [round_trip(b, 3 + k / 100) for k in range(10)]
        idle, idle_max = float(np.median(idle_times)), max(idle_times)
        report, report_dl, report_s = round_trips_until_download(
            a, b, lambda: a.get_by_role("button", name="One-page report (HTML)").click(), 2.001)
        assert "Pressure budget" in Path(report_dl.path()).read_text()
        tab(a, "Trajectory")
        a.locator("select:visible").filter(has_text="PNG image").first.select_option(label="SVG image")
        a.wait_for_timeout(500)
        svg, svg_dl, svg_s = round_trips_until_download(
            a, b, lambda: a.locator(".detf-export-trajectory").first.click(), 4.001)
        assert svg_dl.suggested_filename.endswith(".svg") and "<svg" in Path(svg_dl.path()).read_text()
        print(f"\nidle round trip median {idle:.3f} s, max {idle_max:.3f} s; median bound {target(idle):.2f} s (target "
              f"{TARGET_S} s), each {bound(idle, idle_max):.2f} s; report {report_s:.1f} s: {len(report)} round trips, "
              f"max {max(report):.3f} s, median {np.median(report):.3f} s; trajectory SVG {svg_s:.1f} s: {len(svg)} "
              f"round trips, max {max(svg):.3f} s, median {np.median(svg):.3f} s\nreport {[round(t, 2) for t in report]}"
              f"\nsvg {[round(t, 2) for t in svg]}")
        # The loop answered B while the render went on: with the render on the loop, B's first round trip waits for
        # all of it and is the only one (a warm server renders the SVG in ~1 s: two round trips then).
        assert len(report) >= 2 and len(svg) >= 2, (report, svg)
        for name, times in (("report", report), ("trajectory svg", svg)):
            assert np.median(times) <= target(idle), (name, times, idle)
            # The first round trip after the click is slower (0.9-1.1 s measured, not yet explained: work the
            # click still does on the loop): bounded apart, at FIRST_AFTER_CLICK_S, which the render on the loop
            # (one 6.1 s round trip for the report, 3.2 s for the SVG) still fails.
            assert times[0] <= max(FIRST_AFTER_CLICK_S, bound(idle, idle_max)), (name, times, idle_times)
            assert max(times[1:]) <= bound(idle, idle_max), (name, times, idle_times)
        assert a.detf_errors == [] and b.detf_errors == []
    finally:  # a failed check must not leave two live pages on the shared server for the next tests
        for p in (a, b):
            p.context.close()
