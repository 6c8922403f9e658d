"""The fix for Panel's lost-update race (`dashboard/panel_fix.py`), on Panel's own write path.

The race is played in a fixed order on an asyncio loop, with a socket type that records what is written
(Panel's `extra_socket_handlers` hook): a first batch of queued messages is being written when a second
batch is queued, and the first write completes before the second batch's task starts. Unpatched, Panel's
second task returns without writing, and the second message is never sent.
"""
from __future__ import annotations

import asyncio
import threading

import pytest
from bokeh.document import Document
from panel.io import document as pdoc

from dashboard import panel_fix


class RecordingSocket:
    def __init__(self):
        self.sent, self.pending = [], []


class Connection:
    def __init__(self, socket):
        self._socket = socket


def write(conn, events=None, msg=None):
    """What Panel calls to write `msg`: record it; the first write completes when the test says, later ones
    at once."""
    socket = conn._socket
    socket.sent.append(msg)
    future = asyncio.get_running_loop().create_future()
    if socket.pending:
        future.set_result(None)
    socket.pending.append(future)
    return [future]


def queue(doc, conn, msg):
    """What `schedule_write_events` does, with a ready message: queue it, block, schedule its writer."""
    pdoc._WRITE_BLOCK[doc] = True
    pdoc._WRITE_MSGS.setdefault(doc, {}).setdefault(conn, []).append(msg)
    return asyncio.ensure_future(pdoc._dispatch_msgs(doc))


async def race(doc, conn):
    socket = conn._socket
    first = queue(doc, conn, "first")
    await asyncio.sleep(0)  # the first task writes, and waits for its write to complete
    assert socket.sent == ["first"]
    socket.pending[0].set_result(None)  # ... which completes now: the first task resumes next
    second = queue(doc, conn, "second")  # queued before the first task ends; its task starts after it
    await asyncio.wait_for(asyncio.gather(first, second), 2)


def in_own_loop(coroutine) -> None:
    """Run `coroutine` to its end on a new event loop in a thread of its own (another test may have left a
    loop running in this one)."""
    errors = []

    def run():
        try:
            asyncio.run(coroutine)
        except BaseException as exc:  # re-raised in the test's thread
            errors.append(exc)
    thread = threading.Thread(target=run)
    thread.start()
    thread.join(10)
    if errors:
        raise errors[0]


@pytest.fixture
def conn(monkeypatch):
    monkeypatch.setitem(pdoc.extra_socket_handlers, RecordingSocket, write)
    monkeypatch.setattr(pdoc, "_dispatch_msgs", pdoc._dispatch_msgs)  # undone after the test
    monkeypatch.setattr(panel_fix, "_installed", False)
    return Connection(RecordingSocket())


def test_a_message_queued_while_another_is_written_is_sent(conn):
    assert panel_fix.install()
    doc = Document()
    in_own_loop(race(doc, conn))
    assert conn._socket.sent == ["first", "second"]
    assert doc not in pdoc._WRITE_MSGS and doc not in pdoc._WRITE_BLOCK  # nothing left queued or blocked
