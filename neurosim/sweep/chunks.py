"""A large basin grid (``neurosim basin --chunk N``) evaluated as tasks of N starts each.

Each chunk runs its starts from the learned network's files (the workers must see the run
directory, as they see network files in a sweep) and returns their settled windows; the client
puts them back in the grid's order and classifies them all at once, as for the whole grid. A
start's trajectory does not depend on the other starts of its batch (the 2-D world draws a start's
noise from a stream of its own), so the attractors are those of the unsplit computation.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
from tqdm import tqdm


def chunked(net: str, sets: list[str], weights: str, chunk: int, scheduler: str | None = None,
            workers: int | None = None, quiet: bool = False):
    """A ``run_starts(poses, steps, window)`` for :func:`neurosim.analysis.basin.basin_analysis`
    that sends ``chunk`` starts at a time to Dask workers (each chunk extends its own unsettled starts)."""
    from neurosim.analysis.basin import chunk_windows

    net, weights = str(Path(net).resolve()), str(Path(weights).resolve())

    def run_starts(poses: np.ndarray, steps: int, window: int, extend: int = 0, tol: float = np.inf) -> np.ndarray:
        from dask.distributed import as_completed

        from neurosim.sweep.cluster import client_for

        tag = hashlib.sha1(repr((net, sets, weights, steps, window, extend, tol, poses.tobytes())).encode()).hexdigest()[:12]
        parts = [poses[i:i + chunk] for i in range(0, len(poses), chunk)]
        out: list = [None] * len(parts)
        with client_for(scheduler, workers) as client:
            futures = {client.submit(chunk_windows, net, list(sets), weights, p, steps, window, extend, tol,
                                     key=f"neurosim-basin-{tag}-{i}"): i for i, p in enumerate(parts)}
            with tqdm(total=len(parts), disable=quiet, unit="chunk", desc="basin") as bar:
                for fut in as_completed(list(futures)):
                    out[futures[fut]] = fut.result()
                    fut.release()
                    bar.update(1)
        return np.concatenate(out)

    return run_starts
