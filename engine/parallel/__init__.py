"""Where runs go: this machine's threads or a dask.distributed cluster, and who may choose which.

    executors   the executor protocol (map_batches) and its executors: LocalThreads (the engine's default),
                LocalExecutor, DaskExecutor
    clusters    which schedulers may be chosen and by whom, address checks, bounded connecting, and the
                executor a choice names (executor_from for the CLI, shared for the dashboard)
    warm_up     the dask worker plugin that compiles the kernels once per worker

It sits beside the study: the study hands it batches of `engine.transient.runner.RunRequest`s.
"""
