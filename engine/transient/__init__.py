"""The transient slide-drilling model: assembly of the lumped-mass model, the Numba kernels (with their
NumPy twin), and the runner that steps batches of runs."""
