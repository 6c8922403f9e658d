"""Uploads show their progress and can be cancelled: the parts received, the read (in a worker thread) and
the result applied; Cancel at any stage applies nothing of the file, and the previous trajectory or case stays.
"""
from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest

from dashboard.app import App
from dashboard.views import trajectory as trajectory_view
from support.held import hold

SURVEY = Path(__file__).resolve().parents[2] / "data" / "surveys" / "study_reconstructed.csv"


def _chunks(name, data, chunk):
    total = max(1, -(-len(data) // chunk))
    for i in range(total):
        yield {"name": name, "chunk": i + 1, "total_chunks": total, "data": data[i * chunk:(i + 1) * chunk]}


def _wait(test, limit=20.0):
    t0 = time.monotonic()
    while not test():
        if time.monotonic() - t0 > limit:
            raise AssertionError("timed out")
        time.sleep(0.01)


@pytest.fixture
def slow_reader(monkeypatch):
    """read_survey held until the test releases it (a large file's read, in its worker thread)."""
    return hold(monkeypatch, trajectory_view, "read_survey")


def test_a_survey_read_shows_progress_and_cancel_keeps_the_previous_trajectory(slow_reader):
    """While a survey is read the box says so (and Cancel is offered); Cancel then leaves the case, its
    trajectory and its name as they were, says so, and the read's late result is never applied."""
    app = App()
    t, s = app.trajectory, app.session
    before_traj, before_key, before_name = s.trajectory, s.case.key, s.case.name
    t.read_upload("slow_well.csv", SURVEY.read_bytes(), blocking=False)
    assert slow_reader.started.wait(10)
    task = t.upload_task
    assert task.running and "reading" in task.status and 0 < task.progress < 100
    task.cancel()
    assert not task.running and "cancelled" in task.status
    assert s.alert_kind == "warning" and "cancelled" in s.alert and "previous trajectory kept" in s.alert
    slow_reader.gate.set()
    assert slow_reader.finished.wait(10)
    time.sleep(0.3)  # the read's answer comes from its thread right after it returns
    assert s.trajectory is before_traj and s.case.key == before_key and s.case.name == before_name
    assert "loaded" not in s.alert and "cancelled" in task.status


def test_a_survey_read_not_cancelled_is_applied_with_its_progress_at_the_end(slow_reader):
    """The same slow read, not cancelled, is applied: the survey is the new well's and the bar is full."""
    app = App()
    t, s = app.trajectory, app.session
    before_key = s.case.key
    seen = []
    t.upload_task.param.watch(lambda e: seen.append(e.new), "progress")
    t.read_upload("slow_well.csv", SURVEY.read_bytes(), blocking=False)
    assert slow_reader.started.wait(10)
    slow_reader.gate.set()
    _wait(lambda: not t.upload_task.running)
    assert s.case.key != before_key and s.case.name == "slow_well" and "loaded" in s.alert
    assert t.upload_task.progress == 100 and "read in" in t.upload_task.status
    assert any(0 < p < 100 for p in seen)


def test_the_parts_received_show_as_progress_and_cancel_drops_them():
    """A file arriving in parts moves the bar part by part; Cancel drops what was received, the parts still
    coming are ignored, and the trajectory stays."""
    app = App()
    t, s = app.trajectory, app.session
    before = s.trajectory
    data = SURVEY.read_bytes()
    dropper = t.upload
    events = list(_chunks("parts.csv", data, len(data) // 4 + 1))
    assert len(events) == 4
    for ev in events[:2]:
        dropper._handle_msg(ev)
    task = t.upload_task
    assert task.running and task.progress == task.RECEIVED * 2 // 4 and "2 of 4" in task.status
    task.cancel()
    assert dropper._file_buffer == {} and "cancelled" in s.alert
    for ev in events[2:]:
        dropper._handle_msg(ev)  # the browser may still send the rest
    assert "parts.csv" not in (dropper.value or {}) and s.trajectory is before and not task.running


def test_a_case_read_can_be_cancelled_and_the_case_stays():
    """The Open case box has the same progress and Cancel: a cancelled case file is not opened."""
    app = App()
    s = app.session
    before = s.case.key
    gate, started = threading.Event(), threading.Event()
    data = s.case_bytes()

    def slow():
        started.set()
        gate.wait(20)
        from dashboard.state import read_case_upload
        return read_case_upload(data.replace(b'"name": "', b'"name": "other '), "other.json")
    done = []
    app.case_task.read("other.json", slow, lambda read: (done.append(1), app.session.load_case_bytes(data, "o", read)),
                       lambda exc: done.append(exc), blocking=False)
    assert started.wait(10) and app.case_task.running
    app.case_task.cancel()
    assert "cancelled" in s.alert and "unchanged" in s.alert
    gate.set()
    time.sleep(0.5)
    assert done == [] and s.case.key == before
