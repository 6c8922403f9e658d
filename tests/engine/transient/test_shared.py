"""The shared-mesh kernel (`engine.transient.shared`) against the single-run kernel `dynamics.advance`: runs
of a placement sweep on the union of their tool nodes, one of them pump-open (a pair node), with μ_s > μ_k."""
from dataclasses import replace

import numpy as np
import pytest

from engine.transient import dynamics, runner, setup
from engine.transient.shared import SHARE_RTOL, SharedGroup, same_mesh
from engine.transient.steppers import Job

PLACEMENTS = (75.0, 120.0, 200.0, 333.0)


def tool_points(case):
    """The distances from the bit (m) of a case's tool nodes."""
    o = case.oscillator
    return (o.distance_from_bit, o.pulser_distance, o.distance_from_bit + o.length)


@pytest.fixture(scope="module")
def shared_models(study_case):
    case = study_case.with_values({"numerics.element_length": 8.0, "hole.static_friction_ratio": 1.2})
    cases = [case.with_value("oscillator.distance_from_bit", d) for d in PLACEMENTS]
    cases[1] = cases[1].with_value("oscillator.force_model", "pump_open")
    points = tuple(sorted({x for c in cases for x in tool_points(c)}))
    ms = [runner.planned_model(c, True, built=setup.build_model(c, True, mesh_points=points))[0] for c in cases]
    dt = min(m.dt for m in ms)
    return [replace(m, dt=dt) for m in ms]


def _single(model, n_samples, sps, args=None):
    u, v, state = model.u0.copy(), np.zeros_like(model.u0), np.array([0.0, 1.0, model.u0[-1], 0.0])
    out = [np.empty(n_samples) for _ in range(3)]
    args = model.kernel_args() if args is None else args
    dynamics.advance(u, v, *args, n_samples, sps, state, *out, 0, False, np.zeros(0), np.zeros(0))
    return u, v, out


def test_runs_of_a_sweep_share_the_union_mesh(shared_models):
    assert same_mesh(shared_models)
    assert shared_models[1].osc_pair_node >= 0  # the pump-open pair is exercised


def test_shared_kernel_matches_single_kernel(shared_models):
    """B = 4 runs on one mesh in `advance_shared` give `advance`'s WOB, bit and surface velocity and final
    node fields to 1e-12 of each field's scale, on the coefficients the group steps (which differ from each
    run's own by at most SHARE_RTOL, relative); most rows are shared (the special rows are the tools', the
    surface's and the bit's)."""
    sps, n = 4, 400
    jobs = [Job(i, None, m, True, None, n, True) for i, m in enumerate(shared_models)]
    g = SharedGroup(jobs, shared_models[0].dt, sps)
    g.advance(0, n // 2)
    g.advance(n // 2, n - n // 2)  # the kernel carries its whole state between calls
    assert g.special_rows <= 3 * len(shared_models) + 2
    assert np.count_nonzero(g.stick == 0.0) > 10  # rows without contact (the vertical section) are exercised
    for b, m in enumerate(shared_models):
        args = g.kernel_args(m)
        for mine, own in zip(args[:6], m.kernel_args()[:6]):
            assert np.all(np.abs(mine - own) <= SHARE_RTOL * np.abs(own))
        u, v, (wob, vbit, vtop) = _single(m, n, sps, args)
        for mine, ref in ((g.out[0][b], wob), (g.out[1][b], vbit), (g.out[2][b], vtop), (g.u[:, b], u),
                          (g.v[:, b], v)):
            scale = max(np.max(np.abs(ref)), 1e-30)
            assert np.max(np.abs(mine - ref)) <= 1e-12 * scale


def test_dropping_a_shared_run_does_not_change_the_others(shared_models):
    sps, n = 4, 200
    jobs = [Job(i, None, m, True, None, n, True) for i, m in enumerate(shared_models)]
    g = SharedGroup(jobs, shared_models[0].dt, sps)
    g.advance(0, n // 2)
    jobs[1].done = True
    g.drop_done()
    g.advance(n // 2, n - n // 2)
    for b, m in zip((0, 1, 2), (shared_models[0], shared_models[2], shared_models[3])):
        u, _, (wob, _, _) = _single(m, n, sps, g.kernel_args(m))
        assert np.max(np.abs(g.out[0][b] - wob)) <= 1e-12 * np.max(np.abs(wob))
        assert np.max(np.abs(g.u[:, b] - u)) <= 1e-12 * np.max(np.abs(u))


def test_tools_are_per_run_arrays_of_k_slots(shared_models):
    """The seam for several tools per run: a second tool slot with node −1 changes nothing, and a tool split
    into two halves on the same node (amplitude / 2 each) gives the same run to rounding."""
    sps, n = 4, 200
    jobs = [Job(i, None, m, True, None, n, True) for i, m in enumerate(shared_models)]
    one, two = SharedGroup(jobs, shared_models[0].dt, sps), SharedGroup(jobs, shared_models[0].dt, sps)
    two.tool_node = np.concatenate([two.tool_node, np.full_like(two.tool_node, -1)], axis=1)
    two.tool_pair_node = np.concatenate([two.tool_pair_node, np.full_like(two.tool_pair_node, -1)], axis=1)
    for name in ("tool_amp", "tool_omega", "tool_phase"):
        a = getattr(two, name)
        setattr(two, name, np.concatenate([a, a], axis=1))
    one.advance(0, n)
    two.advance(0, n)
    assert np.array_equal(one.out[0], two.out[0])
    halves = SharedGroup(jobs, shared_models[0].dt, sps)
    halves.tool_node = np.concatenate([halves.tool_node] * 2, axis=1)
    halves.tool_pair_node = np.concatenate([halves.tool_pair_node] * 2, axis=1)
    halves.tool_amp = np.concatenate([halves.tool_amp / 2] * 2, axis=1)
    halves.tool_omega = np.concatenate([halves.tool_omega] * 2, axis=1)
    halves.tool_phase = np.zeros_like(halves.tool_amp)
    halves.advance(0, n)
    assert np.max(np.abs(halves.out[0] - one.out[0])) <= 1e-9 * np.max(np.abs(one.out[0]))


def test_single_and_batched_kernels_take_k_tool_slots(shared_models):
    """The same seam in `dynamics.advance` and `dynamics.advance_batch`: an empty second slot (node −1) gives
    the one-tool result bit for bit, and one tool as two halves on its node the same run to rounding."""
    from engine.transient.steppers import BatchGroup

    sps, n = 4, 150
    m = shared_models[1]  # the pump-open one: a pair node too
    args = list(m.kernel_args())
    u, _, (wob, _, _) = _single(m, n, sps)
    empty = list(args)
    for i, fill in zip(range(7, 12), (-1, -1, 0.0, 0.0, 0.0)):
        empty[i] = np.concatenate([args[i], np.full(1, fill, dtype=args[i].dtype)])
    u2, _, (wob2, _, _) = _single(m, n, sps, tuple(empty))
    assert np.array_equal(wob, wob2) and np.array_equal(u, u2)
    halves = list(args)
    for i in range(7, 12):
        halves[i] = np.concatenate([args[i], args[i]]) if i != 9 else np.concatenate([args[i], args[i]]) / 2
    _, _, (wob3, _, _) = _single(m, n, sps, tuple(halves))
    assert np.max(np.abs(wob3 - wob)) <= 1e-9 * np.max(np.abs(wob))
    jobs = [Job(i, None, x, True, None, n, True) for i, x in enumerate(shared_models)]
    one, two = BatchGroup(jobs, m.dt, sps), BatchGroup(jobs, m.dt, sps)
    two.tool_node = np.concatenate([two.tool_node, np.full_like(two.tool_node, -1)], axis=1)
    two.tool_pair_node = np.concatenate([two.tool_pair_node, np.full_like(two.tool_pair_node, -1)], axis=1)
    for name in ("tool_amp", "tool_omega", "tool_phase"):
        setattr(two, name, np.concatenate([getattr(two, name)] * 2, axis=1))
    one.advance(0, n)
    two.advance(0, n)
    assert np.array_equal(one.out[0], two.out[0])
    assert np.max(np.abs(one.out[0][1] - wob)) <= 1e-12 * np.max(np.abs(wob))  # and the single kernel's
