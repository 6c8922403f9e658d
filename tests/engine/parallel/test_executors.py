"""Executors: sweeps through this machine's threads and through a real dask.distributed LocalCluster
(worker processes on 127.0.0.1) give the same results, bit for bit; a worker killed mid-sweep loses nothing;
an unreachable scheduler is a clear error, quickly; Cancel cancels.

Runs are short (3 s simulated, 8 m elements): the point is where they run, not the physics.
"""
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

from conftest import REPO, STUDY_CASE
from engine import study
from engine.case import load_case
from engine.errors import InputError
from engine.parallel import clusters, executors
from engine.parallel.executors import DaskExecutor, LocalExecutor
from engine.parallel.warm_up import WarmUp
from engine.transient.runner import RunRequest
from engine.transient.runner import run_batch as simulate_batch

QUICK = {"numerics.duration": 3.0, "numerics.transient": 1.0, "numerics.element_length": 8.0}
QUICK_ARGS = [a for k, v in QUICK.items() for a in ("--set", f"{k}={v}")]
PLACEMENTS = [75.0, 100.0, 125.0, 150.0, 175.0, 200.0]


@pytest.fixture(scope="module")
def quick_case():
    return load_case(STUDY_CASE).with_values(QUICK)


@pytest.fixture(scope="module")
def cluster():
    """A real LocalCluster: 2 worker processes × 1 thread on 127.0.0.1, no web dashboard."""
    cluster, client = executors.local_cluster(workers=2)
    client.wait_for_workers(2, timeout=60)
    yield cluster, client
    client.close()
    cluster.close()


@pytest.fixture(scope="module")
def local_sweep(quick_case):
    return study.sweep(quick_case, "oscillator.distance_from_bit", PLACEMENTS)


def _same_sweep(a, b):
    pd.testing.assert_frame_equal(a.table, b.table, check_exact=True)
    assert a.recommendation == b.recommendation
    assert a.overlay == b.overlay
    assert a.notes == b.notes


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_local_executor_sweep_equals_plain_sweep(quick_case, local_sweep):
    """The same sweep through LocalExecutor (threads, batches) equals today's sweep exactly: same runs, same
    arithmetic, only the order of execution differs."""
    _same_sweep(local_sweep, study.sweep(quick_case, "oscillator.distance_from_bit", PLACEMENTS,
                                         executor=LocalExecutor(2)))


def test_dask_sweep_equals_local_sweep(quick_case, local_sweep, cluster):
    """A placement sweep through the LocalCluster (other processes, documents pickled there and back) gives
    the local table, recommendation, quarter-wave lines and notes exactly (no tolerance: same code, same
    inputs, same machine), and reports progress for every run as its batch comes back."""
    seen = []
    result = study.sweep(quick_case, "oscillator.distance_from_bit", PLACEMENTS, executor=DaskExecutor(cluster[1]),
                         progress=lambda done, total, what: seen.append((done, total)))
    _same_sweep(local_sweep, result)
    # Progress counts simulated seconds (3 s per run here): one report per run as its batch comes back,
    # rising to the total of all runs (the tool runs and their baseline).
    runs = len(PLACEMENTS) + 1
    assert len(seen) == runs and [d for d, _ in seen] == sorted(d for d, _ in seen)
    assert seen[-1][0] == seen[-1][1] == pytest.approx(QUICK["numerics.duration"] * runs)
    # The kernels were compiled/loaded once per worker at start-up, by the warm-up plugin.
    plugins = cluster[1].run(lambda dask_worker: list(dask_worker.plugins))
    assert len(plugins) == 2 and all(WarmUp.name in p for p in plugins.values())


def test_worker_killed_mid_sweep_loses_nothing(quick_case, local_sweep, cluster):
    """SIGKILL a worker process that is running a batch, at the first finished run: the scheduler re-runs its
    tasks on the other worker (the nanny restarts the killed one) and the sweep is complete and identical."""
    c = cluster[1]
    pids = c.run(os.getpid)
    killed = []

    def kill_busy_worker(done, total, what):
        if killed:
            return
        busy = [w for w, keys in c.processing().items() if keys] or list(pids)
        killed.append(busy[0])
        os.kill(pids[busy[0]], signal.SIGKILL)

    result = study.sweep(quick_case, "oscillator.distance_from_bit", PLACEMENTS, executor=DaskExecutor(c),
                         progress=kill_busy_worker)
    assert killed
    _same_sweep(local_sweep, result)
    c.wait_for_workers(2, timeout=60)


def die_once_batch(requests):
    """A batch function whose first call kills its worker process outright, mid-task (no exception to
    catch: the process is gone), then behaves as simulate_batch."""
    marker = Path(requests[0].tag[0])
    if not marker.exists():
        marker.write_text("died")
        os._exit(1)
    return simulate_batch(requests)


def test_task_whose_worker_dies_is_rerun_elsewhere(quick_case, cluster, tmp_path):
    """A batch whose worker dies while running it is re-run by the scheduler: map_batches still returns every
    batch's result, in order, equal to running them here."""
    marker = str(tmp_path / "died")
    batches = [[RunRequest(quick_case.with_value("oscillator.distance_from_bit", d).document, True, (marker, d))]
               for d in (80.0, 120.0, 160.0)]
    done = []
    got = DaskExecutor(cluster[1]).map_batches(die_once_batch, batches, on_done=lambda i, r: done.append(i))
    assert Path(marker).read_text() == "died"
    assert sorted(done) == [0, 1, 2]
    want = [simulate_batch(b) for b in batches]
    assert [r.mean_wob for b in got for r in b] == [r.mean_wob for b in want for r in b]
    cluster[1].wait_for_workers(2, timeout=60)


@pytest.mark.parametrize("make", [lambda c: LocalExecutor(2), lambda c: DaskExecutor(c[1])], ids=["threads", "dask"])
def test_cancel_stops_and_raises(quick_case, cluster, make):
    """Setting the cancel event after the first finished batch raises study.Cancelled without waiting for the
    rest: of 8 batches far fewer than 8 come back."""
    cancel = threading.Event()
    done = []
    batches = [[RunRequest(quick_case.with_value("oscillator.distance_from_bit", 75.0 + 5 * i).document, True, i)]
               * 2 for i in range(8)]

    def on_done(i, r):
        done.append(i)
        cancel.set()

    with pytest.raises(study.Cancelled):
        make(cluster).map_batches(simulate_batch, batches, on_done=on_done, cancel=cancel)
    assert 1 <= len(done) < 8


def test_unreachable_scheduler_is_an_input_error_quickly():
    """Nothing listens on the port: InputError naming the address within the connect timeout (+ slack for a
    loaded machine), not a hang."""
    address = f"tcp://127.0.0.1:{_free_port()}"
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="cannot reach a dask scheduler"):
        clusters.executor_from(address, timeout=2.0)
    assert time.perf_counter() - t0 < 10.0


def test_executor_from_names(monkeypatch):
    """'' / 'threads' mean this machine's threads (None); the DETF_SCHEDULER variable is read when no spec is
    given."""
    monkeypatch.delenv(clusters.ENV_VAR, raising=False)
    assert clusters.executor_from(None) is None and clusters.executor_from("threads") is None
    monkeypatch.setenv(clusters.ENV_VAR, f"tcp://127.0.0.1:{_free_port()}")
    with pytest.raises(InputError):
        clusters.executor_from(None, timeout=1.0)


def detf_cli(*args, env=None):
    return subprocess.run([sys.executable, "-m", "engine", *map(str, args)], capture_output=True, text=True,
                          cwd=REPO, timeout=600, env=env)


def test_cli_unreachable_scheduler_exits_2_quickly():
    """`detf sweep --scheduler tcp://127.0.0.1:<closed port>` exits 2 with one line naming the address, and the
    scheduler costs at most its 5 s connect timeout (+ 10 s slack for a loaded machine) over the same command
    refused for a bad key before connecting (which times Python's start-up and the case loading)."""
    address = f"tcp://127.0.0.1:{_free_port()}"
    args = ["sweep", STUDY_CASE, "--param", "oscillator.frequency", "--values", "15Hz,18Hz", *QUICK_ARGS]
    t0 = time.perf_counter()
    base = detf_cli(*args, "--set", "hole.no_such_key=1", "--scheduler", address)
    t_base = time.perf_counter() - t0
    assert base.returncode == 2 and "no_such_key" in base.stderr
    t0 = time.perf_counter()
    r = detf_cli(*args, "--scheduler", address)
    assert r.returncode == 2, r.stderr
    assert time.perf_counter() - t0 - t_base < clusters.CONNECT_TIMEOUT + 10.0
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("detf: error: scheduler") and address in last
    env = dict(os.environ, DETF_SCHEDULER=address)
    r = detf_cli("map", STUDY_CASE, "--x", "oscillator.distance_from_bit=75:100:25", "--y",
                 "oscillator.frequency=15Hz,18Hz", *QUICK_ARGS, env=env)
    assert r.returncode == 2 and address in r.stderr


def test_cli_sweep_through_scheduler_equals_local(cluster):
    """`detf sweep --scheduler ADDRESS` (a real scheduler) prints the same rows as without it, and says where
    the runs went."""
    import json

    args = ["sweep", STUDY_CASE, "--param", "oscillator.distance_from_bit", "--values", "75:150:25", *QUICK_ARGS]
    env = {k: v for k, v in os.environ.items() if k != clusters.ENV_VAR}
    local = detf_cli(*args, env=env)
    remote = detf_cli(*args, "--scheduler", cluster[0].scheduler_address, env=env)
    assert local.returncode == 0 and remote.returncode == 0, remote.stderr
    assert json.loads(local.stdout) == json.loads(remote.stdout)
    assert "note: runs go to dask scheduler tcp://127.0.0.1:" in remote.stderr
    assert "note: runs go to this machine" in local.stderr


LONG = {"numerics.duration": 3600.0, "numerics.transient": 1.0, "numerics.element_length": 8.0}


@pytest.mark.parametrize("kind", ["threads", "dask"])
def test_cancel_frees_every_worker_within_a_second(quick_case, cluster, kind):
    """Cancel during a sweep of long runs (3600 s simulated each, seconds of CPU per batch): the sweep raises
    Cancelled and every worker is free again within 1 s of the cancel — batches already running stop too,
    not only the queued ones (on dask a batch used to run to its end on its worker). 1 s is the bound a user
    waiting on Cancel should see; the checks poll every 0.25 s (dask) / the runner's chunk (threads), well
    inside it."""
    case = quick_case.with_values(LONG)
    cancel = threading.Event()
    ex = LocalExecutor(2) if kind == "threads" else DaskExecutor(cluster[1])
    raised = []

    def sweep():
        try:
            study.sweep(case, "oscillator.distance_from_bit", [80.0, 120.0, 160.0, 200.0], executor=ex,
                        cancel=cancel, workers=2)
        except study.Cancelled:
            raised.append(time.monotonic())

    t = threading.Thread(target=sweep)
    t.start()
    time.sleep(4.0)  # the batches are running (each takes far longer than this)
    assert t.is_alive(), "the runs ended before the cancel: make them longer"
    cancelled_at = time.monotonic()
    cancel.set()
    t.join(5)
    assert raised and raised[0] - cancelled_at < 1.0, "map_batches did not raise Cancelled within 1 s"
    if kind == "threads":
        def busy():
            return [th for th in threading.enumerate() if th.name.startswith("ThreadPoolExecutor")]
        while busy() and time.monotonic() - cancelled_at < 3.0:
            time.sleep(0.05)
        assert not busy() or time.monotonic() - cancelled_at < 1.0
        freed = time.monotonic() - cancelled_at
    else:
        client = cluster[1]
        workers = list(client.scheduler_info()["workers"])
        probes = [client.submit(time.monotonic, workers=[w], pure=False) for w in workers]
        done = [p.result(timeout=30) for p in probes]  # runs when the worker's one thread is free
        freed = max(done) - cancelled_at
    assert freed < 1.0, f"a worker was still busy {freed:.2f} s after the cancel"
