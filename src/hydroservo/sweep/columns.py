"""A sweep's table assembled from its chunks, each given as rows (dicts of metrics) or as
columns (arrays of one entry a case): the table the rows would give, typed as pandas types
it, without pandas where every chunk comes as columns of numbers and bools.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping

import numpy as np

__all__ = ["as_chunk", "assemble_columns", "chunk_length", "chunk_rows", "is_columnar"]


def as_chunk(result) -> list[dict] | dict[str, np.ndarray]:
    """A chunk as a case function returned it, as rows (a list of dicts) or as columns
    (a dict of numpy arrays, from a mapping of arrays or a DataFrame).

    Parameters
    ----------
    result : iterable of dict, mapping of str to array_like, or pandas.DataFrame

    Returns
    -------
    list of dict or dict of str to np.ndarray
    """
    return _columns_of(result) if is_columnar(result) else list(result)


def assemble_columns(cases: list[dict], results: list) -> dict[str, np.ndarray]:
    """A sweep's table as columns, from its cases and each chunk's result.

    Parameters
    ----------
    cases : list of dict
        The cases, in order.
    results : list
        Per chunk, in order, its rows or columns (:func:`as_chunk`).

    Returns
    -------
    dict of str to np.ndarray
        The cases' keys, then the metrics (a metric named like a case key is prefixed
        ``result_``): numbers and bools as typed arrays, anything else as ``object``
        arrays with NaN where a case lacks the value. Column by column where every chunk
        came as columns and every case has the same keys (pandas only for a column of
        other values than numbers and bools), else through a table of the rows.
    """
    if _all_columnar(cases, results):
        return _columnar_columns(cases, results)
    table = _rows_table(cases, results)
    # copies: pandas hands out read-only views of its columns (copy on write)
    return {str(k): np.array(table[k].to_numpy(), copy=True) for k in table.columns}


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


def is_columnar(result) -> bool:
    """Whether a chunk came as columns (a mapping of arrays, or a DataFrame), not rows.

    Parameters
    ----------
    result : object
        What a case function returned for a chunk.

    Returns
    -------
    bool
    """
    return isinstance(result, Mapping) or (hasattr(result, "columns")
                                           and hasattr(result, "to_dict"))


def _columns_of(result) -> dict[str, np.ndarray]:
    if not isinstance(result, Mapping):  # a DataFrame
        return {str(k): result[k].to_numpy() for k in result.columns}
    return {str(k): v if isinstance(v, np.ndarray) else np.asarray(v)
            for k, v in result.items()}


def chunk_length(result) -> int:
    """The number of cases a chunk holds: its rows, or the common length of its columns.

    Parameters
    ----------
    result : list of dict or dict of np.ndarray
        A chunk as :func:`as_chunk` gives it.

    Returns
    -------
    int

    Raises
    ------
    ValueError
        If its columns have unequal lengths.
    """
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
    n = chunk_length(columns)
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
    """The columns of :func:`hydroservo.sweep.run_sweep`'s table from columnar chunks
    (every case with the same keys): the cases' keys, then the metrics."""
    sizes = [chunk_length(r) for r in results]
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
