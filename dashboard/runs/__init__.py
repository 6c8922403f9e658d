"""Running the engine for the page, off the event loop.

    cache.py    the process-wide result cache and the baseline store that sessions share
    queue.py    the process-wide compute slots every session's run waits for
    jobs.py     what a run computes: the DETF and sweep jobs, each cached by what determines its result
    runner.py   the per-session background Runner (thread, progress, cancel, results back on the page)

Not to be confused with `engine.transient.runner`, which steps a batch of engine runs: this package decides
when and where the page's runs happen and how their results reach the page.
"""
