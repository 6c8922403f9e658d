"""Who chooses the cluster: the CLI's --scheduler is checked before any connection; the dashboard offers only
the clusters its operator configured; a silent scheduler costs at most the connect timeout and holds no compute
slot; 'local' starts one LocalCluster for the whole process; a study's whole cost is checked before it starts.

A dask client unpickles what its scheduler sends, so connecting to an address is trusting it: these tests
pin that the page can never pick one (see engine/parallel/clusters.py).
"""
from __future__ import annotations

import subprocess
import sys
import threading
import time

import pytest

from conftest import REPO, STUDY_CASE
from support.network import Listener
from engine.parallel import clusters
from engine.errors import InputError

QUICK = {"numerics.duration": 3.0, "numerics.transient": 1.0, "numerics.element_length": 8.0}


@pytest.fixture
def listener():
    lst = Listener()
    yield lst
    lst.close()


@pytest.mark.parametrize("text, why", [
    ("tls://127.0.0.1:8786", "tls:// needs certificates"),
    ("ucx://127.0.0.1:8786", "scheme 'ucx' is not supported"),
    ("inproc://x", "scheme 'inproc' is not supported"),
    ("tcp://127.0.0.1", "no port"),
    ("tcp://127.0.0.1:0", "not a number from 1 to 65535"),
    ("tcp://127.0.0.1:65536", "not a number from 1 to 65535"),
    ("tcp://127.0.0.1:http", "not a number from 1 to 65535"),
    ("tcp://:8786", "is not a host name"),
    ("tcp://<script>x</script>:8786", "is not a host name"),
    ("tcp://[::1:8786", "expected [IPv6 address]:PORT"),
])
def test_bad_addresses_are_refused_by_name(text, why):
    """Each malformed address is one InputError saying what is wrong, before any connection is tried."""
    with pytest.raises(InputError, match=why.replace("[", r"\[").replace("]", r"\]")):
        clusters.canonical(text)


def test_good_addresses_are_written_out():
    assert clusters.parse_address("10.0.0.5:8786") == "tcp://10.0.0.5:8786"
    assert clusters.parse_address("TCP://sched.example.org:8786") == "tcp://sched.example.org:8786"
    assert clusters.parse_address("tcp://[::1]:8786") == "tcp://[::1]:8786"
    assert [clusters.canonical(s) for s in ("", "threads", "LOCAL", "Local", "local")] == \
        ["threads", "threads", "local", "local", "local"]


def test_a_long_typed_address_is_quoted_short():
    with pytest.raises(InputError) as err:
        clusters.parse_address("ucx://" + "x" * 20_000)
    assert len(str(err.value)) < 300


@pytest.mark.parametrize("address", ["tls://127.0.0.1:8786", "ucx://127.0.0.1:8786", "tcp://127.0.0.1"])
def test_cli_bad_scheduler_is_one_line_exit_2(address):
    """`detf sweep --scheduler ADDRESS` with a bad address: exit 2, one stderr line naming what is wrong, no
    traceback (before: 'internal error: TypeError' exit 1 for tls/ucx, a Client.__del__ traceback for a
    missing port)."""
    r = subprocess.run([sys.executable, "-m", "engine", "sweep", str(STUDY_CASE), "--param",
                        "oscillator.distance_from_bit", "--values", "100,200", "--scheduler", address],
                       capture_output=True, text=True, cwd=REPO, timeout=120)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2, r.stderr
    assert len(lines) == 1 and lines[0].startswith("detf: error: --scheduler"), r.stderr
    assert "Traceback" not in r.stderr


def test_silent_scheduler_is_refused_within_5_s(listener):
    """A listener that accepts and never answers: connect gives up within 5 s (distributed's own Client waited
    for ever, 92 s in the probe)."""
    t0 = time.monotonic()
    with pytest.raises(InputError, match="cannot reach a dask scheduler"):
        clusters.connect(listener.address)
    assert time.monotonic() - t0 <= 5.0
    assert listener.accepted >= 1  # it did try: the bound is on a real connection


def test_connect_from_a_thread_that_runs_an_event_loop(listener):
    """The same refusal from inside a running event loop (a server's loop thread, a notebook; in the full test
    suite another test leaves one running): asyncio.run cannot start there, so the probe has a thread of its
    own (it once reported 'not a dask scheduler (RuntimeError)' here instead)."""
    import asyncio

    caught = []

    async def inside_a_loop():
        try:
            clusters.connect(listener.address)
        except InputError as exc:
            caught.append(str(exc))

    # A thread of the test's own, for its loop: the suite may already run one in this thread.
    t = threading.Thread(target=lambda: asyncio.new_event_loop().run_until_complete(inside_a_loop()))
    t.start()
    t.join(30)
    assert caught and "cannot reach a dask scheduler" in caught[0], caught


def test_configured_clusters_come_from_the_operator_only():
    """$DETF_SCHEDULER, $DETF_SCHEDULERS and --scheduler in panel's --args make the list; a bad entry is left
    out (and logged), duplicates appear once, this machine is always first."""
    got = clusters.configured({"DETF_SCHEDULER": "LOCAL", "DETF_SCHEDULERS": "big=tcp://10.0.0.5:8786; bad=ucx://h:1;"
                               " again=tcp://10.0.0.5:8786"}, ["--scheduler", "lab=10.0.0.6:8786"])
    assert got == {"this machine": "threads", "dask cluster on this machine": "local",
                   "big": "tcp://10.0.0.5:8786", "lab": "tcp://10.0.0.6:8786"}
    assert clusters.configured({}, []) == {"this machine": "threads"}


def test_local_cluster_is_started_once_and_closed():
    """'local', 'LOCAL' and 'Local' are one LocalCluster for the whole process (each used to start another
    2-process cluster, left running after the browser closed); close_shared closes it."""
    try:
        a = clusters.shared("local")
        b = clusters.shared("LOCAL")
        c = clusters.shared("Local")
        assert a is b is c and a.cluster is not None
        cluster = a.cluster
    finally:
        clusters.close_shared()
    assert cluster.status.name == "closed"


def test_silent_scheduler_holds_no_compute_slot(listener, monkeypatch):
    """The map tab set to a configured silent scheduler: the run fails within about 5 s with a message naming
    it, and meanwhile it held no compute slot — another session's Run starts at once (in the probe a third
    session waited 83 s 'for a free compute slot')."""
    from dashboard.app import App
    from dashboard.runs import queue

    monkeypatch.setattr(queue, "QUEUE", queue.RunQueue(slots=1))
    a, b = App(), App()
    for app in (a, b):
        app.session.update(QUICK)
        app.design.runner.queue = app.runner.queue = queue.QUEUE
    a.design.offer(clusters.configured({"DETF_SCHEDULERS": f"silent={listener.address}"}))
    a.design.scheduler = "silent"
    a.design.x_settings.param.update(start=75.0, stop=100.0, count=2)
    a.design.y_settings.param.update(key="oscillator.frequency", start=15.0, stop=20.0, count=2)
    t0 = time.monotonic()
    assert a.design.run_map()
    while listener.accepted == 0 and time.monotonic() - t0 < 5:
        time.sleep(0.02)
    assert listener.accepted >= 1
    assert queue.QUEUE.busy == 0, "the connecting run took a compute slot"
    assert a.design.runner.wait(10)
    assert time.monotonic() - t0 <= 6.0
    assert "cannot reach a dask scheduler" in a.session.alert and listener.address in a.session.alert


def test_page_cannot_name_a_cluster(listener):
    """The map tab's scheduler is a select of the configured names: an address is refused as a value, and
    the runs of a page that tried go to this machine, never to the address (the listener sees nothing)."""
    from dashboard.app import App

    app = App()
    m = app.design
    assert list(m.param.scheduler.objects) == list(clusters.configured(__import__("os").environ, []))
    with pytest.raises(ValueError):
        m.scheduler = listener.address
    assert m.scheduler == clusters.THIS_MACHINE and listener.accepted == 0


def test_oversized_uncertainty_is_refused_before_it_starts():
    """487 samples × 40 placements at 1500 s (the probe: ≈ 140 CPU-hours, 2 GB before anything ran) is refused
    by name in well under a second, before any case is built; so is a smaller count whose runs are long."""
    import numpy as np

    from engine.case import load_case
    from engine.study.uq import uncertainty

    case = load_case(STUDY_CASE).with_values({"numerics.max_duration": 1500.0})
    vary = {"hole.friction_open": (0.25, 0.4)}
    t0 = time.monotonic()
    with pytest.raises(InputError, match="the study needs 19,520 runs; the limit is 5,000"):
        uncertainty(case, vary, 487, "oscillator.distance_from_bit", np.linspace(75, 450, 40))
    assert time.monotonic() - t0 < 1.0
    with pytest.raises(InputError, match="exceed the study limit of 5e\\+12 node-steps"):
        uncertainty(case, vary, 100, "oscillator.distance_from_bit", np.linspace(75, 450, 16))
