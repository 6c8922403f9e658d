"""The served dashboard against hostile users, in real Chromium.

Stored XSS payloads in every place a user can put text run nowhere; an uploaded case naming a server path is
refused revealing nothing; a power tower typed in a box and a 20 000-digit survey are refused while another
session's round trip stays short; oversized uploads are refused with a message and leave the server's memory
where it was; a closed tab stops its run. The 8-session load test is `-m slow`.
"""
from __future__ import annotations

import json
import re
import time
from pathlib import Path

import pytest

from browser.test_app_browser import LOAD_TIMEOUT, RUN_TIMEOUT, open_app, quick_settings, round_trip, \
    run_and_wait, set_number, tab

pytestmark = pytest.mark.browser

REPO = Path(__file__).resolve().parents[2]
STUDY = REPO / "data" / "cases" / "study.json"
SURVEY = REPO / "tests" / "data" / "surveys" / "mwd_contractor_m.csv"
PAYLOAD = "<img src=x onerror=window.__xss=1>"  # no quotes, commas or parentheses: fits a CSV header
# Each XSS test runs each of these: an event handler, a script element (Panel's HTML panes run inline scripts)
# and javascript: links, Markdown and HTML (one only runs when clicked: the check is that no such link exists).
PAYLOADS = [PAYLOAD, "<script>window.__xss=2</script>", "[x](javascript:window.__xss=3)",
            "<a href=javascript:window.__xss=4>x</a>"]
SURVEY_DROPPER = ".detf-survey-dropper input.detf-drop-input"
CASE_DROPPER = ".detf-case-dropper input.detf-drop-input"


def watch_xss(page):
    """Count dialogs and payload runs (window.__xss) on this page."""
    page.detf_dialogs = []
    page.on("dialog", lambda d: (page.detf_dialogs.append(d.message), d.dismiss()))


def xss_ran(page) -> bool:
    """A payload ran (window.__xss set, a dialog), or left a javascript: link or a script of its own."""
    return (bool(page.evaluate("window.__xss || 0")) or bool(page.detf_dialogs)
            or page.locator("a[href^='javascript' i]").count() > 0
            or page.locator("script", has_text="__xss").count() > 0)


def inline_study_case() -> dict:
    """The study case with its survey inline (what Save case writes)."""
    from engine.case import load_case

    return load_case(STUDY).document


@pytest.mark.parametrize("payload", PAYLOADS, ids=["img-onerror", "script", "markdown-js-link", "html-js-link"])
def test_xss_payloads_run_nowhere(page, server_url, tmp_path, payload):
    """The payload as the case name, a component name, a survey header and data cell, an uploaded file name
    and text typed in a number box: each shows as text (the alert/notes say so) and never runs."""
    PAYLOAD = payload  # noqa: N806  (the module's name for it, kept so the steps read as before)
    watch_xss(page)
    open_app(page, server_url)
    doc = inline_study_case()
    doc["name"] = PAYLOAD
    doc["string"][0]["name"] = PAYLOAD
    case = tmp_path / "case.json"
    case.write_text(json.dumps(doc))
    page.locator(CASE_DROPPER).set_input_files(str(case))
    page.get_by_text(f"opened: {PAYLOAD[:10]}").first.wait_for(timeout=30_000)  # shown literally
    tab(page, "String")
    page.wait_for_timeout(800)
    # A survey whose header and file name carry the payload, then one whose data cell does.
    tab(page, "Trajectory")
    header = tmp_path / f"{PAYLOAD.replace('/', '_')}.csv"  # a file name cannot hold '/'
    header.write_text(f"MD,Inc,Azimuth [{PAYLOAD}]\n0,0,0\n1000,30,45\n4200,90,45\n")
    page.locator(SURVEY_DROPPER).set_input_files(str(header))
    # The reader takes 'Azimuth [unit]' as the azimuth column unless the unit holds a '/' (a closing tag
    # does): then the file is refused, the message quoting the header; either way the payload is shown.
    page.get_by_text(re.compile(r"loaded: 3 stations|'.*\.csv' refused")).first.wait_for(timeout=30_000)
    if "/" not in PAYLOAD:
        page.get_by_text("What the reader found").first.click()
        page.wait_for_timeout(500)
    cell = tmp_path / "cell.csv"
    cell.write_text(f"MD,Inc,Azi\n0,0,0\n1000,{PAYLOAD},45\n4200,90,45\n")
    page.locator(SURVEY_DROPPER).set_input_files(str(cell))
    page.get_by_text("'cell.csv' refused, previous trajectory kept").first.wait_for(timeout=30_000)
    tab(page, "Oscillator & operation")  # tabs are built on their first visit
    set_number(page, "detf-wob", PAYLOAD)
    page.get_by_text("cannot read").first.wait_for(timeout=10_000)
    page.wait_for_timeout(1000)
    assert not xss_ran(page), page.detf_dialogs
    assert page.locator("img[src='x']").count() == 0


def test_uploaded_case_naming_a_server_path_reveals_nothing(page, server_url, tmp_path):
    """A case whose survey is '/etc/passwd' (exists) or '/nonexistent' is refused with one same message."""
    open_app(page, server_url)
    texts = []
    for ref in ("/etc/passwd", "/nonexistent/x.csv"):
        doc = inline_study_case()
        doc["survey"] = {"file": ref}
        case = tmp_path / f"case{len(texts)}.json"
        case.write_text(json.dumps(doc))
        page.locator(CASE_DROPPER).set_input_files(str(case))
        alert = page.get_by_text("must carry its survey inline").first
        alert.wait_for(timeout=30_000)
        texts.append(alert.inner_text().replace(case.name, "CASE"))
        page.reload()
        page.get_by_text("Press Run to simulate the case").wait_for(timeout=LOAD_TIMEOUT)
    assert texts[0] == texts[1] and "passwd" not in texts[0] and "root" not in texts[0]


def _bound(idle: float) -> float:
    """The round-trip bound: 1 s (what a user still calls immediate), or twice this session's idle round trip on a machine so loaded
    that even an idle round trip takes over half a second (the shared CI box); the unfixed server took
    13 s to minutes, far above either."""
    return max(1.0, 2.0 * idle)


@pytest.mark.slow  # a two-session load measurement (≈ 10-25 s): in CI's slow run
def test_power_tower_refused_while_another_session_answers(browser, server_url):
    """'10**10**10 m' typed as the bit depth is refused at once (pint would compute a 10-billion-digit
    integer on the event loop, freezing every session); another session's round trip stays under 1 s."""
    pages = [open_app(browser.new_context().new_page(), server_url) for _ in range(2)]
    a, b = pages
    round_trip(b)  # warm: the first round trip builds the alert
    bound = _bound(round_trip(b, 4))
    tab(a, "Trajectory")
    box = a.locator(".detf-bit-depth input").first
    box.fill("10**10**10 m")
    box.press("Enter")
    t = round_trip(b, 3)
    a.get_by_text("cannot read '10**10**10 m' as a quantity").first.wait_for(timeout=10_000)
    assert t < bound, f"round trip {t:.2f} s (bound {bound:.2f} s)"
    for p in pages:
        p.context.close()


@pytest.mark.slow  # a two-session load measurement (≈ 10-25 s): in CI's slow run
def test_20k_digit_survey_refused_while_another_session_answers(browser, server_url, tmp_path):
    """A survey with a 20 000-digit MD (13 s of regex backtracking before) is refused while another session's
    round trip stays under 1 s."""
    pages = [open_app(browser.new_context().new_page(), server_url) for _ in range(2)]
    a, b = pages
    round_trip(b)
    bound = _bound(round_trip(b, 4))
    bad = tmp_path / "digits.csv"
    bad.write_bytes(b"MD,Inc,Azi\n0,0,0\n" + b"1" * 20_000 + b"x,1,1\n100,1,1\n")
    tab(a, "Trajectory")
    a.locator(SURVEY_DROPPER).set_input_files(str(bad))
    t = round_trip(b, 3)
    a.get_by_text("characters long; the limit is").first.wait_for(timeout=30_000)
    assert t < bound, f"round trip {t:.2f} s (bound {bound:.2f} s)"
    for p in pages:
        p.context.close()


def test_oversized_uploads_refused_with_messages_and_memory_kept(page, server_url, server, tmp_path):
    """A 50 MB survey and a 25 MB case are refused with a message; the server's memory stays at its baseline
    (within 30 MB: nothing of them is held)."""
    open_app(page, server_url)
    base = server.rss()
    big = tmp_path / "big_survey.csv"
    big.write_bytes(b"MD,Inc,Azi\n" + b"0,0,0\n" * (50 * 2**20 // 6))
    case = tmp_path / "big_case.json"
    case.write_bytes(b'{"name": "' + b"x" * (25 * 2**20) + b'"}')
    tab(page, "Trajectory")
    page.locator(SURVEY_DROPPER).set_input_files(str(big))
    page.get_by_text("'big_survey.csv' refused, previous trajectory kept: more than 5 MB").wait_for(timeout=30_000)
    page.locator(CASE_DROPPER).set_input_files(str(case))
    page.get_by_text("'big_case.json' not opened: more than").wait_for(timeout=30_000)
    assert round_trip(page) < 10  # the session's websocket is alive
    page.wait_for_timeout(2000)
    assert server.rss() < base + 30 * 2**20, (base, server.rss())


@pytest.mark.slow  # a two-session load measurement (≈ 10-25 s): in CI's slow run
def test_closed_tab_stops_its_runs(browser, server_url, server):
    """Closing the tab mid-run: its run stops (the run watches its session's connection, 1 s grace) and the
    server's CPU is back to idle within 3 s (idle in one of the 2 s windows that follow). The run is long (600 s simulated per run, minutes of work) so
    that it cannot simply have finished by then."""
    context = browser.new_context()
    page = open_app(context.new_page(), server_url)
    quick_settings(page, duration=600)
    page.get_by_role("button", name="Run", exact=True).click()
    page.get_by_text("simulated s").first.wait_for(timeout=60_000)  # "…: 3 of ~1200 simulated s"
    c0 = server.cpu_seconds()
    time.sleep(1.0)
    assert server.cpu_seconds() - c0 > 0.5  # it was computing
    context.close()
    time.sleep(1.0 + 2.0)  # the 1 s grace, then the 2 s the run has to stop
    # A run that did not stop burns a core in every window; other work of the shared server (Bokeh destroying
    # the sessions of earlier tests every 17 s, a collection) only in one: the server must be idle in one of
    # three 2 s windows.
    loads = []
    for _ in range(3):
        c1 = server.cpu_seconds()
        time.sleep(2.0)
        loads.append((server.cpu_seconds() - c1) / 2.0)
        if loads[-1] < 0.25:
            break
    assert min(loads) < 0.25, f"the closed session's run still burns CPU: {loads} cores"


# A closed page's session is destroyed after Bokeh's unused-session lifetime (15 s) at its next check (every
# 17 s): by then it is gone for sure.
SESSION_GONE_S = 35


def pause_scripts(page):
    """Stop `page`'s JavaScript (Chrome DevTools' Debugger.pause) until `resume_scripts(page)`: it draws
    nothing and uses no CPU, while its websocket still takes in everything the server sends."""
    cdp = page.context.new_cdp_session(page)
    cdp.send("Debugger.enable")
    cdp.send("Debugger.pause")
    page.detf_cdp = cdp


def resume_scripts(page):
    page.detf_cdp.send("Debugger.resume")
    page.detf_cdp.send("Debugger.disable")


@pytest.mark.slow
def test_eight_sessions_run_while_a_ninth_page_loads(browser, server_url, server):
    """Eight sessions run at once (queued on the compute slots), a ninth page loads within 3x its idle load
    time while the server computes their runs, every run completes, and 60 s after all close the server holds
    no more than 10 % above what it held after an earlier such cycle: what eight sessions leave behind is
    reused, not kept.

    The eight users' browsers are paused once their Run has started (the server has answered the click).
    Served, they run on the users' own machines; here they would share the test machine's two cores with the
    server and the ninth page. Measured without the pause, their drawing of progress and results (and
    FilePond's 60 frames-per-second loop in each page) took 8-16 of the 14-22 core-seconds while the ninth page
    loaded, and that is not the server's load. The server still does all its work for them: the runs, and
    every patch computed and written to their websockets. The runs are long enough (40 simulated s each,
    eight in the queue) to be computing while the ninth page loads: the test checks that the last results
    come well after it loaded.

    Memory: the first time eight sessions are open at once the server's resident memory rises by 50-60 MB
    (measured 295 -> 357 MB, and 290 -> 340 MB with MALLOC_ARENA_MAX=2) and stays there after they close,
    although no Python object survives them (gc counts equal, caches < 1 MB): CPython's allocator keeps arenas
    that held their objects, and reuses them. A second cycle added 3-9 MB. So the reference is taken after a
    first cycle of eight short-run sessions; a session left alive per cycle (its document is ~7 MB) would put
    the eight of the measured cycle well above the 10 %."""
    from playwright.sync_api import expect

    def load_time():
        context = browser.new_context()
        t0 = time.perf_counter()
        open_app(context.new_page(), server_url)
        t = time.perf_counter() - t0
        context.close()
        return t

    def eight_sessions(duration):
        pages = []
        for _ in range(8):
            p = open_app(browser.new_context().new_page(), server_url)
            quick_settings(p, duration=duration)
            pages.append(p)
        return pages

    # The server's one-time costs first (lazy imports, each tab's first build, the solver's first run; shorter
    # runs than below, so theirs are not cache hits), then the allocator's high water of eight sessions at
    # once; then its memory with none of these sessions left.
    context = browser.new_context()
    warm = open_app(context.new_page(), server_url)
    quick_settings(warm, duration=3)
    run_and_wait(warm)
    context.close()
    first = eight_sessions(duration=4)
    for p in first:
        p.get_by_role("button", name="Run", exact=True).click()
    for p in first:
        p.get_by_text("Done in").wait_for(timeout=RUN_TIMEOUT * 4)
        p.context.close()
    load_time()
    idle = load_time()
    time.sleep(SESSION_GONE_S)
    rss0 = server.rss()
    pages = eight_sessions(duration=40)
    for p in pages:
        run = p.get_by_role("button", name="Run", exact=True)
        run.click()
        expect(run).to_be_disabled(timeout=60_000)  # the server took the click: this session is running
        pause_scripts(p)
    busy = load_time()
    loaded = time.perf_counter()
    for p in pages:
        resume_scripts(p)
    for p in pages:
        p.get_by_text("Done in").wait_for(timeout=RUN_TIMEOUT * 4)
    runs_went_on = time.perf_counter() - loaded  # the last session's results came this long after the load
    assert runs_went_on > 2.0, f"the runs were over {runs_went_on:.1f} s after the ninth page loaded"
    assert busy < 3 * idle, f"ninth page {busy:.1f} s vs idle {idle:.1f} s"
    for p in pages:
        p.context.close()
    time.sleep(60)
    assert server.rss() < 1.1 * rss0, f"server memory {server.rss() / 2**20:.0f} MB, {rss0 / 2**20:.0f} MB " \
                                      "after the first eight sessions had closed"


def test_no_page_action_connects_to_an_address_typed_in_it(page, server_url):
    """The Design map tab offers only the clusters the server was started with (none here: this machine), as
    a select; a TCP listener's address typed (with a <script>) into every text box of the tab, and forced
    into the select's value from the page's own JavaScript, makes no connection to it, and nothing runs
    (a dask client unpickles what its scheduler sends: an address from the page would run the page's code on
    the server)."""
    from support.network import Listener

    listener = Listener()
    try:
        watch_xss(page)
        page.set_default_navigation_timeout(LOAD_TIMEOUT)
        open_app(page, server_url)
        quick_settings(page)
        tab(page, "Design map & uncertainty")
        select = page.locator(".detf-scheduler select").first
        select.wait_for()
        assert select.evaluate("el => Array.from(el.options).map(o => o.value)") == ["this machine"]
        payload = f"{listener.address}/<script>window.__xss=21</script>"
        boxes = page.locator("textarea, input[type=text]")
        filled = 0
        for i in range(boxes.count()):
            if boxes.nth(i).is_visible() and boxes.nth(i).is_editable():
                boxes.nth(i).fill(payload)
                boxes.nth(i).press("Tab")
                filled += 1
        assert filled >= 5  # the settings' number boxes and the uncertain-inputs box
        select.evaluate("""(el, a) => { const o = document.createElement('option'); o.value = a; o.text = a;
                                        el.appendChild(o); el.value = a; el.dispatchEvent(new Event('change')); }""",
                        listener.address)
        page.wait_for_timeout(500)
        set_number(page, "detf-map-x-count", 3)
        set_number(page, "detf-map-y-count", 2)
        page.get_by_role("button", name="Run map").click()
        page.get_by_text("Done in").wait_for(timeout=RUN_TIMEOUT)
        page.get_by_text(re.compile(r"Runs go to:.*this machine")).first.wait_for()
        page.get_by_role("button", name="Run uncertainty").click()
        page.get_by_text("Uncertainty not run").first.wait_for(timeout=30_000)  # the payload as the inputs
        page.wait_for_timeout(1000)
        assert listener.accepted == 0, "a page action connected to an address the page gave"
        assert not xss_ran(page), page.detf_dialogs
    finally:
        listener.close()


TABS = ("Results", "Trajectory", "String", "Oscillator & operation", "Parameter sweep", "Static profile",
        "Torque & drag", "Where the gain comes from", "Design map & uncertainty")
TAIL = "Q" * 400  # typed after the payload: a message may quote a bounded prefix of what was typed, never all
RAW = ("<script>window.__xss", "onerror=window.__xss", "href=javascript", 'href="javascript', "](javascript:")


def fill_every_box(page, text) -> int:
    """Type `text` into every visible, editable text box and text area of the tab shown (Enter, then Tab away,
    so each one's value reaches the server); returns how many."""
    boxes = page.locator("textarea, input[type=text], input:not([type])")
    filled = 0
    for i in range(boxes.count()):
        box = boxes.nth(i)
        if box.is_visible() and box.is_editable():
            box.fill(text)
            box.press("Enter")
            box.press("Tab")
            filled += 1
    page.wait_for_timeout(400)
    return filled


def shown_text(page) -> str:
    """Everything the page shows, shadow roots included (Bokeh and Panel draw inside them)."""
    return page.evaluate("""() => { const out = [];
        const walk = (root) => { for (const el of root.querySelectorAll('*')) {
            if (el.shadowRoot) walk(el.shadowRoot);
            if (!['STYLE', 'SCRIPT'].includes(el.tagName)) out.push(...Array.from(el.childNodes)
                .filter(n => n.nodeType === 3).map(n => n.textContent)); } };
        walk(document); return out.join('\\n'); }""")


def download_text(page, locator) -> str:
    with page.expect_download(timeout=60_000) as dl:
        locator.click()
    return Path(dl.value.path()).read_text(errors="replace")


@pytest.mark.slow
@pytest.mark.parametrize("payload", PAYLOADS, ids=["img-onerror", "script", "markdown-js-link", "html-js-link"])
def test_a_payload_in_every_text_box_of_every_tab_runs_nowhere(page, server_url, payload):
    """The payload (followed by 400 characters) typed into every text box of every tab, then every button that
    may echo what was typed pressed (Draw broomstick, Run uncertainty, Run map, Sweep, Run): nothing runs, the
    page shows no javascript: link, every message quotes a bounded prefix of what was typed (never the whole
    400-character tail), and the one-page report and the exports carry the payload, if at all, only escaped."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    watch_xss(page)
    open_app(page, server_url)
    typed = payload + TAIL
    filled = {}
    for name in TABS:
        tab(page, name)
        page.wait_for_timeout(2000)  # a tab's view is built on its first visit
        filled[name] = fill_every_box(page, typed)
    # Each tab's boxes: the numbers, names and lists a user types (none on the results or gain tabs).
    assert sum(filled.values()) >= 20 and filled["Torque & drag"] >= 2 and filled["Design map & uncertainty"] >= 6, \
        filled
    # Each button that may echo a typed value, with the refusal it gives (None: the typed numbers were refused as
    # typed, so it runs the case; then Cancel). The alert shows the last message: each is checked as it comes.
    for button, tab_name, echo in (("Draw broomstick", "Torque & drag", "Broomstick not drawn"),
                                   ("Run uncertainty", "Design map & uncertainty", "Uncertainty not run"),
                                   ("Run map", "Design map & uncertainty", None), ("Sweep", "Parameter sweep", None),
                                   ("Run", "Results", None)):
        tab(page, tab_name)
        page.get_by_role("button", name=button, exact=True).first.click()
        if echo is not None:
            page.get_by_text(echo).first.wait_for(timeout=30_000)
            assert TAIL[:250] not in shown_text(page), f"{echo}: the message quotes the whole typed value"
            continue
        page.wait_for_timeout(1500)
        cancels = page.get_by_role("button", name="Cancel", exact=True)
        for i in range(cancels.count()):
            if cancels.nth(i).is_visible() and cancels.nth(i).is_enabled():
                try:
                    cancels.nth(i).click(timeout=2000)
                except PlaywrightTimeout:  # it ended (and its Cancel was disabled) between the look and the click
                    pass
        page.wait_for_timeout(1000)
    assert not xss_ran(page), page.detf_dialogs
    assert page.locator("img[src='x']").count() == 0
    text = shown_text(page)
    assert TAIL[:250] not in text, "a message quotes the whole of a long typed value"
    downloads = {"report": download_text(page, page.get_by_role("button", name="One-page report (HTML)")),
                 "case": download_text(page, page.get_by_role("button", name="Save case (JSON)"))}
    tab(page, "Torque & drag")
    downloads["broomstick export"] = download_text(page, page.locator(".detf-export-broomstick").first)
    for name, body in downloads.items():
        for raw in RAW:
            assert raw not in body, f"{name} carries {raw!r} unescaped"
    assert not xss_ran(page), page.detf_dialogs
