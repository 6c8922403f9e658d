"""Where runs go: this machine's threads or a dask.distributed cluster, and who may choose which."""
