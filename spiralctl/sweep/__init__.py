"""Sweeps: maps over variants of an aircraft, resumable results.

- :mod:`.sweep`   variants, executors, the resumable store of results
- :mod:`.cluster` the Dask cluster: connect, close, lost-cluster errors
"""
