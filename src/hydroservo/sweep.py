"""Parameter sweeps: grids of cases, run in chunks in-process or on dask.distributed.

More in ``docs/sweeps.md``.
"""

from __future__ import annotations

import functools
import itertools
import math
import numbers
import os
import re
import sys
import uuid
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from .catalog import load_parameters
from .errors import (
    LimitError,
    ResultError,
    SettingError,
    SimulationDivergedError,
    UnstableDesignError,
)
from .experiments import get, run_experiment, scalar_metrics
from .experiments.registry import overridden, resolve_columns
from .files import atomic_path
from .progress import progress_bar
from .units import parse_number

__all__ = ["MAX_CASES", "cap_workers", "chunk_rows", "experiment_chunk", "grid", "parse_grid_arg",
           "parse_grid_args", "run_sweep", "sweep_columns", "sweep_command", "write_table",
           "TABLE_SUFFIXES"]

#: How long to wait for a dask scheduler given by address.
CONNECT_TIMEOUT = "20s"
#: Output formats by file suffix.
TABLE_SUFFIXES = {".parquet": "parquet", ".pq": "parquet", ".csv": "csv"}

_INT_TEXT = re.compile(r"^[+-]?[0-9]+$")
#: The most cases a sweep may have: refused before any work beyond it.
MAX_CASES = 1_000_000


# ----------------------------------------------------------------------------- grids

def _is_int(x) -> bool:
    return isinstance(x, numbers.Integral) and not isinstance(x, bool)


def _axis(key: str, spec) -> list:
    """The values of one grid axis: ``(start, stop, num)`` or a list of values."""
    if isinstance(spec, tuple):
        if len(spec) != 3:
            raise SettingError(f"grid {key!r}: a range is (start, stop, num), got {spec!r}")
        start, stop, num = spec
        if not _is_int(num) or num < 1:
            raise SettingError(f"grid {key!r}: num = {num!r} must be a whole number >= 1")
        if num > MAX_CASES:
            raise LimitError(f"grid {key!r}: {num:,} points; a sweep holds at most "
                             f"{MAX_CASES:,} cases")
        for name, v in (("start", start), ("stop", stop)):
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
                raise SettingError(f"grid {key!r}: {name} = {v!r} must be a finite number")
        values = np.linspace(float(start), float(stop), num)
        if _is_int(start) and _is_int(stop) and np.all(values == np.round(values)):
            return [int(v) for v in np.round(values)]
        return [float(v) for v in values]
    if isinstance(spec, str | bytes) or not isinstance(spec, Sequence | np.ndarray):
        raise SettingError(f"grid {key!r}: expected (start, stop, num) or a list of values, "
                           f"got {spec!r}")
    values = [v.item() if isinstance(v, np.generic) else v for v in spec]
    if not values:
        raise SettingError(f"grid {key!r}: the list of values is empty")
    return values


def grid(spec: Mapping[str, tuple | Sequence]) -> list[dict]:
    """Every combination of the axes, as a list of case dicts.

    Parameters
    ----------
    spec : mapping of str to tuple or sequence
        Per key, a tuple ``(start, stop, num)`` (``num`` evenly spaced values, both ends
        included; integers when ``start`` and ``stop`` are integers and every value is
        whole) or a list of values.

    Returns
    -------
    list of dict
        The Cartesian product, the last key varying fastest.

    Raises
    ------
    SettingError
        On a malformed axis (the message names the key).

    Examples
    --------
    >>> grid({"a": (0.0, 1.0, 3), "b": [1, 2]})
    [{'a': 0.0, 'b': 1}, {'a': 0.0, 'b': 2}, {'a': 0.5, 'b': 1}, {'a': 0.5, 'b': 2}, \
{'a': 1.0, 'b': 1}, {'a': 1.0, 'b': 2}]
    """
    keys = list(spec)
    sizes = [spec[k][2] if isinstance(spec[k], tuple) and len(spec[k]) == 3
             and _is_int(spec[k][2]) else len(spec[k]) if isinstance(spec[k], Sequence) else 1
             for k in keys]
    count = math.prod(max(size, 1) for size in sizes)
    if count > MAX_CASES:
        raise LimitError(f"the grid has {count:,} cases ({' x '.join(map(str, sizes))}); a "
                         f"sweep holds at most {MAX_CASES:,}: fewer points per axis")
    axes = [_axis(k, spec[k]) for k in keys]
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*axes)]


def _number(text: str, what: str, arg: str):
    """A grid's bare number, read by the one value parser (:func:`parse_number`)."""
    text = text.strip()
    if _INT_TEXT.match(text) and abs(int(text[:30])) < 2**53:
        return int(text)
    value = parse_number(text)
    if value is None and text.lower().lstrip("+-") in ("inf", "infinity", "nan"):
        value = math.inf
    if value is None:
        raise SettingError(f"--grid {arg!r}: {what} {text!r} is not a number")
    if not math.isfinite(value):
        raise SettingError(f"--grid {arg!r}: {what} {text!r} must be finite")
    return value


def parse_grid_arg(arg: str) -> tuple[str, tuple | list]:
    """Parse one ``--grid`` argument.

    Parameters
    ----------
    arg : str
        ``key=start:stop:num`` (``num`` values from ``start`` to ``stop``, both included)
        or ``key=v1,v2,...`` (a list; numbers where they parse, else strings, which the
        experiment's settings then parse, e.g. with units).

    Returns
    -------
    key : str
    spec : tuple or list
        ``(start, stop, num)`` or the list of values, for :func:`grid`.

    Raises
    ------
    SettingError
        Naming the argument and what is wrong with it.

    Examples
    --------
    >>> parse_grid_arg("FG=0.001:0.003:3")
    ('FG', (0.001, 0.003, 3))
    >>> parse_grid_arg("adc_bits=10,12")
    ('adc_bits', [10, 12])
    """
    if not isinstance(arg, str) or "=" not in arg:
        raise SettingError(f"--grid {arg!r}: expected key=start:stop:num or key=v1,v2,...")
    key, _, body = arg.partition("=")
    key, body = key.strip(), body.strip()
    if not key or any(c.isspace() for c in key):
        raise SettingError(f"--grid {arg!r}: the key before '=' must be a name without spaces")
    if not body:
        raise SettingError(f"--grid {arg!r}: no values after '='")
    if ":" in body:
        parts = body.split(":")
        if len(parts) != 3:
            raise SettingError(f"--grid {arg!r}: a range is start:stop:num (three fields, "
                               f"got {len(parts)})")
        start = _number(parts[0], "start", arg)
        stop = _number(parts[1], "stop", arg)
        num = _number(parts[2], "num", arg)
        if not _is_int(num) or num < 1:
            raise SettingError(f"--grid {arg!r}: num = {parts[2].strip()!r} must be a whole "
                               "number >= 1")
        return key, (start, stop, num)
    items = [item.strip() for item in body.split(",")]
    if any(not item for item in items):
        raise SettingError(f"--grid {arg!r}: empty value in the list")
    values = []
    for item in items:
        try:
            values.append(_number(item, "value", arg))
        except SettingError:
            values.append(item)
    return key, values


def parse_grid_args(args: Sequence[str]) -> dict[str, tuple | list]:
    """Parse several ``--grid`` arguments into a :func:`grid` spec.

    Raises
    ------
    SettingError
        On a malformed argument or a key given twice.
    """
    spec: dict[str, tuple | list] = {}
    for arg in args:
        key, axis = parse_grid_arg(arg)
        if key in spec:
            raise SettingError(f"--grid {arg!r}: {key!r} is already swept by another --grid")
        spec[key] = axis
    return spec


# ----------------------------------------------------------------------------- running

def cap_workers(workers: int | None) -> tuple[int | None, str | None]:
    """``workers`` capped at the machine's cores, and the message saying so (or None).

    Returns
    -------
    workers : int or None
    message : str or None
    """
    cores = os.cpu_count() or 1
    if workers is None or not _is_int(workers) or workers <= cores:
        return workers, None
    return cores, (f"--workers {workers}: this machine has {cores} cores; using {cores} "
                   "worker processes")


def _chunks(cases: Sequence[dict], size: int) -> list[list[dict]]:
    return [list(cases[i:i + size]) for i in range(0, len(cases), size)]


def run_sweep(case_fn: Callable[[list[dict]], list[dict]], cases: Sequence[dict],
              workers: int | None = None, scheduler=None, chunk_size: int | None = None,
              progress: bool = True, description: str = "sweep"):
    """Run ``case_fn`` over the cases in chunks, and tabulate cases and metrics.

    :func:`sweep_columns` gives the same table as numpy arrays (what the command line
    writes, without importing pandas where every chunk comes as columns).

    Parameters
    ----------
    case_fn : callable
        ``case_fn(chunk: list[dict]) -> list[dict]``: one dict of metrics per case of the
        chunk, in order. For dask it must be picklable (top-level or a partial of one).
    cases : sequence of dict
        The cases (:func:`grid`).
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
    one the same metrics as rows give (:func:`chunk_rows`).

    Raises
    ------
    ValueError
        If ``case_fn`` returns the wrong number of rows for a chunk.
    Exception
        Whatever ``case_fn`` raises (the other chunks are cancelled).
    """
    import pandas as pd

    return pd.DataFrame(sweep_columns(case_fn, cases, workers, scheduler, chunk_size,
                                      progress, description))


def sweep_columns(case_fn: Callable[[list[dict]], list[dict]], cases: Sequence[dict],
                  workers: int | None = None, scheduler=None, chunk_size: int | None = None,
                  progress: bool = True, description: str = "sweep") -> dict[str, np.ndarray]:
    """:func:`run_sweep`'s table as columns: one numpy array a column, in its order.

    Parameters
    ----------
    case_fn, cases, workers, scheduler, chunk_size, progress, description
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
                                 description)
    if _all_columnar(cases, results):
        return _columnar_columns(cases, results)
    table = _rows_table(cases, results)
    # copies: pandas hands out read-only views of its columns (copy on write)
    return {str(k): np.array(table[k].to_numpy(), copy=True) for k in table.columns}


def _run_chunks(case_fn, cases, workers, scheduler, chunk_size, progress, description):
    """The cases as a list, and per chunk what ``case_fn`` returned (rows, or columns)."""
    cases = list(cases)
    n = len(cases)
    if workers is not None and (not _is_int(workers) or workers < 1):
        raise SettingError(f"--workers {workers!r}: must be a whole number >= 1")
    if chunk_size is not None and (not _is_int(chunk_size) or chunk_size < 1):
        raise SettingError(f"chunk_size {chunk_size!r}: must be a whole number >= 1")
    parallel = max(1, workers or 1) if scheduler is None else 8
    size = chunk_size or max(1, math.ceil(n / (8 * parallel)))
    chunks = _chunks(cases, size)
    results: list[list[dict] | None] = [None] * len(chunks)
    with progress_bar("case", enabled=progress) as bar:
        task = bar.add_task(description, total=n)

        def done(i: int, rows) -> None:
            rows = _columns_of(rows) if _is_columnar(rows) else list(rows)
            got = _chunk_length(rows)
            if got != len(chunks[i]):
                raise ValueError(f"case_fn returned {got} rows for chunk {i} of "
                                 f"{len(chunks[i])} cases")
            results[i] = rows
            bar.advance(task, got)

        if scheduler is None and (workers or 1) <= 1:
            for i, chunk in enumerate(chunks):
                done(i, case_fn(chunk))
        else:
            _run_on_dask(case_fn, chunks, workers, scheduler, done)
    return cases, results


def _all_columnar(cases: list[dict], results: list) -> bool:
    """Every chunk came as columns and every case has the same keys: the table is
    assembled column by column (:func:`_columnar_columns`)."""
    keys = list(cases[0]) if cases else []
    return bool(results) and all(isinstance(r, dict) for r in results) and \
        all(list(c) == keys for c in cases)


def _rows_table(cases: list[dict], results: list):
    """The table of chunks given as rows (or a mix of rows and columns), row by row."""
    import pandas as pd

    results = [chunk_rows(r) if isinstance(r, dict) else r for r in results]
    rows = []
    for case, metrics in zip(cases, itertools.chain.from_iterable(results), strict=True):
        row = dict(case)
        for key, value in metrics.items():
            row[f"result_{key}" if key in case else key] = value
        rows.append(row)
    return pd.DataFrame(rows)


def _is_columnar(result) -> bool:
    """A chunk given as columns (a mapping of arrays, or a DataFrame), not rows."""
    return isinstance(result, Mapping) or (hasattr(result, "columns")
                                           and hasattr(result, "to_dict"))


def _columns_of(result) -> dict[str, np.ndarray]:
    if not isinstance(result, Mapping):  # a DataFrame
        return {str(k): result[k].to_numpy() for k in result.columns}
    return {str(k): v if isinstance(v, np.ndarray) else np.asarray(v)
            for k, v in result.items()}


def _chunk_length(result) -> int:
    if not isinstance(result, dict):
        return len(result)
    lengths = {len(v) for v in result.values()}
    if len(lengths) > 1:
        raise ValueError(f"case_fn returned columns of unequal lengths {sorted(lengths)}")
    return lengths.pop() if lengths else 0


def chunk_rows(columns: Mapping[str, np.ndarray]) -> list[dict]:
    """A chunk given as columns, as the rows it stands for.

    Parameters
    ----------
    columns : mapping of str to array
        One array per metric, one entry a case; masked entries (``numpy.ma``) are metrics
        the case does not have.

    Returns
    -------
    list of dict
        Per case its metrics, as Python numbers, bools and strings, in the columns' order.
    """
    columns = _columns_of(columns)
    n = _chunk_length(columns)
    rows: list[dict] = [{} for _ in range(n)]
    for key, column in columns.items():
        mask = np.ma.getmaskarray(column) if np.ma.isMaskedArray(column) else None
        values = np.ma.getdata(column).tolist()
        for i, row in enumerate(rows):
            if mask is None or not mask[i]:
                row[key] = values[i]
    return rows


def _column(parts: list[np.ndarray | None], sizes: list[int]):
    """One metric's column over the chunks (None: a chunk without it), typed as a table of
    the rows would type it: numbers stay numbers (ints with gaps become floats with NaN),
    anything else goes through pandas's own inference of Python objects."""
    present = [p for p in parts if p is not None]
    kinds = {p.dtype.kind for p in present}
    masked = len(present) < len(parts) or any(
        np.ma.isMaskedArray(p) and np.ma.getmaskarray(p).any() for p in present)
    if kinds and kinds <= set("iuf"):
        if not masked:
            return np.concatenate([np.ma.getdata(p) for p in present])
        out = []
        for p, size in zip(parts, sizes, strict=True):
            if p is None:
                out.append(np.full(size, np.nan))
            else:
                data = np.ma.getdata(p).astype(float)
                out.append(np.where(np.ma.getmaskarray(p), np.nan, data))
        return np.concatenate(out)
    if kinds == {"b"} and not masked:
        return np.concatenate([np.ma.getdata(p) for p in present])
    values: list = []
    for p, size in zip(parts, sizes, strict=True):
        if p is None:
            values += [math.nan] * size
            continue
        data = np.ma.getdata(p).tolist()
        if np.ma.isMaskedArray(p):
            mask = np.ma.getmaskarray(p)
            data = [math.nan if m else v for v, m in zip(data, mask.tolist(), strict=True)]
        values += data
    return _inferred(values)


def _inferred(values: list) -> np.ndarray:
    """Python values as the column pandas makes of them. Without pandas: all bools bool,
    all ints of int64's range int64, all floats and such ints float64. Else pandas's own
    inference (``pandas.Series(values).to_numpy()``: strings, gaps, mixtures, ints beyond
    int64)."""
    if not values:
        return np.array([], dtype=object)
    if all(type(v) is bool for v in values):
        return np.array(values, dtype=bool)
    if all(type(v) is float or type(v) is int and -2**63 <= v < 2**63 for v in values):
        ints = all(type(v) is int for v in values)
        return np.array(values, dtype=np.int64 if ints else float)
    import pandas as pd

    return pd.Series(values).to_numpy()


def _columnar_columns(cases: list[dict], results: list[dict]) -> dict[str, np.ndarray]:
    """The columns of :func:`run_sweep`'s table from columnar chunks (every case with the
    same keys): the cases' keys, then the metrics."""
    sizes = [_chunk_length(r) for r in results]
    # the columns in the order rows would bring them: by the first case that has each
    # (chunk, row), then by the chunk's own order
    first: dict[str, tuple[int, int, int]] = {}
    for c, r in enumerate(results):
        for pos, (k, v) in enumerate(r.items()):
            if k in first:
                continue
            held = ~np.ma.getmaskarray(v) if np.ma.isMaskedArray(v) else None
            if held is None or held.any():
                first[k] = (c, 0 if held is None else int(np.argmax(held)), pos)
    names = sorted(first, key=first.__getitem__)
    keys = list(cases[0]) if cases else []
    columns = {k: _inferred([c[k] for c in cases]) for k in keys}
    columns.update({f"result_{k}" if k in keys else k:
                    _column([r.get(k) for r in results], sizes) for k in names})
    return columns


def _run_on_dask(case_fn, chunks, workers, scheduler, done) -> None:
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


def write_table(table, path: str | os.PathLike) -> Path:
    """Write a sweep's table as Parquet or CSV, by the file's suffix.

    Parameters
    ----------
    table : pandas.DataFrame or mapping of str to np.ndarray
        The table, or its columns (:func:`sweep_columns`; a ``numpy.ma`` array's masked
        entries are missing values).
    path : str or PathLike
        The file: ``.parquet``, ``.pq`` or ``.csv``.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    SettingError
        For a suffix other than ``.parquet``, ``.pq`` or ``.csv``.

    Notes
    -----
    A DataFrame is written by pandas (``to_parquet``, ``to_csv``). Columns are written to
    Parquet by pyarrow, without pandas where they are numbers and bools, the way
    ``to_parquet`` writes them (a float's NaN is a missing value); their file holds no
    pandas metadata and reads back with a default index, as ``to_parquet(index=False)``
    does. Columns go to CSV through a DataFrame.
    """
    path = Path(path)
    kind = _table_kind(path)
    with atomic_path(path) as tmp:  # a failed write leaves no partial table
        if not isinstance(table, Mapping):
            if kind == "parquet":
                table.to_parquet(tmp, index=False)
            else:
                table.to_csv(tmp, index=False)
        elif kind == "parquet":
            import pyarrow as pa
            import pyarrow.parquet as pq

            pq.write_table(pa.Table.from_arrays([_arrow_array(v) for v in table.values()],
                                                names=[str(k) for k in table]), tmp)
        else:
            import pandas as pd

            pd.DataFrame({k: _gaps_as_nan(v) for k, v in table.items()}).to_csv(
                tmp, index=False)
    return path


def _gaps_as_nan(values: np.ndarray) -> np.ndarray:
    """A column with its masked entries NaN, typed as :func:`_column` types a column with
    gaps (ints as floats, bools as objects)."""
    if not np.ma.isMaskedArray(values):
        return values
    kind = values.dtype.kind
    widened = values.astype(float) if kind in "iu" else \
        values.astype(object) if kind == "b" else values
    return np.ma.filled(widened, np.nan)


def _arrow_array(values: np.ndarray):
    """A column as the arrow array pandas's ``to_parquet`` makes of it: a float's NaN, and
    a masked entry, is a missing value. Columns of bools and of native fixed-width ints and
    floats are built from their buffers: ``pyarrow.array`` imports pandas to look at
    whatever it is given (0.3 s of a command line sweep); others (strings, gaps in
    objects) go through it."""
    import pyarrow as pa

    missing = np.ma.getmaskarray(values) if np.ma.isMaskedArray(values) else None
    data = np.ascontiguousarray(np.ma.getdata(values))
    if data.ndim == 1 and data.dtype.isnative and data.dtype.kind in "biuf":
        if data.dtype.kind == "f":
            nan = np.isnan(data)
            missing = nan if missing is None else missing | nan
        valid = None if missing is None or not missing.any() else \
            pa.py_buffer(np.packbits(~missing, bitorder="little"))
        if data.dtype.kind == "b":
            return pa.Array.from_buffers(pa.bool_(), len(data), [
                valid, pa.py_buffer(np.packbits(data, bitorder="little"))])
        return pa.Array.from_buffers(pa.from_numpy_dtype(data.dtype), len(data),
                                     [valid, pa.py_buffer(data)])
    # NaN in a column of objects is missing (from_pandas), and so is a masked entry
    return pa.array(data, from_pandas=True, mask=missing)


def _table_kind(path: Path) -> str:
    kind = TABLE_SUFFIXES.get(path.suffix.lower())
    if kind is None:
        raise SettingError(f"--out {str(path)!r}: the file must end in "
                           f"{', '.join(TABLE_SUFFIXES)} (Parquet or CSV)")
    return kind


# ----------------------------------------------------------------------------- case functions

def experiment_chunk(name: str, params, base: Mapping[str, object] | None,
                     chunk: list[dict]) -> list[dict]:
    """The generic case function: run a registered experiment once per case.

    Parameters
    ----------
    name : str
        The experiment.
    params : str, PathLike, ParameterSet or None
        Its parameter set (None: the experiment's default).
    base : mapping, optional
        Overrides common to every case (``--set``); a case's own keys come on top.
    chunk : list of dict
        The cases.

    Returns
    -------
    list of dict
        Each case's scalar metrics (``ExperimentResult.metrics``; lists and complex
        values are left out). A case whose loop is unstable or diverges gets an ``error``
        column with the reason instead of failing the sweep.
    """
    rows = []
    for case in chunk:
        try:
            result = run_experiment(name, params, overrides={**(base or {}), **case})
        except (SimulationDivergedError, UnstableDesignError, ResultError) as exc:
            rows.append({"error": str(exc)})
            continue
        rows.append(scalar_metrics(result.metrics))
    return rows


def _batch_hook_chunk(name: str, params, base, chunk: list[dict]):
    hook = get(name).batch
    got = hook(params, [{**(base or {}), **case} for case in chunk])
    return got if _is_columnar(got) else list(got)


# ----------------------------------------------------------------------------- the command

def sweep_command(experiment: str, grid_args: Sequence[str], workers: int | None = None,
                  scheduler: str | None = None, out: str | os.PathLike | None = None,
                  params=None, overrides: Mapping[str, object] | None = None,
                  chunk_size: int | None = None, progress: bool = True,
                  as_columns: bool = False):
    """``hydroservo sweep EXPERIMENT --grid key=start:stop:num ...``: run and write a sweep.

    Parameters
    ----------
    experiment : str
        A registered experiment. If it declares a batch hook (an attribute ``batch``:
        ``batch(params, cases) -> list[dict]`` or columns (see :func:`run_sweep`), the
        cases with ``overrides`` merged in),
        whole chunks go to it; otherwise each case runs through
        :func:`hydroservo.experiments.run_experiment` (:func:`experiment_chunk`).
    grid_args : sequence of str
        The ``--grid`` arguments (:func:`parse_grid_arg`).
    workers : int, optional
        Local worker processes (a LocalCluster when > 1).
    scheduler : str, optional
        A dask scheduler address: run on that cluster.
    out : path, optional
        ``.parquet``/``.pq`` or ``.csv`` file for the table.
    params : str, PathLike or ParameterSet, optional
        The parameter set (default the experiment's).
    overrides : mapping, optional
        ``--set`` values common to every case.
    chunk_size : int, optional
        Cases per chunk.
    progress : bool
        Show the progress bar.
    as_columns : bool
        Return the table as columns (:func:`sweep_columns`), as the command line does:
        no pandas import where the experiment's chunks come as columns.

    Returns
    -------
    pandas.DataFrame or dict of str to np.ndarray
        The table (also written to ``out``), or its columns.

    Raises
    ------
    SettingError
        On a bad ``--grid``, ``--out``, ``--workers`` or a key that is neither a setting
        nor a parameter of the experiment (checked before anything runs).
    ParameterError
        On a bad parameter value in any case.

    Notes
    -----
    Every case is checked before anything runs: its settings against their rules, each
    distinct combination of parameter overrides by building the set, and by the
    experiment's ``validate_batch`` where it has one (``rig-collision``'s sets every case
    up: FEEL's rate limits, the rate hold).
    """
    exp = get(experiment)
    workers, capped = cap_workers(workers)
    if capped:
        warnings.warn(capped, UserWarning, stacklevel=2)
    if out is not None:
        _table_kind(Path(out))
    if not grid_args:
        raise SettingError("--grid: give at least one key=start:stop:num (or key=v1,v2,...)")
    spec = parse_grid_args(grid_args)
    base = dict(overrides or {})
    both = sorted(set(base) & set(spec))
    if both:
        raise SettingError(f"--set and --grid both give {', '.join(both)}: sweep or fix a "
                           "key, not both")
    cases = grid(spec)
    pset = load_parameters(exp.default_params if params is None else params)
    merged = [{**base, **case} for case in cases]
    # every setting parsed once per distinct value, every distinct combination of
    # parameter overrides built once (in the order they first appear)
    for param_overrides in resolve_columns(exp, merged).parameter_overrides:
        if param_overrides:  # built once: the chunks' set-up finds it built
            overridden(pset, param_overrides, source="--grid/--set")
    hook = getattr(exp, "batch", None)
    validate = get(experiment).validate_batch
    if validate is not None:
        validate(params, merged)
    fn = _batch_hook_chunk if callable(hook) else experiment_chunk
    case_fn = functools.partial(fn, experiment, params, base)
    table = (sweep_columns if as_columns else run_sweep)(
        case_fn, cases, workers=workers, scheduler=scheduler, chunk_size=chunk_size,
        progress=progress, description=experiment)
    if out is not None:
        write_table(table, out)
    return table
