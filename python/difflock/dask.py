"""difflock sweeps and the whole study on a Dask cluster (Debian's python3-distributed).

    from distributed import Client
    import difflock.dask
    client = Client("tcp://scheduler:8786")           # or a LocalCluster
    rows = difflock.dask.sweep(client, "gravel", "smc")
    difflock.dask.study(client, "study")              # the directory `difflock study` writes

The client plans the runs exactly as `difflock sweep` / `difflock study` do (the C++ plan,
including the sweep's up-front check of the grid), sends chunks of runs to the workers, each
worker runs its chunk in the C++ core, and the client assembles runs.csv (or the study
directory) from the results in plan order. The rows therefore equal difflock.sweep's, in the
same order, bit for bit; trace files travel back with their run, so the workers need no
shared file system. Every worker needs this difflock package importable by its Python.

A chunk is one Dask task. A task on a worker that dies is run again elsewhere (the
scheduler's usual rescheduling; a run is deterministic, so the result is the same).
"""

from __future__ import annotations

import math
import os

from . import _native, _rows, _run_study, _sets

__all__ = ["sweep", "study", "run_chunk", "default_chunk"]


def run_chunk(specs):
    """Runs a chunk of planned runs on this worker: [(metrics_json, files), ...].

    One C++ thread per task: a worker's own threads (its --nthreads) run tasks side by side
    with the GIL released, so a chunk does not start a pool of its own on top of them.
    """
    return _native().run_specs(specs, 1, True)


def _worker_threads(client):
    workers = client.scheduler_info().get("workers", {})
    if not workers:
        raise RuntimeError(
            "difflock.dask: the Dask client has no workers (scheduler "
            f"{getattr(client, 'scheduler', None) and client.scheduler.address}); start some "
            "with `dask worker <scheduler address>` or use a cluster with n_workers >= 1"
        )
    return sum(int(w.get("nthreads", 1)) for w in workers.values())


def default_chunk(n_runs, threads):
    """Runs per task: about four tasks per worker thread, so that the last tasks are short
    enough to balance the load while a task's fixed cost (a few ms of scheduling and
    serialization) stays below 1 % of a chunk of runs that take ~0.1 s each."""
    return max(1, math.ceil(n_runs / (4 * max(1, threads))))


def _run(client, specs, chunk):
    threads = _worker_threads(client)
    if chunk is None:
        chunk = default_chunk(len(specs), threads)
    if int(chunk) < 1:
        raise ValueError(f"difflock.dask: chunk must be >= 1, got {chunk!r}")
    chunk = int(chunk)
    pieces = [specs[i : i + chunk] for i in range(0, len(specs), chunk)]
    # pure=False: a chunk is submitted anew on every call (no result reused from a previous
    # sweep whose workers may have gone); the results come back in plan order.
    futures = client.map(run_chunk, pieces, pure=False)
    results = []
    for part in client.gather(futures):
        results.extend(part)
    return results, threads


def sweep(client, scenario, controller, grid="thesis", chunk=None, overrides=None):
    """difflock.sweep on the workers of `client` (a distributed.Client): the rows of
    runs.csv as dicts, identical to difflock.sweep's. chunk: runs per task (None:
    default_chunk)."""
    core = _native()
    specs = core.plan_sweep(os.fspath(scenario), controller, os.fspath(grid), _sets(overrides))
    _worker_threads(client)  # no workers: say so before anything is sent
    results, _ = _run(client, specs, chunk)
    return _rows(core.runs_csv(specs, [m for m, _ in results]))


def study(client, out_dir, force=False, chunk=None):
    """The whole `difflock study --no-report` on the workers of `client`; writes out_dir
    (staged and renamed into place when complete, as the CLI does) and returns its path.
    Its two stages (the study with the robustness campaign, then the authority map of the
    campaign's best variant) each go to the cluster in turn. study.json records the
    cluster's worker threads as "jobs"."""
    core = _native()
    threads = _worker_threads(client)
    return _run_study(core, out_dir, force, threads, lambda specs: _run(client, specs, chunk)[0])
