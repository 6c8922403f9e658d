"""Several tools in one string (issue 20): the kernels step K tools, one tool still gives today's result.

* One tool (the `oscillator` form, and a one-element `oscillators` list) gives the DETF runs the one-tool code
  gave at commit 28ec1d1 (tests/data/multi_tool/one_tool_reference.json) to 1e-9: the batched kernel, the
  single-run kernel (contact update) and a pump-open catalogue tool.
* Two identical tools at the same place behave as one tool of twice the force. Two tools cannot share a place
  in a real string (each is metres of steel and its own spring; the case refuses an overlap), so "the same
  place" is built at the model level: one tool's body and spring, with two forcing slots of force F on its
  pulser node, against the same model with one slot of 2F. The kernels add the two forces to the node's
  load one after the other (F + F instead of 2F: rounding only), so the two agree to 1e-9, far inside the
  mesh's accuracy, in all three kernels (single, batched, shared).
* K = 2 in the compiled kernel against its NumPy twin, and the batched and shared kernels against the
  single-run kernel for a mix of runs with two, one and no tools.
"""
import copy
import json
import math
from dataclasses import replace

import numpy as np
import pytest

from engine import study
from engine.case import parse_case
from engine.transient import dynamics, runner, setup
from engine.transient.shared import SharedGroup
from engine.transient.steppers import BatchGroup, Job

from conftest import DATA
from support.kernels import initial_state, kernel_and_twin, run_kernel

REFERENCE = json.loads((DATA / "multi_tool" / "one_tool_reference.json").read_text())["runs"]


def as_list(case, *more):
    """`case`'s document with its tool as a one-element `oscillators` list (plus `more` items)."""
    doc = copy.deepcopy(case.document)
    tool = doc.pop("oscillator")
    doc["oscillators"] = [tool, *more]
    return parse_case(doc)


def two_tool_case(study_case, **changes):
    """The study case with a second tool 450 m from the bit, 90° out of phase, pump-open (a pair node)."""
    case = study_case.with_values({"numerics.element_length": 8.0, **changes})
    upper = dict(case.document["oscillator"], distance_from_bit=450.0, phase=90.0, force_model="pump_open",
                 force_amplitude=15e3)
    return as_list(case, upper)


@pytest.mark.parametrize("variant", sorted(REFERENCE))
@pytest.mark.parametrize("form", ["oscillator", "oscillators"])
def test_one_tool_gives_todays_detf(study_case, variant, form):
    """The study case's 4 s DETF runs (tool, baseline, the tool's coarse companion, the WOB series' sum) as
    the one-tool code made them, to 1e-9 relative. Both forms of one tool give the same Oscillator, so the
    same runs; the kernels' tool loop with K = 1 and φ = 0 does today's arithmetic (sin(ω t + 0.0) is
    sin(ω t))."""
    ref = REFERENCE[variant]
    case = study_case.with_values({"numerics.duration": 4.0, "numerics.transient": 2.0, **ref["changes"]})
    if form == "oscillators":
        case = as_list(case)
        assert "oscillator" not in case.document
    d = study.detf(case)
    for got, want in ((d.tool.mean_wob, ref["tool_mean_wob"]), (d.baseline.mean_wob, ref["baseline_mean_wob"]),
                      (d.tool.mean_wob_coarse, ref["tool_coarse"]), (float(d.tool.wob.sum()), ref["wob_sum"])):
        assert got == pytest.approx(want, rel=1e-9, abs=0)


def test_two_tool_model_has_each_tool(study_case):
    """Each tool has its nodes, its shock-tool spring (the element between its pulser node and its top), its
    force, ω and phase (rad), and its pump-open pair; the model's mass grows by both tools' mass over pipe."""
    case = two_tool_case(study_case)
    m = setup.build_model(case, True)
    base = setup.build_model(case, False)
    assert m.n_tools == 2
    lower, upper = case.oscillators
    for j, o in enumerate((lower, upper)):
        node = m.tool_nodes[j]
        assert m.md[node] == pytest.approx(case.bit_depth - o.pulser_distance)
        assert m.md[node - 1] == pytest.approx(case.bit_depth - o.distance_from_bit - o.length)
        assert m.k[node - 1] == pytest.approx(o.shock_tool_stiffness)
        assert m.tool_amps[j] == o.force_amplitude
        assert m.tool_omegas[j] == pytest.approx(2 * math.pi * o.frequency)
    assert list(m.tool_phases) == [0.0, pytest.approx(math.pi / 2)]
    assert m.tool_pair_nodes[0] == -1 and m.tool_pair_nodes[1] == m.tool_nodes[1] - 1
    pipe = case.string[1].linear_mass  # both tools sit in the 5" DP
    extra = sum((o.linear_mass - pipe) * o.length for o in case.oscillators)
    assert m.mass.sum() - base.mass.sum() == pytest.approx(extra, rel=1e-9)


@pytest.mark.parametrize("variant", ["plain", "contact_update"])
def test_two_tool_kernel_matches_numpy_twin(study_case, variant):
    """K = 2 (one pulser, one pump-open pair 90° out of phase) in the compiled kernel and the readable NumPy
    step: u, v and WOB after 300 steps agree to 1e-9 relative (same arithmetic, order may differ); the upper
    tool's pair node moves, so the test exercises both tools."""
    changes = {"numerics.contact_update": True} if variant == "contact_update" else {}
    m = setup.build_model(two_tool_case(study_case, **changes), True)
    u, v, ur, vr, wob_k, wob_r = kernel_and_twin(m)
    scale = np.max(np.abs(ur - m.u0)) + 1e-12
    assert np.max(np.abs(u - ur)) <= 1e-9 * scale
    assert np.max(np.abs(v - vr)) <= 1e-9 * (np.max(np.abs(vr)) + 1e-12)
    np.testing.assert_allclose(wob_k, wob_r, rtol=1e-9, atol=1e-6)
    assert abs(vr[m.tool_pair_nodes[1]]) > 0 and abs(vr[m.tool_nodes[0]]) > 0


def _single(model, n_samples, sps):
    u, v, state = initial_state(model)
    out = run_kernel(model, u, v, state, n_samples, sps)
    return u, v, out


def test_batched_and_shared_kernels_step_two_tools_as_the_single_kernel(study_case):
    """Runs with two tools, one tool and no tool padded into one `BatchGroup`, and two-tool runs (the upper
    tool at three places) on one mesh in a `SharedGroup`: WOB and final fields equal the single-run kernel's
    to 1e-12 of their scale."""
    case = two_tool_case(study_case)
    one = study_case.with_value("numerics.element_length", 8.0)
    models = [runner.planned_model(c, w)[0] for c, w in ((case, True), (one, True), (one, False))]
    dt = min(m.dt for m in models)
    models = [replace(m, dt=dt) for m in models]
    sps, n = 2, 3 * dynamics.TILE_STEPS + 5
    g = BatchGroup([Job(i, None, m, True, None, n, True) for i, m in enumerate(models)], dt, sps)
    assert g.tool_node.shape == (3, 2) and g.tool_node[1, 1] == g.tool_node[2, 0] == -1
    g.advance(0, n)
    for b, m in enumerate(models):
        u, v, (wob, _, _) = _single(m, n, sps)
        p = g.top[b]
        assert np.max(np.abs(g.out[0][b] - wob)) <= 1e-12 * np.max(np.abs(wob))
        assert np.max(np.abs(g.u[p:, b] - u)) <= 1e-12 * np.max(np.abs(u))

    cases = [case.with_value("oscillators.1.distance_from_bit", d) for d in (300.0, 450.0, 600.0)]
    points = tuple(sorted({x for c in cases for x in setup.tool_points(c)}))
    ms = [runner.planned_model(c, True, built=setup.build_model(c, True, mesh_points=points))[0] for c in cases]
    dt = min(m.dt for m in ms)
    ms = [replace(m, dt=dt) for m in ms]
    sg = SharedGroup([Job(i, None, m, True, None, n, True) for i, m in enumerate(ms)], dt, sps)
    sg.advance(0, n)
    for b, m in enumerate(ms):
        args = sg.kernel_args(m)
        u, v, state = initial_state(m)
        out = [np.empty(n) for _ in range(3)]
        dynamics.advance(u, v, *args, n, sps, state, *out, 0, False, np.zeros(0), np.zeros(0))
        assert np.max(np.abs(sg.out[0][b] - out[0])) <= 1e-12 * np.max(np.abs(out[0]))
        assert np.max(np.abs(sg.u[:, b] - u)) <= 1e-12 * np.max(np.abs(u))


def _same_place(model):
    """`model` (one tool) with its force doubled, and the same body and spring with two slots of the
    original force on the same pulser node: 'two identical tools at the same place' (module docstring)."""
    f = model.tool_amps[0]
    twice = replace(model, tool_amps=np.array([2 * f]))
    pair = replace(model, tool_nodes=np.repeat(model.tool_nodes, 2), tool_pair_nodes=np.repeat(model.tool_pair_nodes, 2),
                   tool_amps=np.array([f, f]), tool_omegas=np.repeat(model.tool_omegas, 2),
                   tool_phases=np.zeros(2))
    return twice, pair


@pytest.mark.parametrize("force_model", ["pulser", "pump_open"])
def test_two_identical_tools_at_one_place_act_as_one_of_twice_the_force(study_case, force_model):
    """2 × F on one node (and, pump-open, −2 × F on its pair) against 2F: WOB series and final fields of
    0.25 s on the study case agree to 1e-9 relative in the single, batched and shared kernels (the loads
    are restored exactly after every step: a restore in the wrong order with two tools on one node would
    leave F on it for good and the runs would drift apart)."""
    case = study_case.with_values({"numerics.element_length": 8.0, "oscillator.force_model": force_model})
    model, sps = runner.planned_model(case, True)
    twice, pair = _same_place(model)
    n = 50  # samples of 5 ms
    (u1, _, (w1, _, _)), (u2, _, (w2, _, _)) = _single(twice, n, sps), _single(pair, n, sps)
    np.testing.assert_allclose(w2, w1, rtol=1e-9)
    assert np.max(np.abs(u2 - u1)) <= 1e-9 * np.max(np.abs(u1))
    assert np.max(np.abs(w1 - _single(model, n, sps)[2][0])) > 1e3  # twice the force is another run
    for group in (BatchGroup, SharedGroup):
        jobs = [Job(i, None, m, True, None, n, True) for i, m in enumerate((twice, pair) * (6 if group is SharedGroup else 1))]
        g = group(jobs, model.dt, sps)
        g.advance(0, n)
        np.testing.assert_allclose(g.out[0][1], w1, rtol=1e-9)
        np.testing.assert_allclose(g.out[0][0], w1, rtol=1e-12)


def test_energy_gained_is_the_work_of_both_tools():
    """Rung 3 with two tools: a frictionless, undamped bar (1000 m, fixed bit) with a pulser at 500 m
    (10 Hz) and a pump-open pair at 200 m (7 Hz, 60° phase). For leapfrog the discrete energy
    E^n = ½ Σ m v^{n−½} v^{n+½} + ½ Σ k Δu^n² − Σ load u^n changes each step by exactly the work of the
    tool forces, ½ (u^{n+1} − u^n)·(f^n + f^{n+1}) (f: each tool's force on its node, minus it on its pair
    node; the fixed bit does no work). Over 4000 steps the books close to 1e-9 of the work done: a kernel
    that dropped a tool, its phase or its pair would miss by the work that tool did."""
    from conftest import straight_well_document
    doc = straight_well_document(damping=0.0)
    first = doc.pop("oscillator")
    second = dict(first, distance_from_bit=200.0, frequency=7.0, phase=60.0, force_model="pump_open",
                  force_amplitude=700.0)
    doc["oscillators"] = [first, second]
    m = setup.build_model(parse_case(doc), True)
    assert m.n_tools == 2 and m.tool_pair_nodes[1] >= 0

    def forces(t):
        f = np.zeros(m.n_nodes)
        for node, pair, amp, omega, phase in zip(m.tool_nodes, m.tool_pair_nodes, m.tool_amps, m.tool_omegas,
                                                 m.tool_phases):
            f[node] += amp * math.sin(omega * t + phase)
            if pair >= 0:
                f[pair] -= amp * math.sin(omega * t + phase)
        return f

    def potential(u):
        return 0.5 * np.sum(m.k * np.diff(u) ** 2) - np.sum(m.load * u)

    u, v, state = initial_state(m)
    energies, work, done = [], [], 0.0
    v_prev = v.copy()
    for step in range(4000):
        u_before, t_before = u.copy(), state[dynamics.STATE_TIME]
        run_kernel(m, u, v, state, 1)
        if step > 0:
            energies.append(0.5 * np.sum(m.mass * v_prev * v) + potential(u_before))
            work.append(done)
        done += 0.5 * np.dot(u - u_before, forces(t_before) + forces(state[dynamics.STATE_TIME]))
        v_prev = v.copy()
    gained = np.array(energies) - energies[0]
    work = np.array(work) - work[0]
    assert np.max(np.abs(work)) > 1.0  # the tools did work (J)
    assert np.max(np.abs(gained - work)) <= 1e-9 * np.max(np.abs(work)) + 1e-9
