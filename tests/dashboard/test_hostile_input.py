"""The dashboard against hostile users, without a server: the run queue, a destroyed session,
the shared cache, uploaded cases naming files, and the server-side upload cap."""
from __future__ import annotations

import json
import threading
import time

import panel as pn
import pytest

from conftest import STUDY_CASE
from dashboard import uploads
from dashboard.app import App
from dashboard.runs.cache import BASELINES, RESULTS
from dashboard.runs.queue import RunQueue
from dashboard.text import plain
from engine import study

QUICK = {"numerics.transient": 1.0, "numerics.duration": 3.0}


# ------------------------------------------------------------------------------------------ run queue
def test_queue_runs_at_most_slots_at_once_first_come_first_served():
    """Six runs on a two-slot queue: never more than two at once, started in the order they asked, and each
    waiting run told its place (1 = next). Each run asks only once the one before it holds a slot or has been
    told its place (no sleeps to race on a loaded machine)."""
    q = RunQueue(slots=2)
    active, peak, order, places = [0], [0], [], {}
    lock = threading.Lock()
    go = threading.Event()  # the first two hold their slots until every run has asked

    def user(i):
        q.acquire(threading.Event(), on_place=lambda n, i=i: places.setdefault(i, []).append(n))
        held = 1
        with lock:
            active[0] += held
            peak[0] = max(peak[0], active[0])
            order.append(i)
        go.wait(10)
        time.sleep(0.04 * (i + 1))  # staggered releases: the queue moves one place at a time
        with lock:
            active[0] -= held
        q.release(held)

    threads = []
    for i in range(6):
        threads.append(threading.Thread(target=user, args=(i,)))
        threads[-1].start()
        deadline = time.monotonic() + 10
        while not (i in order or places.get(i)) and time.monotonic() < deadline:
            time.sleep(0.005)
    assert places[5][0] == 4  # fifth in line (2, 3, 4 ahead of it... and then it)
    go.set()
    for t in threads:
        t.join(10)
    assert peak[0] <= 2 and q.busy == 0 and q.waiting == 0
    assert order == list(range(6))
    assert places[5][-1] == 1  # then next


def test_a_lone_run_borrows_a_free_second_slot_but_not_one_someone_waits_for():
    q = RunQueue(slots=2)
    q.acquire(threading.Event())
    assert q.borrow(1) == 1  # free, and nobody waits
    q.release(1)
    done = threading.Event()
    waiter = threading.Thread(target=lambda: (q.acquire(threading.Event()), done.wait(5), q.release(1)))
    q.acquire(threading.Event())  # both slots taken: the next user has to wait
    waiter.start()
    while q.waiting == 0:
        time.sleep(0.01)
    q.release(1)  # a slot is free, but the waiting user gets it, not a borrower
    assert q.borrow(1) == 0
    done.set()
    waiter.join(5)
    assert q.borrow(1) == 1
    q.release(2)
    assert q.busy == 0


def test_cancel_leaves_the_queue_at_once():
    q = RunQueue(slots=1)
    q.acquire(threading.Event())
    cancel = threading.Event()
    result = []
    t = threading.Thread(target=lambda: result.append(_try(q, cancel)))
    t.start()
    time.sleep(0.3)
    assert q.waiting == 1
    cancel.set()
    t.join(2)
    assert result == ["cancelled"] and q.waiting == 0
    q.release(1)


def _try(q, cancel):
    try:
        q.acquire(cancel)
    except study.Cancelled:
        return "cancelled"
    return "acquired"


def test_waiting_session_is_told_its_place_and_runs_after():
    """With the only slot busy, a Run waits, says so in the status, and completes once the slot frees."""
    app = App()
    assert app.session.update(QUICK)
    app.placement_settings.param.update(start=75.0, stop=150.0, count=2)
    app.sweep_settings.param.update(count=2)
    q = RunQueue(slots=1)
    app.runner.queue = q
    q.acquire(threading.Event())
    RESULTS.clear()
    assert app.run()
    deadline = time.time() + 10
    while "place 1 in the queue" not in app.runner.status and time.time() < deadline:
        time.sleep(0.05)
    assert "Waiting for a free compute slot: place 1 in the queue" in app.runner.status
    q.release(1)
    assert app.runner.wait(300)
    assert app.runner.status.startswith("Done"), app.runner.status


def test_destroyed_session_stops_its_run():
    """Bokeh's on_session_destroyed callback (what a closed tab ends in) stops the run as Cancel does, and
    nothing more is posted to the gone session."""
    app = App()
    assert app.session.update({"numerics.transient": 1.0, "numerics.duration": 60.0})
    RESULTS.clear()
    BASELINES.clear()
    assert app.run()
    time.sleep(1.0)
    t0 = time.perf_counter()
    app.runner._session_destroyed(None)
    assert app.runner.wait(5)
    assert time.perf_counter() - t0 < 2.0
    assert app.session.placement is None


# ------------------------------------------------------------------------------------------ shared cache
def test_shared_cache_keeps_one_sessions_notes_from_another(tmp_path):
    """Two sessions with the same survey numbers share cached runs, but B's results must not carry A's
    private survey notes (A's survey file has a preamble line 'Client: SECRET-CO', quoted in a unit note)."""
    from engine.case import parse_case

    (tmp_path / "a.csv").write_text("Client SECRET-CO\nDepth units: m   SECRET-CO\nMD,Inc,Azi\n0,0,0\n500,10,45\n"
                                    "1500,45,45\n3000,88,45\n4200,90,45\n")
    doc = json.loads(STUDY_CASE.read_text())
    doc["survey"] = {"file": "a.csv"}
    case_a = parse_case(doc, base_dir=tmp_path)
    assert any("SECRET" in n for n in case_a.notes)
    case_b = parse_case(case_a.document)  # the same numbers, stations inline: no notes
    assert case_b.key == case_a.key and not any("SECRET" in n for n in case_b.notes)
    a, b = App(case_a), App(case_b)
    for s in (a, b):
        assert s.session.update(QUICK)
        s.placement_settings.param.update(start=75.0, stop=150.0, count=2)
        s.sweep_settings.param.update(count=2)
    RESULTS.clear()
    BASELINES.clear()
    assert a.run(blocking=True) and b.run(blocking=True)
    assert "from cache" in b.runner.status
    notes = b.session.placement.notes + b.session.detf.tool.notes + b.session.detf.baseline.notes
    assert not any("SECRET" in n for n in notes)
    from dashboard import exports
    assert "SECRET" not in exports.report_html(b.session).decode()


# ------------------------------------------------------------------------------------------ uploaded cases
@pytest.mark.parametrize("ref", ["/etc/passwd", "../../../etc/hostname", "/dev/zero", "study.json", "nope.csv"])
def test_uploaded_case_naming_a_server_path_is_refused_revealing_nothing(ref):
    """Whether the path exists, is a device or a survey, the message is the same and names no path."""
    app = App()
    doc = json.loads(STUDY_CASE.read_text())
    doc["survey"] = {"file": ref}
    before = app.session.case
    assert not app.session.load_case_bytes(json.dumps(doc).encode(), "evil.json")
    assert app.session.case is before
    assert app.session.alert == ("Case 'evil.json' not opened: survey.file: a case opened here must carry its "
                                 "survey inline ('stations'); upload the survey file in the Trajectory tab instead")


@pytest.mark.parametrize("data", [b"[" * 100_000, b'{"name": ' + b"9" * 5000 + b"}", b'{"survey": {"file": null}}',
                                  json.dumps({"survey": {"stations": [[0, 0, 0], [10 ** 400, 0, 0]]}}).encode()])
def test_malformed_case_uploads_show_a_message(data):
    app = App()
    assert not app.session.load_case_bytes(data, "x.json")
    assert app.session.alert_kind == "danger" and "not" in app.session.alert


# ------------------------------------------------------------------------------------------ upload cap
def _chunks(name, data, chunk):
    """The messages the drop zone's browser side sends for `data` (`model.send_msg`), in order."""
    total = max(1, -(-len(data) // chunk))
    for i in range(total):
        yield {"name": name, "chunk": i + 1, "total_chunks": total, "data": data[i * chunk:(i + 1) * chunk]}


def _held(d) -> int:
    return sum(len(b) for bs in d._file_buffer.values() for b in bs)


def test_dropper_refuses_an_oversized_upload_on_the_server_and_keeps_nothing():
    """A client that skips the browser's size check sends 50 MB in chunks: the server stops keeping them at
    the cap, tells the user, and holds none of it; a small file still goes through."""
    refused = []
    d = uploads.BoundedDropper(5 * 2**20, on_refused=lambda n, s: refused.append((n, s)))
    big = b"0" * (50 * 2**20)
    kept_max = 0
    for msg in _chunks("big.csv", big, uploads.CHUNK_BYTES):
        d._handle_msg(msg)
        kept_max = max(kept_max, _held(d))
    assert refused and refused[0][0] == "big.csv"
    assert kept_max <= 5 * 2**20 + uploads.CHUNK_BYTES and _held(d) == 0 and "big.csv" not in d.value
    for msg in _chunks("ok.csv", b"MD,Inc,Azi\n0,0,0\n", uploads.CHUNK_BYTES):
        d._handle_msg(msg)
    assert d.value["ok.csv"].startswith(b"MD")


def test_dropper_refuses_a_claimed_huge_total_at_the_first_chunk():
    refused = []
    d = uploads.BoundedDropper(5 * 2**20, on_refused=lambda n, s: refused.append(s))
    d._handle_msg({"name": "x.json", "chunk": 1, "total_chunks": 10_000, "data": b"{"})
    assert refused and _held(d) == 0


def test_dropper_keeps_one_file_at_a_time_and_reads_a_file_given_again():
    """A second file started before the first is complete drops the first's chunks (a client cannot hold
    up to the cap once per file name); the same file given twice is read twice (a new `value` event)."""
    d = uploads.BoundedDropper(5 * 2**20)
    first = list(_chunks("a.csv", b"1" * (3 * uploads.CHUNK_BYTES), uploads.CHUNK_BYTES))
    d._handle_msg(first[0])
    d._handle_msg(first[1])
    assert _held(d) == 2 * uploads.CHUNK_BYTES
    d._handle_msg({"name": "b.csv", "chunk": 1, "total_chunks": 2, "data": b"2" * uploads.CHUNK_BYTES})
    assert _held(d) == uploads.CHUNK_BYTES and "a.csv" not in d._file_buffer
    d._handle_msg(first[2])  # the rest of the dropped file is ignored
    assert "a.csv" not in d.value
    events = []
    d.param.watch(lambda e: events.append(e), "value")
    for _ in range(2):
        d._handle_msg({"name": "c.csv", "chunk": 1, "total_chunks": 1, "data": b"MD\n"})
    assert len(events) == 2 and d.value["c.csv"] == b"MD\n"


def test_dropper_passes_on_the_browsers_own_refusal():
    refused = []
    d = uploads.BoundedDropper(5 * 2**20, on_refused=lambda n, s: refused.append((n, s)))
    d._handle_msg({"refused": "huge.las", "size": 80 * 2**20})
    assert refused == [("huge.las", 80 * 2**20)] and d.value == {}


XSS_PAYLOADS = ["<img src=x onerror=alert(1)>", "<script>window.__xss=21</script>", "[x](javascript:alert(1))",
                "<a href=javascript:alert(1)>x</a>"]


@pytest.mark.parametrize("payload", XSS_PAYLOADS)
def test_status_and_alert_are_escaped(payload):
    """The alert pane and the status lines (the main runner's and the Design map tab's) show user text as
    text: an <img onerror>, a <script>, a Markdown or HTML javascript: link quoted in a message stays text
    (the map tab's status pane showed the runner's text as Markdown: a <script> ran there)."""
    app = App()
    app.session.notify("danger", f"Case '{payload}' not opened")
    alert = app.main()[0]
    assert "<" not in alert.object and "](" not in alert.object
    assert alert.object == plain(app.session.alert)
    app.design.__panel__()  # the map tab's panes, as the page builds them
    app.design.runner.status = f"Run failed (Design map): {payload}. Previous results kept."
    shown = [p.object for p in app.design.__panel__().select(pn.pane.Markdown)
             if "Previous results kept" in str(p.object)]
    assert shown and all("<" not in t and "](" not in t for t in shown), shown
