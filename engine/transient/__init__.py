"""The transient slide-drilling model and the runs made with it.

    setup       from a case to the model a run steps (build_model), and the case's static profile
    model       the lumped-mass `Model` and its assembly (nodes, springs, loads, friction, time step)
    dynamics    the Numba kernels (single-run and batched) and their NumPy twin of one step
    steppers    the arrays around the kernels: a batched group of runs, a single run, each run's book-keeping
    shared      the shared-mesh kernel: runs on one mesh that differ only in a few rows (a sweep's tool runs)
    runner      the one run loop (`run_batch`): batching, run length, transient detection, error estimates
    run         what a run gives back: `Run`, `FrictionRecord`, and `Cancelled`

It imports only what lies below it (engine.well, engine.td, the case); the study builds on it.
"""
