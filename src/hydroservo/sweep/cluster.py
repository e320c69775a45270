"""A sweep's chunks on dask.distributed: a local cluster of worker processes, or a
scheduler at an address; each chunk one task (``docs/sweeps.md``, "Scale-out").
"""

from __future__ import annotations

import functools
import os
import sys
import uuid
from collections.abc import Callable

from ..errors import SettingError

__all__ = ["CONNECT_TIMEOUT", "run_on_dask"]

#: How long to wait for a dask scheduler given by address.
CONNECT_TIMEOUT = "20s"


def run_on_dask(case_fn, chunks: list[list[dict]], workers: int | None, scheduler,
                done: Callable[[int, object], None]) -> None:
    """Run ``case_fn`` over the chunks on a dask cluster, one task a chunk.

    Parameters
    ----------
    case_fn : callable
        ``case_fn(chunk) -> rows or columns``, picklable (top-level or a partial of one).
    chunks : list of list of dict
        The chunks of cases.
    workers : int or None
        With no ``scheduler``: a ``LocalCluster`` of that many single-threaded worker
        processes, started and closed here.
    scheduler : str, distributed.Client or None
        A scheduler address (connected to within :data:`CONNECT_TIMEOUT`, closed after),
        or a connected client (left open).
    done : callable
        ``done(i, result)`` for chunk ``i``, as each finishes (in the order they finish).

    Raises
    ------
    SettingError
        If no scheduler answers at the address.
    Exception
        Whatever a chunk or ``done`` raises (the other chunks are cancelled).
    """
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        # One thread per worker process, and numba's threads too: the processes are the
        # parallelism (no oversubscription of the cores).
        single = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
                  "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0", env=single)
        client = Client(cluster)
        own_client = True
    elif isinstance(scheduler, str):
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except OSError as exc:
            raise SettingError(f"--scheduler {scheduler!r}: cannot connect to a dask "
                               f"scheduler there ({exc})") from None
        own_client = True
    else:
        client, own_client = scheduler, False
    token = uuid.uuid4().hex[:8]
    on_worker = functools.partial(_chunk_on_worker, case_fn)
    try:
        # one graph for all the chunks, each chunk's cases opaque to dask
        futures = client.map(on_worker, [_Cases(chunk) for chunk in chunks],
                             key=[f"hydroservo-sweep-{token}-{i}" for i in range(len(chunks))],
                             pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            # results with the iterator: a future's result() is a round trip of its own
            for future, rows in as_completed(futures, with_results=True):
                done(index[future.key], rows)
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        if own_client:
            client.close()
        if cluster is not None:
            cluster.close()


class _Cases:
    """A chunk's case dicts as one argument that dask does not look inside: a list of
    dicts it walks dict by dict for futures, five calls a case, in the client."""

    def __init__(self, cases: list[dict]):
        self.cases = cases


def _chunk_on_worker(case_fn, chunk: _Cases):
    """``case_fn(chunk)`` on a dask worker, with numba's threads as the worker's
    ``NUMBA_NUM_THREADS`` says.

    numba reads that variable once, when it is imported. A nanny sets a LocalCluster's
    ``env`` in a spawned worker only after the worker has re-imported the driver's main
    module, and a main module that imports numba (a script, the benchmark) has then fixed
    numba's threads at the core count: every worker would run the engine's ``prange`` on
    all the cores, and two workers on two cores would fight over them (docs/sweeps.md,
    "Scale-out, measured"). ``numba.set_num_threads`` holds for the calling thread, the
    worker's task thread, which is why it is set here and not by ``client.run``.
    """
    threads = os.environ.get("NUMBA_NUM_THREADS", "")
    numba = sys.modules.get("numba")  # not imported yet: it will read the variable itself
    if numba is not None and threads.isdigit() and int(threads) >= 1:
        wanted = min(int(threads), numba.config.NUMBA_NUM_THREADS)
        if numba.get_num_threads() != wanted:
            numba.set_num_threads(wanted)
    return case_fn(chunk.cases)
