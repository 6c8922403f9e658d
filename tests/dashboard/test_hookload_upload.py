"""The Torque & drag tab's hookload upload shows its read and can be cancelled (`uploads.UploadTask`): Cancel
keeps the previous points, and a new well drops a read still going on for the old one."""
from __future__ import annotations

import threading
import time
from types import SimpleNamespace

import pytest

from dashboard.app import App
from engine.readers import hookloads

# A small hookload file as a rig exports it (bit depth, hookload, mode; units in the header).
HOOKLOADS = "Bit depth (m),Hookload (kN),Mode\n3000,820,pickup\n3000,610,slackoff\n3500,860,pickup\n"


@pytest.fixture
def slow_reader(monkeypatch):
    """read_measured held until the test releases it (a large file's read, in its worker thread)."""
    gate, started, finished = threading.Event(), threading.Event(), threading.Event()
    real = hookloads.read_measured

    def slow(*args, **kwargs):
        started.set()
        gate.wait(20)
        try:
            return real(*args, **kwargs)
        finally:
            finished.set()
    monkeypatch.setattr(hookloads, "read_measured", slow)
    return SimpleNamespace(gate=gate, started=started, finished=finished)


def _settle(done, limit=10.0):
    t0 = time.monotonic()
    while not done() and time.monotonic() - t0 < limit:
        time.sleep(0.02)


def test_a_hookload_read_shows_progress_and_cancel_keeps_the_previous_points(slow_reader):
    app = App()
    td, s = app.torque_drag, app.session
    slow_reader.gate.set()  # the first file is read at once
    td.read_upload("first.csv", HOOKLOADS.encode(), blocking=True)
    first = td.measured
    assert first is not None and "read in" in td.upload_task.status
    for event in vars(slow_reader).values():
        event.clear()  # the second file's read is held
    td.read_upload("second.csv", HOOKLOADS.encode(), blocking=False)
    assert slow_reader.started.wait(10)
    task = td.upload_task
    assert task.running and "reading" in task.status and 0 < task.progress < 100
    task.cancel()
    assert not task.running and "cancelled" in task.status
    assert s.alert_kind == "warning" and "previous points kept" in s.alert
    slow_reader.gate.set()
    assert slow_reader.finished.wait(10)
    time.sleep(0.3)  # the read's answer comes from its thread right after it returns
    assert td.measured is first and "first" in td.fit_text.object and "second" not in td.fit_text.object


def test_a_new_well_drops_a_hookload_read_of_the_old_one(slow_reader):
    app = App()
    td = app.torque_drag
    td.read_upload("old_well.csv", HOOKLOADS.encode(), blocking=False)
    assert slow_reader.started.wait(10)
    app.session.reset_to_study()  # a change of well while the old well's file is read
    assert not td.upload_task.running
    slow_reader.gate.set()
    assert slow_reader.finished.wait(10)
    time.sleep(0.3)
    assert td.measured is None
