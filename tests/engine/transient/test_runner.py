"""The batched kernel and the runner: the batched kernel against the single-run reference kernel, padding,
drop-out, accuracy-controlled run length, one mesh for tool run and baseline, threads."""
import threading

import numpy as np
import pytest

from engine import study
from engine.case import parse_case
from engine.transient import dynamics, runner
from engine.transient.steppers import BatchGroup, Job

from conftest import short


def _single(model, n_samples, sps):
    u, v = model.u0.copy(), np.zeros_like(model.u0)
    state = np.array([0.0, 1.0, model.u0[-1], 0.0])
    out = [np.empty(n_samples) for _ in range(3)]
    dynamics.advance(u, v, *model.kernel_args(), n_samples, sps, state, *out, 0, False, np.zeros(0), np.zeros(0))
    return u, v, out


@pytest.fixture(scope="module")
def models(study_case):
    """Three runs of different node counts and force models sharing one dt: two placements (one pump-open,
    one at 18 Hz) and the baseline (no tool nodes)."""
    case = study_case.with_value("numerics.element_length", 8.0)
    cases = [(case.with_value("oscillator.distance_from_bit", 120.0), True),
             (case.with_values({"oscillator.distance_from_bit": 333.0, "oscillator.frequency": 18.0,
                                "oscillator.force_model": "pump_open"}), True),
             (case, False)]
    ms = [runner.planned_model(c, t)[0] for c, t in cases]
    dt = min(m.dt for m in ms)
    from dataclasses import replace
    return [replace(m, dt=dt) for m in ms]


def test_batched_kernel_matches_single_kernel(models):
    """B = 3 runs of different node counts (padded above the surface) stepped together in `advance_batch`
    give the single-run kernel's WOB, bit and surface velocity and final node fields to 1e-12 (relative to the
    field's scale) — the same arithmetic, only reordered over runs; in practice bit for bit."""
    sps, n = 4, 300
    job = [Job(i, None, m, True, None, n, True) for i, m in enumerate(models)]
    g = BatchGroup(job, models[0].dt, sps)
    assert len({m.n_nodes for m in models}) > 1  # padding is exercised
    g.advance(0, n)
    for b, m in enumerate(models):
        u, v, (wob, vbit, vtop) = _single(m, n, sps)
        p = g.top[b]
        for mine, ref in ((g.out[0][b], wob), (g.out[1][b], vbit), (g.out[2][b], vtop), (g.u[p:, b], u),
                          (g.v[p:, b], v)):
            scale = max(np.max(np.abs(ref)), 1e-30)
            assert np.max(np.abs(mine - ref)) <= 1e-12 * scale
        assert np.all(g.u[:p, b] == 0.0) and np.all(g.v[:p, b] == 0.0)  # padding stays inert


@pytest.mark.parametrize("document_nodes", ["study_8m", "tiny"])
def test_batched_kernel_tiles_match_the_single_kernel_at_their_edges(study_case, document_nodes):
    """The batched kernel advances tiles of TILE_ROWS rows × TILE_STEPS steps (parallelogram tiles): a pulser,
    a pump-open pair and the bit sitting on or next to a tile's edge, a step count that is not a multiple of
    TILE_STEPS, and a string shorter than one tile all give the single kernel's results to 1e-12."""
    from dataclasses import replace
    r = dynamics.TILE_ROWS
    if document_nodes == "tiny":
        case = parse_case(runner.WARM_UP_DOCUMENT).with_value("numerics.element_length", 15.0)  # < one tile
    else:
        case = study_case.with_value("numerics.element_length", 8.0)
    base, sps = runner.planned_model(case, True)
    n = base.n_nodes - 1
    assert (n < r) == (document_nodes == "tiny")
    rows = sorted({x for x in (0, 1, r - 2, r - 1, r, r + 1, 2 * r - 7, 3 * r, n - 1, n) if 0 <= x <= n})
    models = [replace(base, tool_nodes=np.array([x]),
                      tool_pair_nodes=np.array([(x + 1 if x < n else x - 1) if i % 2 else -1]),
                      tool_amps=np.array([2e4 + 100 * i]))
              for i, x in enumerate(rows)]
    steps = 3 * dynamics.TILE_STEPS + 5
    jobs = [Job(i, None, m, True, None, steps, True) for i, m in enumerate(models)]
    g = BatchGroup(jobs, base.dt, 1)
    g.advance(0, steps)
    for b, m in enumerate(models):
        u, v, (wob, vbit, vtop) = _single(m, steps, 1)
        for mine, ref in ((g.out[0][b], wob), (g.out[1][b], vbit), (g.out[2][b], vtop), (g.u[:, b], u),
                          (g.v[:, b], v)):
            assert np.max(np.abs(mine - ref)) <= 1e-12 * max(np.max(np.abs(ref)), 1e-30), (b, m.osc_node)


def test_dropping_a_run_does_not_change_the_others(models):
    """Finished runs drop out (arrays compacted, padding trimmed): the runs left continue exactly as if alone."""
    sps, n = 4, 200
    jobs = [Job(i, None, m, True, None, 2 * n, True) for i, m in enumerate(models)]
    g = BatchGroup(jobs, models[0].dt, sps)
    g.advance(0, n)
    jobs[0].done = True
    g.drop_done()
    g.advance(n, n)
    for b, m in enumerate(models[1:]):
        _, _, (wob, _, _) = _single(m, 2 * n, sps)
        assert np.max(np.abs(g.out[0][b] - wob)) <= 1e-12 * np.max(np.abs(wob))
    assert np.max(np.abs(jobs[0].wob[:n] - _single(models[0], n, sps)[2][0])) <= 1e-12 * 1e5


def test_static_friction_holds_a_node_the_kinetic_would_let_slide():
    """The stick rule with static friction above kinetic: a node at rest (v = 0.0 exactly) is held if the μ_s
    impulse can stop it, a moving one only by the μ_k impulse. One free node with load F: stick_static > F Δt/m > stick."""
    m, dt, f = 10.0, 1e-3, 5.0
    def run(v0):
        u, v = np.zeros((2, 1)), np.full((2, 1), v0)
        k = np.zeros((1, 1))
        args = dict(dt_over_m=np.full((2, 1), dt / m), stick=np.full((2, 1), 0.5 * f * dt / m),
                    stick_static=np.full((2, 1), 2.0 * f * dt / m), damp=np.ones((2, 1)),
                    load=np.array([[f], [0.0]]))
        out = [np.empty((1, 1)) for _ in range(3)]
        dynamics.advance_batch(u, v, k, args["dt_over_m"], args["stick"], args["stick_static"], args["damp"],
                               args["load"], np.zeros(1, np.int64), np.ones(1), np.full((1, 1), -1),
                               np.full((1, 1), -1), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)),
                               np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1),
                               np.zeros(1), np.ones(1, np.bool_), dt, 1, 1, np.array([[0.0, 1.0, 0.0, 0.0]]), *out, 0)
        return v[0, 0]
    assert run(0.0) == 0.0  # at rest: static friction holds
    assert run(1e-3) == pytest.approx(1e-3 + 0.5 * f * dt / m)  # moving: kinetic friction only


def test_tool_run_and_baseline_share_the_mesh(study_case):
    """A 20 m element request is refined to λ/20 for both runs (it used to be only the tool run: 281 vs 210
    nodes); the baseline differs from the tool run by the tool's own nodes only (at most 3)."""
    case = study_case.with_value("numerics.element_length", 20.0)
    tool, base = study.build_model(case, True), study.build_model(case, False)
    assert tool.element_length == base.element_length < 20.0
    assert 0 <= tool.n_nodes - base.n_nodes <= 3
    default_tool, default_base = study.build_model(study_case, True), study.build_model(study_case, False)
    assert default_tool.element_length == default_base.element_length
    assert 0 <= default_tool.n_nodes - default_base.n_nodes <= 3


def test_default_mesh_from_the_wavelength_and_the_tool(study_case):
    """Default element length: λ/80 at the tool's frequency (λ = c_min / f), but no longer than the tool's
    shortest element (4 m): 15 Hz gives λ/80 ≈ 3.7 m, 5 Hz the tool's 4 m."""
    c = min(comp.wave_speed for comp in study_case.string)
    h, _ = study.element_length(study_case)
    assert h == pytest.approx(c / 15.0 / 80.0)
    slow, _ = study.element_length(study_case.with_value("oscillator.frequency", 5.0))
    assert slow == pytest.approx(4.0)


def test_fixed_duration_runs_keep_their_length(study_case):
    """numerics.duration given: the run is that long and averages after numerics.transient, as before."""
    run = study.simulate(short(study_case, duration=3.0, transient=1.0))
    assert run.duration == pytest.approx(3.0) and run.transient == pytest.approx(1.0)
    assert len(run.wob) == 600


def test_accuracy_controlled_baseline_meets_its_tolerance(study_case):
    """Without numerics.duration a baseline goes on until its mean WOB's sampling error is below
    tolerance/√2, after a detected transient and at least min_duration; it reports the time used and the
    error."""
    case = study_case.with_values({"numerics.element_length": 8.0, "numerics.tolerance": 150.0,
                                   "numerics.min_duration": 5.0})
    run = study.simulate(case, with_tool=False)
    assert run.converged and run.blocks == ()
    assert 5.0 <= run.duration < case.numerics.max_duration
    assert run.mean_wob_err <= 150.0 / np.sqrt(2)
    assert 0.0 <= run.transient < run.duration / 2 + 1e-9  # it starts from its own static state: little to cut
    tight = study.simulate(case.with_value("numerics.tolerance", 40.0), with_tool=False)
    assert tight.duration >= run.duration


def test_tool_run_stops_when_its_last_three_blocks_agree(study_case):
    """Without numerics.duration a tool run stops at the first check where its last three 1 s block means
    (18 Hz: 18 whole periods), the first starting at min_duration or later, agree within the tolerance; it
    averages exactly those blocks and reports them."""
    case = study_case.with_values({"numerics.element_length": 8.0, "numerics.min_duration": 5.0,
                                   "oscillator.frequency": 18.0})
    run = study.simulate(case)
    tol, per = case.numerics.tolerance, runner.settle_block(case.numerics.sample_interval, 18.0)
    assert per == 200  # 1 s at 5 ms
    assert run.converged and len(run.blocks) == 3
    assert max(run.blocks) - min(run.blocks) <= tol
    n = len(run.wob)
    assert np.allclose(run.blocks, run.wob[n - 3 * per:].reshape(3, per).mean(axis=1), rtol=0, atol=1e-9)
    assert run.mean_wob == pytest.approx(np.mean(run.wob[n - 3 * per:]), abs=1e-9)
    assert run.transient == pytest.approx(run.duration - 3.0)
    assert run.duration >= 5.0 + 3.0 - 1e-9
    # It stopped at the first check (every 0.5 s) where the rule held: half a second earlier it did not.
    earlier = n - 100
    if (earlier - 3 * per) * 0.005 >= 5.0 - 1e-9:
        assert not runner.settled(run.wob[:earlier], per, tol)
    # A tolerance no run can meet runs to max_duration and says so.
    capped = study.simulate(case.with_values({"numerics.tolerance": 1.0, "numerics.max_duration": 9.0}))
    assert not capped.converged and capped.duration == pytest.approx(9.0)
    assert any("block means agreed" in note for note in capped.notes)


def test_settle_block_is_whole_periods_of_the_tool():
    """A settle block holds a whole number of the tool's periods, so the oscillation does not leak into the
    block means: 15.5 Hz at 5 ms gives 16 periods (1.032 s), not 1 s."""
    assert runner.settle_block(0.005, 18.0) == 200
    assert runner.settle_block(0.005, 15.5) == round(16 / 15.5 / 0.005)
    assert runner.settle_block(0.005, 0.0) == 200


def test_max_duration_caps_a_run_and_says_so(study_case):
    """A tolerance the run cannot reach within max_duration stops it there, with a note."""
    case = study_case.with_values({"numerics.element_length": 8.0, "numerics.tolerance": 1.0,
                                   "numerics.min_duration": 1.0, "numerics.max_duration": 2.0})
    run = study.simulate(case)
    assert not run.converged and run.duration == pytest.approx(2.0)
    assert any("max_duration" in n for n in run.notes)


def test_mser_finds_a_decaying_start():
    """A record that decays exponentially (τ = 1 s) onto a noisy plateau: the detected transient ends after
    ~3τ (where the decay is below the noise) and before the middle; a record still drifting is not settled."""
    rng = np.random.default_rng(1)
    t = np.arange(1, 4001) * 0.005
    x = 100.0 + 50.0 * np.exp(-t) + rng.normal(0, 1.0, t.size)
    cut = runner.detect_transient(x, 0.005)
    assert cut is not None and 2.0 <= cut * 0.005 <= 10.0
    assert runner.detect_transient(100.0 * t, 0.005) is None


def test_detf_reports_sampling_and_numerical_error(study_case):
    """The DETF carries its sampling error (block averaging) and a numerical-error estimate from coarse
    companion runs (twice the element length, same window), both finite and positive."""
    d = study.detf(study_case.with_values({"numerics.element_length": 8.0, "numerics.min_duration": 5.0}))
    assert d.sampling_error == d.error > 0
    assert np.isfinite(d.numerical_error) and d.numerical_error > 0
    assert d.simulated_time == d.tool.duration + d.baseline.duration


def test_sweep_streams_rows_and_counts_simulated_seconds(study_case):
    """on_result gets every row as it is ready (all rows, same values as the table); progress reports
    simulated seconds ending at the runs' total."""
    case = short(study_case, duration=2.0, transient=1.0, **{"numerics.element_length": 8.0})
    rows, prog = [], []
    res = study.sweep(case, "oscillator.distance_from_bit", [100.0, 200.0, 300.0], on_result=rows.append,
                      progress=lambda done, total, msg: prog.append((done, total)))
    assert sorted(r["value"] for r in rows) == [100.0, 200.0, 300.0]
    by_value = {r["value"]: r["detf_N"] for r in rows}
    assert all(by_value[v] == d for v, d in zip(res.table["value"], res.table["detf_N"]))
    assert prog[-1][0] == pytest.approx(prog[-1][1]) == pytest.approx(4 * 2.0)
    assert res.simulated_time == pytest.approx(8.0)


def test_sweep_result_does_not_depend_on_batching(study_case):
    """Each run's length and result depend only on its own samples: one worker (one batch) and three
    workers (three batches) give the same table, bit for bit."""
    case = study_case.with_values({"numerics.element_length": 8.0, "numerics.min_duration": 3.0,
                                   "numerics.tolerance": 300.0})
    a = study.sweep(case, "oscillator.distance_from_bit", [100.0, 200.0, 300.0], workers=1).table
    b = study.sweep(case, "oscillator.distance_from_bit", [100.0, 200.0, 300.0], workers=3).table
    assert a.equals(b)


def test_parallel_sweeps_from_several_threads(study_case):
    """Four sweeps started from four threads at once (the dashboard's sessions) all finish, with the result a
    single sweep gives: the kernels are thread-safe (no threading-layer abort, no shared state)."""
    case = short(study_case, duration=1.5, transient=0.5, **{"numerics.element_length": 8.0})
    ref = study.sweep(case, "oscillator.frequency", [12.0, 18.0]).table
    out, errors = [None] * 4, []

    def work(i):
        try:
            out[i] = study.sweep(case, "oscillator.frequency", [12.0, 18.0], workers=2).table
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)
    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert not errors
    assert all(o is not None and o.equals(ref) for o in out)


def test_threading_layer_is_thread_safe():
    """The project pins a thread-safe Numba threading layer (omp or tbb, never workqueue)."""
    import numba

    from engine import jit  # noqa: F401 - sets the layer

    assert numba.config.THREADING_LAYER in ("omp", "tbb")


def test_frequency_sweep_baselines_follow_the_mesh(study_case):
    """The default element length follows the frequency (λ/80 above ≈ 14 Hz): a baseline is shared only by
    tool runs on its own mesh (5 and 10 Hz: 4 m; 40 Hz: finer). A sweep puts all its values on the finest
    mesh any of them needs, so a frequency sweep has one mesh and one baseline."""
    keys = {f: study.baseline_key(study_case.with_value("oscillator.frequency", f)) for f in (5.0, 10.0, 40.0)}
    assert keys[5.0] == keys[10.0] != keys[40.0]
    case = short(study_case, duration=1.0, transient=0.5)
    res = study.sweep(case, "oscillator.frequency", [10.0, 20.0, 30.0])
    assert res.runs == 3 + 1
    c = min(comp.wave_speed for comp in study_case.string)
    assert res.element_length == pytest.approx(c / 30.0 / 80.0)


def test_warm_up_runs_once():
    """runner.warm_up compiles/loads the kernels with a tiny run; a second call does nothing."""
    import time

    runner.warm_up()
    t0 = time.perf_counter()
    runner.warm_up()
    assert time.perf_counter() - t0 < 0.01


def test_one_baseline_sweep_is_split_across_workers():
    """A placement sweep has one baseline and 16 tool runs (one group): with 2 workers it must make 2 batches
    of about equal size, the baseline first with its tool runs, every request once and in order (whole
    groups put such a sweep on one core: 11.7 s instead of 5.0 s for the fixed-numerics benchmark)."""
    group = ["baseline"] + [f"tool {i}" for i in range(16)]
    batches = study.split_batches([group], parts=2)
    assert len(batches) == 2 and abs(len(batches[0]) - len(batches[1])) <= 1
    assert [r for b in batches for r in b] == group
    assert study.split_batches([], 2) == []


def test_batches_are_split_by_cost():
    """Runs on a finer mesh cost more (a frequency sweep's runs ≈ 3x a placement run's): contiguous batches of
    about equal cost, not of equal count — every request once and in order, and no batch's cost further
    from the mean than one request's."""
    group = [("placement", 1.0)] * 16 + [("frequency", 2.8)] * 7
    batches = study.split_batches([group], parts=2, cost=lambda r: r[1])
    assert [r for b in batches for r in b] == group
    sums = [sum(r[1] for r in b) for b in batches]
    assert abs(sums[0] - sums[1]) <= 2.8
    assert len(batches[0]) > len(batches[1])


def test_a_sweep_hands_its_parsed_cases_to_the_runner(study_case, monkeypatch):
    """In this process the runs of a sweep take their parsed cases with them (`RunRequest.case`): the runner
    parses no document again, and the runs are those of the parsed documents (the same DETFs)."""
    case = study_case.with_value("numerics.element_length", 8.0)
    values = [100.0, 200.0, 300.0]
    parsed = study.sweep(case, "oscillator.distance_from_bit", values, workers=1)

    def refuse(document):
        raise AssertionError("the runner parsed a document it was given the case of")

    monkeypatch.setattr(runner, "parse_case", refuse)
    given = study.sweep(case, "oscillator.distance_from_bit", values, workers=1)
    assert np.array_equal(given.table["detf_N"].to_numpy(), parsed.table["detf_N"].to_numpy())
    assert given.notes == parsed.notes


def test_runs_that_differ_in_the_tool_share_its_free_document(study_case):
    """`setup.tool_free_document` is `Case.without("oscillator")` as keys see it, without copying the sections
    (a deep copy per run was ≈ 8 % of an uncertainty study's CPU)."""
    from engine.case import canonical_json
    from engine.transient.setup import tool_free_document

    doc = tool_free_document(study_case)
    assert canonical_json(doc) == canonical_json(study_case.without("oscillator"))
    assert "oscillator" not in doc and doc["survey"] is study_case.document["survey"]
