"""One place that sets the Numba options for the whole project.

Kernels are compiled `nogil` (the dashboard runs them in threads, and sweeps run two at once),
`cache=True` (so a new process does not recompile), and with a *safe* fastmath subset: we allow
contraction (FMA) and reassociation-free flags only, because the stick test in the friction update
compares magnitudes and must not be rewritten under `nnan`/`ninf` assumptions.
"""
import numba

FASTMATH = {"contract", "arcp", "nsz"}


def jit(func=None, **options):
    """`numba.njit` with the project defaults; usable as `@jit` or `@jit(parallel=...)`."""
    opts = {"nogil": True, "cache": True, "fastmath": FASTMATH, "error_model": "numpy"}
    opts.update(options)
    if func is None:
        return lambda f: numba.njit(**opts)(f)
    return numba.njit(**opts)(func)
