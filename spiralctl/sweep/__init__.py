"""Sweeps that outgrow one map: chunks, executors, resumable results, sensitivity.

A sweep is a list of aircraft *variants* (the aircraft itself, a family in one
derivative such as ``Cnb = 0.04 ... 0.09``, or Monte Carlo draws with every
derivative perturbed) times a grid of gliding turns V x phi0 x gamma0. Its
cells are numbered variant-major (variant, then V, then phi0, then gamma0,
as :func:`spiralctl.maps.recovery.recovery_map` orders one map) and cut into
chunks of consecutive cells; a chunk may hold cells of several variants.
Each chunk is classified by the map engine,
:func:`spiralctl.maps.recovery.classify_cells`, in ONE batched call with per-cell
parameter vectors (``params`` of shape (P, n)), on an executor:

- in-process (the default),
- a local process pool (``workers=N``),
- a Dask distributed cluster (``scheduler="tcp://HOST:PORT"``, the optional
  extra ``spiralctl[distributed]``); the scheduler re-runs on another worker
  the chunk of a worker that dies.

Why one batched call per chunk: the batch integrator's cost per call is
dominated by a fixed Python overhead per integration step, so a chunk of 16
cells costs about as much as one of 256 (``benchmarks/bench_sweep.py``
prints the fixed cost per chunk). Batching 8 Monte Carlo variants of a
165-cell grid into one call took 4.0 s against 22.6 s for one call per
variant, with the same class in every cell (measured on a 2-core virtual
machine while choosing this design).

Results are written chunk by chunk, in the client process, as they finish:
CSV part files in the output directory (``parts/part-000012.csv``, each
written to a temporary name, flushed to disk and renamed, so a part is
whole or absent), next to a ``manifest.json`` that pins the sweep's
definition (aircraft, grid, variants, criterion, chunk size) by its SHA-256.
``resume=True`` continues an interrupted sweep of the same definition: the
finished parts are kept, the missing ones computed, none twice. The
executor is not part of the definition: a sweep started in-process may be
resumed on a cluster. :func:`~spiralctl.sweep.store.load` reads the parts back in cell order.

Integrity. Each part's SHA-256 and row count are recorded when it is
written: first appended (and flushed to disk) to the manifest's part journal
``manifest.parts.jsonl``, then the part is renamed into place, so a part on
disk always has its entry; a finished sweep folds the journal into
``manifest.json`` (key ``parts``). Both ``resume=True`` and :func:`~spiralctl.sweep.store.load`
verify every part against its entry and against the schema the definition
implies (header, row count, the chunk's cell numbers in order, variant index
and label of each cell, its V, phi0, gamma0 on the grid, a known class,
numbers where numbers belong). A part that fails is reported: ``resume``
recomputes it (or, on a read-only store, refuses with the part named);
:func:`~spiralctl.sweep.store.load` refuses with the part named. A damaged ``manifest.json`` is
refused with its name.

Every chunk is a pure function of the definition and the executors run the
same function, so the result is the same, cell for cell and bit for bit
(parts store floats with 17 significant digits), whichever executor runs it.

Exactness notes. A cell's verdict depends only on the cell (the engine's
trims and integrations are per trajectory), so how cells are cut into chunks
does not change the nominal aircraft's cells. For a variant, the batched
trim starts Newton from the nominal aircraft's initial guess: its numbers
agree with a stand-alone ``classify_cells(variant, ...)`` to the trim
tolerance (differences of order 1e-9 s in t* and 1e-11 rad in the step
were measured), not bit for bit. A cell whose batched trim does not
converge is re-run with its own aircraft (``params=None``), so that it gets
the continuation fallback of :func:`spiralctl.model.trim.trim` exactly as in a
map.

The modules:

- :mod:`.variants`  the definition (variants times a grid) and one chunk classified
- :mod:`.store`     the parts, the journal and the manifest, verified; reading back
- :mod:`.executors` :func:`~spiralctl.sweep.executors.run_sweep` in-process, on a pool, on Dask
- :mod:`.cluster`   the Dask cluster: connect, close, lost-cluster errors
- :mod:`.summary`   what a sweep found: boundaries, sensitivities, fractions recovered
- :mod:`.sweep_run` a sweep from its ranges to its report (``spiralctl sweep``)
"""
