"""Dashboard responsiveness, in a real browser (Debian's Chromium, headless) against `panel serve`:

- page ready: time from navigation until the Run button is visible, against a minimal Panel page with one
  Tabulator served by the same server (target ≤ 2×);
- Run: a Run of the study case (default numerics, a case not run before) from the click until the status says
  "Done in", against the engine work of the same Run measured in the same server process (the wall time its
  jobs spend computing, which the runner logs as "run timing: engine …"): target ≤ 1.5×. The first Run after
  the server started is printed too (it may wait for the kernels' compilation);
- cache hit: Run on a case run before, until its results are on screen (target ≤ 0.5 s);
- edits: the tool's distance typed with a unit (`1000 ft`) until the box shows the server's converted value
  (304.8), which comes in the same message as the rest of the edit's changes (target ≤ 0.5 s);
- the SI/field switch, on the Oscillator tab (until the distance box shows feet) and on the Results tab after
  a Run (until the result summary shows the new units) (target ≤ 0.5 s);
- survey upload: a 150-station survey file given to the Trajectory tab's dropper until the tab says it is
  loaded with its 150 stations (target ≤ 2 s).

Prints every figure with the load average when it was taken (not a timed test: the machine's load moves
them). Run from the repository root: `.venv/bin/python benchmarks/bench_dashboard.py [--no-page] [--runs N]`.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

from playwright.sync_api import sync_playwright

REPO = Path(__file__).resolve().parent.parent
CHROMIUM = os.environ.get("DETF_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--no-sandbox", "--headless", "--disable-gpu"]
SURVEY_150 = REPO / "data" / "surveys" / "study_reconstructed.csv"  # 150 stations
TIMING = re.compile(r"run timing: engine ([\d.]+) s, done in ([\d.]+) s")
UNITS = re.compile(r"units switch: ([\d.]+) s on the server")


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def load() -> str:
    return f"load {os.getloadavg()[0]:.1f}"


def serve(log_path: Path):
    port = _port()
    log = open(log_path, "w")
    proc = subprocess.Popen([sys.executable, "-m", "panel", "serve", "dashboard", "benchmarks/minimal_page.py",
                             "--port", str(port), "--address", "127.0.0.1", f"--allow-websocket-origin=127.0.0.1:{port}",
                             "--log-level", "info"],
                            cwd=REPO, stdout=log, stderr=subprocess.STDOUT)
    for _ in range(180):
        try:
            urllib.request.urlopen(f"http://127.0.0.1:{port}/static/js/bokeh.min.js", timeout=5)
            return proc, f"http://127.0.0.1:{port}"
        except OSError:
            time.sleep(0.5)
    proc.kill()
    raise RuntimeError("panel serve did not start")


def engine_times(log_path: Path) -> list[tuple[float, float]]:
    """(engine s, done-in s) of every Run the server logged so far."""
    return [(float(a), float(b)) for a, b in TIMING.findall(log_path.read_text())]


def server_units(log_path: Path, since: int) -> str:
    """The server's own time of the unit switches logged after the first `since` ones (median, max)."""
    times = [float(t) for t in UNITS.findall(log_path.read_text())][since:]
    return f"server {statistics.median(times):.3f} s median, {max(times):.3f} s max" if times else "server: not logged"


def page_ready(browser, url, selector) -> float:
    page = browser.new_page(viewport={"width": 1500, "height": 1000})
    t0 = time.perf_counter()
    page.goto(url, wait_until="commit", timeout=180_000)
    page.locator(selector).first.wait_for(state="visible", timeout=120_000)
    dt = time.perf_counter() - t0
    page.close()
    return dt


def wait_until(page, test, what: str, limit: float = 60) -> float:
    """Poll `test()` every 5 ms from now; the seconds until it held."""
    t0 = time.perf_counter()
    while not test():
        page.wait_for_timeout(5)
        if time.perf_counter() - t0 > limit:
            raise RuntimeError(f"never saw {what}")
    return time.perf_counter() - t0


def edit_round_trip(page, css: str, text: str, shown: str) -> float:
    box = page.locator(f".{css} input").first
    box.fill(text)
    t0 = time.perf_counter()
    box.press("Enter")
    wait_until(page, lambda: box.input_value() == shown, f"{css} showing {shown!r}", 30)
    return time.perf_counter() - t0


def tab(page, name: str) -> None:
    page.locator(".bk-tab", has_text=name).first.click()
    page.wait_for_timeout(300)


def oscillator_tab(page) -> None:
    tab(page, "Oscillator & operation")
    page.locator(".detf-distance input").first.wait_for(state="visible", timeout=120_000)


def units(page, field: bool) -> None:
    page.get_by_role("button", name="Field (ft, klbf)" if field else "SI (m, kN)").click()


def timed_run(page, log_path: Path) -> tuple[float, float, float]:
    """(click to "Done in" s, the server's engine s, its "Done in" s) of one Run."""
    before = len(engine_times(log_path))
    done = page.get_by_text("Done in")
    t0 = time.perf_counter()
    page.get_by_role("button", name="Run", exact=True).click()
    if done.count():  # the last Run's status: wait for this Run's to replace it
        wait_until(page, lambda: done.count() == 0, "the Run starting", 30)
    wait_until(page, lambda: done.count() > 0, "Done in", 600)
    dt = time.perf_counter() - t0
    for _ in range(100):
        times = engine_times(log_path)
        if len(times) > before:
            return dt, *times[-1]
        time.sleep(0.05)
    return dt, float("nan"), float("nan")


def main():
    from _machine import describe

    ap = argparse.ArgumentParser()
    ap.add_argument("--no-page", action="store_true", help="skip the page-ready comparison")
    ap.add_argument("--runs", type=int, default=2, help="timed Runs of a new case (after the first)")
    args = ap.parse_args()
    print(describe(), "|", load())
    tmp = Path(tempfile.mkdtemp(prefix="detf-bench-"))
    log_path = tmp / "serve.log"
    survey = tmp / "well_150.csv"
    shutil.copy(SURVEY_150, survey)
    proc, base = serve(log_path)
    print(f"server pid {proc.pid}", flush=True)  # for a profiler: py-spy record -p PID
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
            page_ready(browser, f"{base}/dashboard", "text=Press Run to simulate")  # warm-up: imports, JIT
            if not args.no_page:
                page_ready(browser, f"{base}/minimal_page", ".tabulator")
                app = [page_ready(browser, f"{base}/dashboard", "button:has-text('Run')") for _ in range(3)]
                ref = [page_ready(browser, f"{base}/minimal_page", ".tabulator") for _ in range(3)]
                a, r = statistics.median(app), statistics.median(ref)
                print(f"page ready: app {a:.2f} s, minimal Panel page with one Tabulator {r:.2f} s "
                      f"(ratio {a / r:.1f}, target ≤ 2) | {load()}")

            page = browser.new_page(viewport={"width": 1500, "height": 1000})
            page.goto(f"{base}/dashboard", wait_until="commit", timeout=180_000)
            page.get_by_text("Press Run to simulate").wait_for(timeout=120_000)

            # Edits and the unit switch before any run (the Oscillator tab on screen).
            oscillator_tab(page)
            edits = [edit_round_trip(page, "detf-distance", text, shown)
                     for text, shown in (("1000 ft", "304.8"), ("201 m", "201"), ("500 ft", "152.4"),
                                         ("201 m", "201"))]
            print(f"edit of the tool's distance (no results yet): median {statistics.median(edits):.3f} s, "
                  f"max {max(edits):.3f} s over {len(edits)} edits (target ≤ 0.5 s) | {load()}")
            box = page.locator(".detf-distance input").first
            switch, since = [], len(UNITS.findall(log_path.read_text()))
            for field in (True, False, True, False):
                before = box.input_value()
                t0 = time.perf_counter()
                units(page, field)
                wait_until(page, lambda: box.input_value() != before, "the distance box in the other units")
                switch.append(time.perf_counter() - t0)
            print(f"SI/field switch on the Oscillator tab (no results yet): median {statistics.median(switch):.3f} s, "
                  f"max {max(switch):.3f} s over {len(switch)} (target ≤ 0.5 s; {server_units(log_path, since)}) "
                  f"| {load()}")

            # Runs: the first after the server started, then cases not run before (the slide WOB moved).
            first = timed_run(page, log_path)
            print(f"first Run after start: {first[0]:.2f} s click to done, engine {first[1]:.2f} s "
                  f"(\"Done in {first[2]:.1f} s\") | {load()}")
            runs = []
            wob = page.locator(".detf-wob input").first
            for i in range(args.runs):
                oscillator_tab(page)
                value = float(wob.input_value().replace(",", ""))
                edit_round_trip(page, "detf-wob", f"{value + 1:g}", f"{value + 1:g}")
                runs.append(timed_run(page, log_path))
                print(f"Run of a new case: {runs[-1][0]:.2f} s click to done, engine {runs[-1][1]:.2f} s, ratio "
                      f"{runs[-1][0] / runs[-1][1]:.2f} (target ≤ 1.5) | {load()}")
            # The same case again: from the cache.
            t0 = time.perf_counter()
            page.get_by_role("button", name="Run", exact=True).click()
            page.get_by_text("from cache").wait_for(timeout=60_000)
            print(f"cache hit: results on screen {time.perf_counter() - t0:.2f} s after Run (target ≤ 0.5 s) "
                  f"| {load()}")

            # The unit switch with results on the Results tab.
            summary = page.locator("p", has_text="DETF at").first
            switch, since = [], len(UNITS.findall(log_path.read_text()))
            for field in (True, False, True, False):
                before = summary.inner_text()
                t0 = time.perf_counter()
                units(page, field)
                wait_until(page, lambda: summary.inner_text() != before, "the results in the other units")
                switch.append(time.perf_counter() - t0)
            print(f"SI/field switch on the Results tab with results: median {statistics.median(switch):.3f} s, "
                  f"max {max(switch):.3f} s over {len(switch)} (target ≤ 0.5 s; {server_units(log_path, since)}) "
                  f"| {load()}")
            oscillator_tab(page)
            edits = [edit_round_trip(page, "detf-distance", text, shown)
                     for text, shown in (("1000 ft", "304.8"), ("201 m", "201"), ("500 ft", "152.4"),
                                         ("201 m", "201"))]
            print(f"edit of the tool's distance (with results): median {statistics.median(edits):.3f} s, "
                  f"max {max(edits):.3f} s over {len(edits)} edits (target ≤ 0.5 s) | {load()}")

            # A 150-station survey upload, twice (a new well each time: the second is another file name).
            tab(page, "Trajectory")
            page.get_by_text("stations").first.wait_for(timeout=60_000)
            page.wait_for_timeout(2000)  # the tab drawn (its first visit), so the upload is timed alone
            ups = []
            for name in ("well_150.csv", "well_150b.csv"):
                path = tmp / name
                if not path.exists():
                    shutil.copy(survey, path)
                t0 = time.perf_counter()
                page.locator(".detf-survey-dropper input.detf-drop-input").set_input_files(str(path))
                page.get_by_text(f"{name} — 150 stations").wait_for(timeout=300_000)
                ups.append(time.perf_counter() - t0)
            print(f"survey upload (150 stations): {', '.join(f'{u:.2f}' for u in ups)} s to the trajectory shown "
                  f"(target ≤ 2 s) | {load()}")
            browser.close()
    finally:
        proc.terminate()
        proc.wait(10)
        print(f"server log: {log_path}")


if __name__ == "__main__":
    main()
