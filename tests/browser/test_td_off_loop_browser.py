"""Torque & drag work off the event loop, in real Chromium: while one session draws a large broomstick and fits
friction to 200 measured depths, another session's round trips stay short; the work shows progress, Cancel stops
it, and the limits refuse a chart beyond them by name at once.

How the round-trip bound is chosen: the issue's target is 0.5 s (before, a 21 x 42 broomstick held every session's
loop for 53 s and a 200-depth fit for 6.6 s). A round trip here is measured from the browser (type, Enter, wait for
the server's refusal on screen), so it includes the second page's own drawing, on the same two cores as the server,
the first page and, on the shared test machine, other people's work. The work runs in a thread that shares Python's
GIL with the event loop (the soft string is mostly NumPy); it gives way to the loop whenever the loop's heartbeat
is late (`runs.queue.LoopBeat`), so the median round trip stays near the idle one. So the median round trip must
meet the target (0.5 s, or twice the idle median on a machine so loaded that an idle one takes over 0.25 s), and
every single one the hardening tests' bound (1 s, or twice the idle median) or twice the slowest of ten idle round
trips measured just before, whichever is larger: on the shared test machine (load average 9-11 on 2 cores when
this was written) an idle round trip alone reaches 0.5-1 s now and then, and such a hiccup is not a stall, a loop
held by the work (53 s before) is. The test prints every figure, to report against the target.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from browser.test_app_browser import open_app, round_trip, tab

pytestmark = pytest.mark.browser

TARGET_S = 0.5  # the bound on another session's round trip while one session computes


def target(idle: float) -> float:
    """TARGET_S, or 2x the idle round trip on a machine where that is larger: the median's bound."""
    return max(TARGET_S, 2.0 * idle)


def bound(idle: float, idle_max: float) -> float:
    """Every round trip's bound: as in test_hostile_and_heavy_use_browser (1 s, or 2x the idle median), or 2x the slowest idle
    round trip, whichever is larger (see the module docstring)."""
    return max(1.0, 2.0 * idle, 2.0 * idle_max)


def hookload_file(path, depths=200):
    """A rig file of `depths` bit depths in pickup and slack-off, from the study case's soft string at μ 0.3."""
    from engine.case import load_case
    from engine.td import broomstick

    case = load_case(Path(__file__).resolve().parents[2] / "data" / "cases" / "study.json")
    bits = np.linspace(case.bit_depth / depths, case.bit_depth, depths)
    h = broomstick.hookloads(case, bits, 0.3, modes=("pickup", "slackoff"))
    rows = ["Bit depth (m),Hookload (kN),Mode"] + [f"{float(b)!r},{float(h[m][i]) / 1e3!r},{m}"
                                                   for i, b in enumerate(bits) for m in ("pickup", "slackoff")]
    path.write_text("\n".join(rows) + "\n")
    return path


def td_status(page):
    return page.locator(".detf-td-status").first


def status_text(page) -> str:
    """The tab's runner status as shown (the pane's text lives in its shadow root)."""
    return td_status(page).evaluate("el => (el.shadowRoot || el).textContent")


def type_box(page, css_class, text):
    box = page.locator(f".{css_class} input").first
    box.fill(text)
    box.press("Enter")
    page.wait_for_timeout(300)


def round_trips_while(a, b, running_text, start_value):
    """b's round trips (s) at 4 Hz from when a's status shows `running_text` until 2 s after a's work is done
    (its result is applied on the event loop at the end: that must not stall either)."""
    td_status(a).get_by_text(running_text).first.wait_for(timeout=60_000)

    def done():
        text = status_text(a)
        assert "Run failed" not in text and "Run cancelled" not in text, text
        return "Done in" in text
    return pings_until(b, done, start_value, timeout_s=600.0)


@pytest.mark.slow
def test_large_broomstick_and_200_depth_fit_leave_another_session_responsive(browser, server_url, tmp_path):
    """Session A draws 21 friction factors x 42 bit depths, then fits 200 measured depths (pickup and slack-off);
    every round trip of session B meanwhile stays within the bound, and A gets both answers."""
    import os

    a, b = (open_app(browser.new_context().new_page(), server_url) for _ in range(2))
    idle, idle_max, idle_times = idle_pings(b)
    tab(a, "Torque & drag")
    type_box(a, "detf-td-frictions", ", ".join(f"{f:.2f}" for f in np.linspace(0.1, 0.5, 21)))
    a.get_by_role("button", name="Draw broomstick").click()
    t0 = time.perf_counter()
    broom = round_trips_while(a, b, "of 882 bit depths", 2.001)
    broom_s = time.perf_counter() - t0
    a.locator(".detf-td-upload input[type=file]").set_input_files(str(hookload_file(tmp_path / "rig200.csv")))
    a.get_by_text("400 measured points from rig200.csv").first.wait_for(timeout=30_000)
    a.get_by_role("button", name="Fit friction").click()
    t0 = time.perf_counter()
    fit = round_trips_while(a, b, "model evaluation", 4.001)
    fit_s = time.perf_counter() - t0
    a.get_by_text("Fit: μ open = 0.300").first.wait_for(timeout=10_000)
    load = os.getloadavg()
    print(f"\nload average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; idle round trip median {idle:.3f} s, max {idle_max:.3f} s; median bound {target(idle):.2f} s (target "
          f"{TARGET_S} s), each {bound(idle, idle_max):.2f} s; broomstick {broom_s:.1f} s: {len(broom)} round trips, max {max(broom):.3f} s, "
          f"median {np.median(broom):.3f} s, over {TARGET_S} s: {sum(t > TARGET_S for t in broom)}; fit {fit_s:.1f} s: "
          f"{len(fit)} round trips, max {max(fit):.3f} s, median {np.median(fit):.3f} s, over {TARGET_S} s: "
          f"{sum(t > TARGET_S for t in fit)}\nbroomstick {[round(t, 2) for t in broom]}\nfit {[round(t, 2) for t in fit]}")
    assert len(broom) >= 3 and len(fit) >= 3  # the work lasted: B's round trips were measured while it ran
    for name, times in (("broomstick", broom), ("fit", fit)):
        assert np.median(times) <= target(idle), (name, times, idle)
        assert max(times) <= bound(idle, idle_max), (name, times, idle_times)
    for p in (a, b):
        p.context.close()


def test_broomstick_beyond_the_limit_is_refused_by_name_and_cancel_stops_one(page, server_url, server):
    """60 friction factors x 42 depths (above limits.MAX_BROOMSTICK_POINTS) are refused at once, naming the box and
    the limit; a chart within the limit shows its progress, and Cancel stops it: the server's CPU goes idle and the
    previous (empty) chart is kept."""
    from engine.limits import MAX_BROOMSTICK_POINTS

    open_app(page, server_url)
    tab(page, "Torque & drag")
    type_box(page, "detf-td-frictions", ", ".join(f"{f:.3f}" for f in np.linspace(0.1, 0.7, 60)))
    t0 = time.perf_counter()
    page.get_by_role("button", name="Draw broomstick").click()
    page.get_by_text(f"open-hole friction factors: 60 friction factor(s) x 42 bit depths is 2,520 points of the "
                     f"broomstick (3 hookloads each); the limit is {MAX_BROOMSTICK_POINTS:,}").first.wait_for(
        timeout=10_000)
    assert time.perf_counter() - t0 < 5.0
    type_box(page, "detf-td-frictions", ", ".join(f"{f:.2f}" for f in np.linspace(0.1, 0.5, 21)))
    page.get_by_role("button", name="Draw broomstick").click()
    td_status(page).get_by_text("of 882 bit depths").first.wait_for(timeout=60_000)
    page.locator(".detf-td-cancel button").first.click()
    td_status(page).get_by_text("Run cancelled").first.wait_for(timeout=10_000)
    time.sleep(1.0)
    c0 = server.cpu_seconds()
    time.sleep(2.0)
    assert (server.cpu_seconds() - c0) / 2.0 < 0.25, "the cancelled broomstick still burns CPU"
    assert page.get_by_role("button", name="Draw broomstick").is_enabled()


def ping(page, value) -> float:
    """One round trip of a session kept on the Oscillator & operation tab (no tab click: a ping every 0.25 s)."""
    return round_trip(page, value, switch_tab=False)


def idle_pings(b):
    """b's idle round trips on the Oscillator & operation tab, after a first one that builds the alert:
    (median, max, all), in s."""
    tab(b, "Oscillator & operation")
    ping(b, 2.5)
    times = [ping(b, round(3 + k / 100, 3)) for k in range(10)]
    return float(np.median(times)), max(times), times


def pings_until(b, done, start_value, after_s=2.0, period=0.25, timeout_s=60.0):
    """b's round trips at `period` (4 Hz) until `done()` and `after_s` more; returns them (s)."""
    times, value, t_done, t0 = [], start_value, None, time.perf_counter()
    while time.perf_counter() - t0 < timeout_s:
        t = time.perf_counter()
        times.append(ping(b, round(value, 3)))
        value += 0.001
        if t_done is None and done():
            t_done = time.perf_counter()
        if t_done is not None and time.perf_counter() - t_done >= after_s:
            return times
        time.sleep(max(0.0, period - (time.perf_counter() - t)))
    raise AssertionError(f"not done within {timeout_s} s; round trips {times}")


@pytest.mark.slow  # a two-session load measurement (≈ 10-25 s): in CI's slow run
def test_a_refused_power_tower_in_a_length_box_leaves_another_session_pinging_at_4hz_responsive(browser, server_url):
    """'10**10**10 m' typed as the bit depth (pint would compute a 10-billion-digit integer) is refused by name,
    while session B pings at 4 Hz from just before it is typed until 2 s after the refusal is on screen: every
    one of B's round trips stays within the bound (the issue saw a 3.2 s stall under load), their median within
    the target. The test prints every figure and the load average."""
    import os

    a, b = (open_app(browser.new_context().new_page(), server_url) for _ in range(2))
    idle, idle_max, idle_times = idle_pings(b)
    tab(a, "Trajectory")
    box = a.locator(".detf-bit-depth input").first
    box.wait_for(timeout=30_000)
    # The tab's first visit builds it on the server's loop (0.7 s at load 8.7, measured by the loop's heartbeat):
    # B's pings wait until that is over, so what follows measures the refusal alone.
    settle = [ping(b, round(3.5 + k / 100, 3)) for k in range(4)]
    box.fill("10**10**10 m")
    refusal = a.get_by_text("cannot read '10**10**10 m' as a quantity").first
    box.press("Enter")  # returns once the key is sent: the server answers while B pings
    t0 = time.perf_counter()
    times = pings_until(b, lambda: refusal.is_visible(), 4.001)
    refused_s = time.perf_counter() - t0
    load = os.getloadavg()
    print(f"\nload average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; idle round trip median {idle:.3f} s, max "
          f"{idle_max:.3f} s; refusal on screen within {refused_s:.1f} s; B's {len(times)} round trips: max "
          f"{max(times):.3f} s, median {np.median(times):.3f} s, over {TARGET_S} s: "
          f"{sum(t > TARGET_S for t in times)}\n{[round(t, 3) for t in times]} (settling {[round(t, 3) for t in settle]})")
    assert refusal.is_visible() and len(times) >= 5  # B pinged through the refusal and after it
    assert a.locator(".detf-bit-depth input").first.input_value() == "4134"  # the previous value shown again
    assert np.median(times) <= target(idle), (times, idle)
    assert max(times) <= bound(idle, idle_max), (times, idle_times)
    for p in (a, b):
        p.context.close()
