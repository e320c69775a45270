"""A sweep's cases run in chunks, in this process or on dask (:mod:`.cluster`), with the
one progress bar; the table assembled from the chunks (:mod:`.columns`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence

import numpy as np

from ..errors import SettingError
from ..progress import progress_bar
from .cluster import run_on_dask
from .columns import as_chunk, assemble_columns, chunk_length
from .grids import is_whole_number

__all__ = ["cap_workers", "default_chunk_size", "run_sweep", "sweep_columns"]


def cap_workers(workers: int | None) -> tuple[int | None, str | None]:
    """``workers`` capped at the machine's cores, and the message saying so (or None).

    Returns
    -------
    workers : int or None
    message : str or None
    """
    cores = os.cpu_count() or 1
    if workers is None or not is_whole_number(workers) or workers <= cores:
        return workers, None
    return cores, (f"--workers {workers}: this machine has {cores} cores; using {cores} "
                   "worker processes")


def default_chunk_size(n_cases: int, workers: int | None, scheduler=None) -> int:
    """Cases per chunk when none is given: about eight chunks per worker (eight workers'
    worth on a cluster at an address).

    Parameters
    ----------
    n_cases : int
    workers : int or None
    scheduler : str, distributed.Client or None

    Returns
    -------
    int
    """
    parallel = max(1, workers or 1) if scheduler is None else 8
    return max(1, math.ceil(n_cases / (8 * parallel)))


def _chunks(cases: Sequence[dict], size: int) -> list[list[dict]]:
    return [list(cases[i:i + size]) for i in range(0, len(cases), size)]


def run_sweep(case_fn: Callable[[list[dict]], list[dict]], cases: Sequence[dict],
              workers: int | None = None, scheduler=None, chunk_size: int | None = None,
              progress: bool = True, description: str = "sweep", store=None):
    """Run ``case_fn`` over the cases in chunks, and tabulate cases and metrics.

    :func:`sweep_columns` gives the same table as numpy arrays (what the command line
    writes, without importing pandas where every chunk comes as columns).

    Parameters
    ----------
    case_fn : callable
        ``case_fn(chunk: list[dict]) -> list[dict]``: one dict of metrics per case of the
        chunk, in order. For dask it must be picklable (top-level or a partial of one).
    cases : sequence of dict
        The cases (:func:`hydroservo.sweep.grid`).
    workers : int, optional
        More than 1: a ``dask.distributed.LocalCluster`` of that many single-threaded
        worker processes (started and closed here). Default: in this process.
    scheduler : str or distributed.Client, optional
        A dask scheduler address (``"tcp://host:8786"``) or a connected client: the chunks
        run on that cluster (``workers`` is then ignored).
    chunk_size : int, optional
        Cases per chunk; default about eight chunks per worker.
    progress : bool
        Show a progress bar (chunks done, cases per second, ETA) on stderr.
    description : str
        The progress bar's label.
    store : ChunkStore, optional
        Where each finished chunk is written (:class:`hydroservo.sweep.chunk_store.
        ChunkStore`, started or resumed): chunks it holds already are read back, not run.

    Returns
    -------
    pandas.DataFrame
        One row per case, in the order of ``cases``: the case's keys, then the metrics (a
        metric named like a case key is prefixed ``result_``).

    Notes
    -----
    ``case_fn`` may return a chunk as columns instead of rows: a mapping of metric name to
    an array of one entry a case (a ``numpy.ma.MaskedArray`` where some cases lack the
    metric), or a DataFrame. The table is then assembled column by column, and is the
    one the same metrics as rows give (:func:`hydroservo.sweep.chunk_rows`).

    Raises
    ------
    ValueError
        If ``case_fn`` returns the wrong number of rows for a chunk.
    Exception
        Whatever ``case_fn`` raises (the other chunks are cancelled).
    """
    import pandas as pd

    return pd.DataFrame(sweep_columns(case_fn, cases, workers, scheduler, chunk_size,
                                      progress, description, store))


def sweep_columns(case_fn: Callable[[list[dict]], list[dict]], cases: Sequence[dict],
                  workers: int | None = None, scheduler=None, chunk_size: int | None = None,
                  progress: bool = True, description: str = "sweep", store=None
                  ) -> dict[str, np.ndarray]:
    """:func:`run_sweep`'s table as columns: one numpy array a column, in its order.

    Parameters
    ----------
    case_fn, cases, workers, scheduler, chunk_size, progress, description, store
        As for :func:`run_sweep`.

    Returns
    -------
    dict of str to np.ndarray
        The columns of :func:`run_sweep`'s table (``pandas.DataFrame(columns)`` is that
        table): numbers and bools as typed arrays, anything else as ``object`` arrays
        with NaN where a case lacks the value. pandas is imported only for a column of
        other values than numbers and bools, or for chunks given as rows.

    Raises
    ------
    ValueError, Exception
        As :func:`run_sweep`: a chunk of the wrong length, or what ``case_fn`` raises.
    """
    cases, results = _run_chunks(case_fn, cases, workers, scheduler, chunk_size, progress,
                                 description, store)
    return assemble_columns(cases, results)


def _run_chunks(case_fn, cases, workers, scheduler, chunk_size, progress, description,
                store=None):
    """The cases as a list, and per chunk what ``case_fn`` returned (rows, or columns): the
    chunks ``store`` holds read back, the others run (and stored as each finishes)."""
    cases = list(cases)
    n = len(cases)
    if workers is not None and (not is_whole_number(workers) or workers < 1):
        raise SettingError(f"--workers {workers!r}: must be a whole number >= 1")
    if chunk_size is not None and (not is_whole_number(chunk_size) or chunk_size < 1):
        raise SettingError(f"chunk_size {chunk_size!r}: must be a whole number >= 1")
    size = chunk_size or default_chunk_size(n, workers, scheduler)
    chunks = _chunks(cases, size)
    results: list[list[dict] | None] = [None] * len(chunks)

    def check(i: int, rows) -> None:
        got = chunk_length(rows)
        if got != len(chunks[i]):
            raise ValueError(f"case_fn returned {got} rows for chunk {i} of "
                             f"{len(chunks[i])} cases")

    if store is not None:
        for i in store.done():
            if i < len(chunks):
                results[i] = store.load(i)
                check(i, results[i])
    todo = [i for i, r in enumerate(results) if r is None]
    with progress_bar("case", enabled=progress) as bar:
        task = bar.add_task(description, total=n,
                            completed=n - sum(len(chunks[i]) for i in todo))

        def done(i: int, rows) -> None:
            rows = as_chunk(rows)
            check(i, rows)
            if store is not None:
                store.save(i, rows)  # before it counts as done: what is shown is on disk
            results[i] = rows
            bar.advance(task, len(chunks[i]))

        if scheduler is None and (workers or 1) <= 1:
            for i in todo:
                done(i, case_fn(chunks[i]))
        elif todo:
            run_on_dask(case_fn, [chunks[i] for i in todo], workers, scheduler,
                        lambda k, rows: done(todo[k], rows))
    return cases, results
