"""A sweep's table written to a file, Parquet or CSV by its suffix, atomically, with the
record of what made it (its provenance); and read back.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..errors import SettingError
from ..files import atomic_path

__all__ = ["PROVENANCE_KEY", "TABLE_SUFFIXES", "provenance_sidecar", "read_provenance",
           "read_table_columns", "table_format", "write_table"]

#: Output formats by file suffix.
TABLE_SUFFIXES = {".parquet": "parquet", ".pq": "parquet", ".csv": "csv"}
#: The key of the provenance in a Parquet table's schema metadata.
PROVENANCE_KEY = "hydroservo.sweep"


def provenance_sidecar(path: str | os.PathLike) -> Path:
    """Where a CSV table's provenance lives (CSV has no place for it): ``map.csv.sweep.json``."""
    path = Path(path)
    return path.with_name(path.name + ".sweep.json")


def read_provenance(path: str | os.PathLike) -> dict | None:
    """The provenance a table was written with (None: none, or unreadable).

    Parameters
    ----------
    path : str or PathLike
        A table :func:`write_table` wrote (Parquet: its schema metadata; CSV: its
        :func:`provenance_sidecar`).

    Returns
    -------
    dict or None
    """
    path = Path(path)
    try:
        if table_format(path) == "parquet":
            import pyarrow.parquet as pq

            meta = pq.read_schema(path).metadata or {}
            text = meta.get(PROVENANCE_KEY.encode())
            return None if text is None else json.loads(text)
        return json.loads(provenance_sidecar(path).read_text(encoding="utf-8"))
    except Exception:  # noqa: BLE001 - no readable provenance is None, whatever the cause
        return None


def read_table_columns(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """A table :func:`write_table` wrote, as columns (a missing value is NaN, or None in a
    column of objects).

    Parameters
    ----------
    path : str or PathLike

    Returns
    -------
    dict of str to np.ndarray
    """
    path = Path(path)
    if table_format(path) == "parquet":
        import pyarrow.parquet as pq

        table = pq.read_table(path)
        return {name: table.column(name).to_numpy(zero_copy_only=False)
                for name in table.column_names}
    import pandas as pd

    frame = pd.read_csv(path)
    return {str(k): frame[k].to_numpy() for k in frame.columns}


def write_table(table, path: str | os.PathLike, provenance: Mapping | None = None) -> Path:
    """Write a sweep's table as Parquet or CSV, by the file's suffix.

    Parameters
    ----------
    table : pandas.DataFrame or mapping of str to np.ndarray
        The table, or its columns (:func:`hydroservo.sweep.sweep_columns`; a ``numpy.ma``
        array's masked entries are missing values).
    path : str or PathLike
        The file: ``.parquet``, ``.pq`` or ``.csv``.
    provenance : mapping, optional
        What made the table (the command, grid, version, parameter digest): JSON in the
        Parquet schema's metadata under :data:`PROVENANCE_KEY`, or beside a CSV file in its
        :func:`provenance_sidecar` (written after the table, atomically too).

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
    kind = table_format(path)
    stamp = None if provenance is None else json.dumps(dict(provenance), sort_keys=True)
    with atomic_path(path) as tmp:  # a failed write leaves no partial table
        if not isinstance(table, Mapping):
            if kind == "parquet" and stamp is not None:
                import pyarrow as pa
                import pyarrow.parquet as pq

                arrow = pa.Table.from_pandas(table, preserve_index=False)
                meta = {**(arrow.schema.metadata or {}), PROVENANCE_KEY.encode(): stamp.encode()}
                pq.write_table(arrow.replace_schema_metadata(meta), tmp)
            elif kind == "parquet":
                table.to_parquet(tmp, index=False)
            else:
                table.to_csv(tmp, index=False)
        elif kind == "parquet":
            import pyarrow as pa
            import pyarrow.parquet as pq

            meta = None if stamp is None else {PROVENANCE_KEY: stamp}
            pq.write_table(pa.Table.from_arrays([_arrow_array(v) for v in table.values()],
                                                names=[str(k) for k in table],
                                                metadata=meta), tmp)
        else:
            import pandas as pd

            pd.DataFrame({k: _gaps_as_nan(v) for k, v in table.items()}).to_csv(
                tmp, index=False)
    if kind == "csv" and stamp is not None:
        with atomic_path(provenance_sidecar(path)) as tmp:
            tmp.write_text(stamp, encoding="utf-8")
    return path


def _gaps_as_nan(values: np.ndarray) -> np.ndarray:
    """A column with its masked entries NaN, typed as :mod:`.columns` types a column with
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


def table_format(path: Path) -> str:
    """The format of a sweep's table file, by its suffix.

    Parameters
    ----------
    path : Path

    Returns
    -------
    {"parquet", "csv"}

    Raises
    ------
    SettingError
        For a suffix other than those of :data:`TABLE_SUFFIXES`, naming ``--out``.
    """
    kind = TABLE_SUFFIXES.get(path.suffix.lower())
    if kind is None:
        raise SettingError(f"--out {str(path)!r}: the file must end in "
                           f"{', '.join(TABLE_SUFFIXES)} (Parquet or CSV)")
    return kind
