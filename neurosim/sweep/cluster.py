"""Where tasks run: a local Dask cluster, or a running one named by its scheduler's address.

The local cluster is a ``dask.distributed.LocalCluster`` of worker processes (one thread each:
a run is single-threaded Python), as many as cores unless told, listening on 127.0.0.1 only (its
HTTP server, and the dashboard when bokeh is installed, on a free loopback port). A task whose
worker dies is given to another worker by the scheduler (up to its
``distributed.scheduler.allowed-failures``, 3 by default); its result reaches the client once.
"""
from __future__ import annotations

import logging
import os
import signal
import threading
from contextlib import contextmanager
from typing import Callable, Iterable

from tqdm import tqdm

from neurosim.errors import Loc, NetworkError


#: What the local workers' nannies set in a worker's environment before starting it, beside Dask's
#: defaults. Dask sets ``MALLOC_TRIM_THRESHOLD_=65536`` to give memory back to the system sooner;
#: setting it also fixes glibc's mmap threshold at 128 KiB, so every array of more than 128 KiB
#: (a basin's batch: hundreds a tick) is mapped, faulted in page by page and unmapped again: 200 ticks
#: of the 400-start basin took 1.56 s of system CPU and 350,735 page faults with it, 0.04 s and
#: 14,517 without (docs/performance.md). Unset (None): glibc's own adaptive thresholds. The
#: one-BLAS-thread settings are Dask's too (and neurosim/__init__.py's).
WORKER_ENV = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}


@contextmanager
def client_for(scheduler: str | None = None, workers: int | None = None):
    """A ``dask.distributed.Client``: on ``scheduler`` (``tcp://host:port``), else on a local cluster."""
    import dask
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:      # ValueError: not an address
            raise NetworkError(f"cannot reach the Dask scheduler at {scheduler}: {exc}", Loc("--scheduler")) from None
        with client:
            yield client
        return
    n = workers or os.cpu_count() or 1
    with _quiet_children(), dask.config.set(WORKER_ENV):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)
    with cluster, Client(cluster) as client:
        yield client


@contextmanager
def _quiet_children():
    """Processes started inside ignore Ctrl-C (SIGINT), which a terminal sends to all of them: the
    client alone stops, and closes its local workers."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def describe(client) -> str:
    """``"2 workers at tcp://127.0.0.1:8786"``."""
    info = client.scheduler_info()
    return f"{len(info.get('workers', {}))} workers at {info.get('address', '?')}"


def run_all(client, fn: Callable, tasks: Iterable, on_result: Callable, desc: str = "tasks",
            quiet: bool = False, **kwargs) -> None:
    """Submit ``fn(task, **kwargs)`` for each task (keyed by ``task.key``) and hand each result, once,
    in the order they finish, to ``on_result(task, result)``; a task whose workers all died gets
    ``{"ok": False, "error": ...}``. A progress bar counts the tasks."""
    from dask.distributed import as_completed

    tasks = list(tasks)
    futures = {client.submit(fn, t, key=t.key, **kwargs): t for t in tasks}
    with tqdm(total=len(tasks), disable=quiet, unit="task", desc=desc, dynamic_ncols=True) as bar:
        for fut in as_completed(list(futures)):
            task = futures.pop(fut)
            try:
                result = fut.result()
            except Exception as exc:  # noqa: BLE001 - KilledWorker, a lost connection: reported, others kept
                result = {"ok": False, "lost": True, "error": f"{type(exc).__name__}: {exc}"}
            fut.release()
            on_result(task, result)
            bar.update(1)
