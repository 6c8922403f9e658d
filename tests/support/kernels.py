"""Driving the compiled kernel from tests: a run of it from a model (`Model.kernel_args`), the initial state,
and the kernel beside its NumPy twin (used by the dynamics and the hydraulics tests)."""
import numpy as np

from engine.transient import dynamics


NO_ACC = np.zeros(0)  # the kernel's diagnostic accumulators, unused


def run_kernel(m, u, v, state, n_samples, steps_per_sample=1):
    out = [np.empty(n_samples) for _ in range(3)]
    dynamics.advance(u, v, *m.kernel_args(), n_samples, steps_per_sample, state, *out, 0, False, NO_ACC, NO_ACC)
    for o in out:
        assert np.all(np.isfinite(o))
    return out


def initial_state(m):
    return m.u0.copy(), np.zeros_like(m.u0), np.array([0.0, 1.0, m.u0[-1], 0.0])


def kernel_and_twin(m, steps=300):
    """`steps` steps of model `m` from its initial state by the compiled kernel and by the NumPy twin:
    (u, v, u_twin, v_twin, wob per step from the kernel, wob per step from the twin)."""
    u, v, state = initial_state(m)
    ur, vr, sr = u.copy(), v.copy(), state.copy()
    wob_k = run_kernel(m, u, v, state, steps)[0]
    wob_r = []
    for _ in range(steps):
        ur, vr, sr, w = dynamics.step_reference(ur, vr, sr, m)
        wob_r.append(w)
    return u, v, ur, vr, wob_k, wob_r
