"""Files out: atomic writes, JSON of numpy and complex values, traces as CSV or Parquet,
and the output paths a user gives (checked before any work, figures saved atomically).

More in ``docs/files.md``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import re
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np

from .errors import HydroservoError

__all__ = ["PLOT_FORMATS", "TRACE_FORMATS", "atomic_path", "check_output", "check_plot_suffix",
           "check_suffix", "check_unique_columns", "dumps_json", "figure_paths", "read_trace",
           "save_figures", "to_jsonable", "trace_format", "trace_paths", "write_atomic",
           "write_trace", "write_traces", "writing"]

#: Trace file formats by suffix.
TRACE_FORMATS = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}
#: Figure formats ``--plot`` accepts, by suffix.
PLOT_FORMATS = (".png", ".svg", ".pdf")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path that replaces ``path`` when the ``with`` block succeeds.

    Parameters
    ----------
    path : str or PathLike
        The file to create or replace. Missing parent directories are created.

    Yields
    ------
    Path
        A path in the same directory to write to (its suffix is ``.tmp``: pass a format
        explicitly to writers that guess it from the name).

    Examples
    --------
    >>> with atomic_path("out.txt") as tmp:      # out.txt appears only when the block ends
    ...     _ = tmp.write_text("done")
    ...     Path("out.txt").exists()
    False
    >>> Path("out.txt").read_text(), tmp.exists()
    ('done', False)
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        # mkstemp creates the file readable by its owner only; give it the usual mode.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_atomic(path: str | os.PathLike, data: bytes | str, encoding: str = "utf-8") -> Path:
    """Write bytes or text to ``path`` atomically (temporary file, then rename).

    Parameters
    ----------
    path : str or PathLike
        The file to create or replace; parent directories are created.
    data : bytes or str
        The content. Text is encoded with ``encoding``.
    encoding : str, optional
        Encoding of text data, default UTF-8.

    Returns
    -------
    Path
        The path written.
    """
    payload = data.encode(encoding) if isinstance(data, str) else bytes(data)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
    return Path(path)


def to_jsonable(obj: object) -> object:
    """A copy of ``obj`` made of JSON types only (see the module notes for the rules).

    Parameters
    ----------
    obj : object
        Nested dicts, lists, tuples, numbers (Python or numpy, real or complex), numpy
        arrays, strings, booleans, None, paths, dataclasses and objects with ``to_dict()``.

    Returns
    -------
    object
        Dicts (string keys), lists, str, int, float (finite), bool and None.

    Raises
    ------
    TypeError
        For a value of another type, naming the type.

    Examples
    --------
    >>> to_jsonable({"poles": [complex(-1, 2)], "bw": float("nan"), "n": np.int64(3)})
    {'poles': [[-1.0, 2.0]], 'bw': None, 'n': 3}
    """
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        value = float(obj)
        return value if math.isfinite(value) else None
    if isinstance(obj, complex | np.complexfloating):
        return [to_jsonable(float(obj.real)), to_jsonable(float(obj.imag))]
    if isinstance(obj, np.ndarray):
        return [to_jsonable(x) for x in obj.tolist()] if obj.ndim else to_jsonable(obj.item())
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple | set | frozenset):
        return [to_jsonable(x) for x in obj]
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if hasattr(obj, "to_dict") and callable(obj.to_dict):
        return to_jsonable(obj.to_dict())
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return to_jsonable(dataclasses.asdict(obj))
    raise TypeError(f"cannot encode a {type(obj).__name__} as JSON: {obj!r}")


def dumps_json(obj: object, indent: int | None = 2) -> str:
    """Strict JSON text of ``obj`` after :func:`to_jsonable` (no NaN, no inf).

    Parameters
    ----------
    obj : object
        Anything :func:`to_jsonable` accepts.
    indent : int or None, optional
        Indentation; None for one line.

    Returns
    -------
    str
    """
    return json.dumps(to_jsonable(obj), indent=indent, allow_nan=False)


def _trace_frame(columns: Mapping[str, object]):
    import pandas as pd

    if not columns:
        raise HydroservoError("a trace needs at least one column")
    arrays = {}
    length = None
    for name, values in columns.items():
        array = np.asarray(values)
        if array.ndim != 1:
            raise HydroservoError(f"trace column {name!r} must be one-dimensional, "
                                  f"got shape {array.shape}")
        if np.iscomplexobj(array):
            raise HydroservoError(f"trace column {name!r} is complex; store real and "
                                  "imaginary parts as two columns")
        if length is not None and len(array) != length:
            raise HydroservoError(f"trace column {name!r} has {len(array)} rows, the first "
                                  f"column has {length}")
        length = len(array)
        arrays[str(name)] = array
    return pd.DataFrame(arrays)


def trace_format(path: str | os.PathLike, fmt: str | None = None) -> str:
    """The trace file format, ``"csv"`` or ``"parquet"``, given or from the suffix.

    Parameters
    ----------
    path : str or PathLike
        The file name.
    fmt : {"csv", "parquet"}, optional
        Overrides the suffix.

    Returns
    -------
    str

    Raises
    ------
    HydroservoError
        On an unknown format or suffix.
    """
    if fmt is None:
        suffix = Path(path).suffix.lower()
        if suffix not in TRACE_FORMATS:
            raise HydroservoError(
                f"cannot tell the trace format of {os.fspath(path)!r} from its suffix "
                f"{suffix!r}: use one of {', '.join(TRACE_FORMATS)}")
        return TRACE_FORMATS[suffix]
    if fmt not in ("csv", "parquet"):
        raise HydroservoError(f"unknown trace format {fmt!r}: use 'csv' or 'parquet'")
    return fmt


def write_trace(path: str | os.PathLike, columns: Mapping[str, object],
                fmt: str | None = None) -> Path:
    """Write one trace (columns of equal length) as CSV or Parquet, atomically.

    Parameters
    ----------
    path : str or PathLike
        The file; its suffix (``.csv``, ``.parquet``, ``.pq``) chooses the format unless
        ``fmt`` is given.
    columns : mapping of str to array_like
        Column name -> 1-D real values; by convention the first is time ``t_s``.
    fmt : {"csv", "parquet"}, optional
        The format, overriding the suffix.

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    HydroservoError
        On an unknown suffix or format, or columns that are not 1-D, real and of equal
        length.
    """
    kind = trace_format(path, fmt)
    frame = _trace_frame(columns)
    with atomic_path(path) as tmp:
        if kind == "csv":
            frame.to_csv(tmp, index=False)
        else:
            frame.to_parquet(tmp, engine="pyarrow", index=False)
    return Path(path)


def trace_paths(path: str | os.PathLike, names: list[str]) -> dict[str, Path]:
    """File names for several traces: ``path`` for one, ``stem-<trace>.suffix`` for more.

    Parameters
    ----------
    path : str or PathLike
        The file name the user gave.
    names : list of str
        The trace names, in order.

    Returns
    -------
    dict of str to Path
        Trace name -> file.
    """
    path = Path(path)
    if len(names) == 1:
        return {names[0]: path}
    return {name: path.with_name(f"{path.stem}-{_safe_name(name)}{path.suffix}")
            for name in names}


def write_traces(path: str | os.PathLike, traces: Mapping[str, Mapping[str, object]],
                 fmt: str | None = None) -> list[Path]:
    """Write every trace of an experiment, one file per trace (see :func:`trace_paths`).

    Parameters
    ----------
    path : str or PathLike
        The file name; with several traces, ``stem-<trace>.suffix`` files are written.
    traces : mapping of str to mapping
        Trace name -> columns (as :func:`write_trace`).
    fmt : {"csv", "parquet"}, optional
        The format, overriding the suffix.

    Returns
    -------
    list of Path
        The files written.
    """
    trace_format(path, fmt)  # fail on a bad suffix before writing anything
    return [write_trace(p, traces[name], fmt)
            for name, p in trace_paths(path, list(traces)).items()]


def _safe_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.+-]+", "_", name).strip("._") or "trace"


def check_unique_columns(names: Sequence[object], where: str) -> None:
    """Refuse a table whose header names a column twice, naming both columns.

    The one rule for every table a user gives (a record, a runs table): a column's name
    says what it holds, so two of one name would leave the reader to pick one (by order,
    silently).

    Parameters
    ----------
    names : sequence
        The header as the file holds it, in order.
    where : str
        The file, for the message (``"record runs.csv"``).

    Raises
    ------
    HydroservoError
        ``columns 2 and 4 are both named 'tach_rad_s'`` (counted from 1).

    Examples
    --------
    >>> check_unique_columns(["t_s", "th_rad"], "record r.csv")
    >>> try:
    ...     check_unique_columns(["t_s", "x", "x"], "r.csv")
    ... except HydroservoError as exc:
    ...     print(str(exc).split(" (")[0])
    r.csv: columns 2 and 3 are both named 'x'
    """
    first: dict[str, int] = {}
    for k, name in enumerate(names, start=1):
        key = str(name).strip()
        if key in first:
            raise HydroservoError(f"{where}: columns {first[key]} and {k} are both named "
                                  f"{key!r} (one name, one column: rename or drop one)")
        first[key] = k


def _header(path: str | os.PathLike, kind: str) -> list[str] | None:
    """A trace file's column names as the file holds them (None: unreadable here; the
    reader then says why)."""
    try:
        if kind == "parquet":
            import pyarrow.parquet as pq

            return list(pq.read_schema(path).names)
        import csv

        with open(path, encoding="utf-8-sig", newline="") as f:
            return next(csv.reader(f), [])
    except Exception:  # noqa: BLE001 - the reader below reports a broken file its own way
        return None


def read_trace(path: str | os.PathLike, fmt: str | None = None) -> dict[str, np.ndarray]:
    """Read a trace written by :func:`write_trace` (or by hand in its format).

    Parameters
    ----------
    path : str or PathLike
        A CSV or Parquet file; the first column is by convention time ``t_s``.
    fmt : {"csv", "parquet"}, optional
        The format, overriding the suffix.

    Returns
    -------
    dict of str to np.ndarray
        Column name -> float values (missing cells are NaN), in file order.

    Raises
    ------
    HydroservoError
        On a missing or unreadable file, no columns, two columns of one name
        (:func:`check_unique_columns`), or a column that is not numeric, naming the file
        and the column.
    """
    import pandas as pd

    kind = trace_format(path, fmt)
    where = os.fspath(path)
    if not Path(path).is_file():
        raise HydroservoError(f"record {where}: no such file")
    header = _header(path, kind)
    if header is not None:
        check_unique_columns(header, f"record {where}")
    try:
        frame = (pd.read_csv(path) if kind == "csv"
                 else pd.read_parquet(path, engine="pyarrow"))
    except Exception as exc:  # pandas and pyarrow raise many unrelated types on bad files
        raise HydroservoError(f"record {where}: cannot read it as {kind} ({exc})") from None
    if frame.shape[1] == 0:
        raise HydroservoError(f"record {where}: no columns")
    out: dict[str, np.ndarray] = {}
    for name in frame.columns:
        values = pd.to_numeric(frame[name], errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(np.isnan(values) & frame[name].notna().to_numpy())
        if bad.size:
            raise HydroservoError(f"record {where}: column {name!r} row {bad[0] + 1} is "
                                  f"{frame[name].iloc[bad[0]]!r}, not a number")
        out[str(name)] = values
    return out


# --------------------------------------------------------------------------- output paths


def check_output(path: Path | None, flag: str, directory: bool = False) -> None:
    """The one rule for every output flag, checked before any work starts.

    The folder that holds the output must exist (it is never created: a typo in a path
    should not leave folders behind) and be writable; a file output must not be a
    folder. ``report --out DIR`` creates DIR itself, in an existing folder.

    Parameters
    ----------
    path : Path or None
        The path the user gave (None: the flag was not given).
    flag : str
        The flag, for the message (``--plot``).
    directory : bool, optional
        The output is a folder (created if missing) rather than a file.

    Raises
    ------
    HydroservoError
        Naming the flag and the user's path.
    """
    if path is None:
        return
    target = path.expanduser()
    if directory and target.exists() and not target.is_dir():
        raise HydroservoError(f"{flag} {path}: exists and is not a folder")
    if not directory and target.is_dir():
        raise HydroservoError(f"{flag} {path}: is a folder; give a file name")
    folder = target if directory and target.is_dir() else target.absolute().parent
    if not folder.is_dir():
        raise HydroservoError(f"{flag} {path}: the folder {folder} does not exist; create "
                              "it first")
    try:  # the only sure test of writability (root, read-only mounts, /proc)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise HydroservoError(f"{flag} {path}: cannot write in {folder} "
                              f"({exc.strerror or exc})") from None


def check_plot_suffix(path: Path | None) -> None:
    """``--plot FILE``: the file must end with one of :data:`PLOT_FORMATS`.

    Parameters
    ----------
    path : Path or None
        The path the user gave (None: no ``--plot``).

    Raises
    ------
    HydroservoError
        Naming the user's path and the suffixes allowed.
    """
    if path is not None and path.suffix.lower() not in PLOT_FORMATS:
        raise HydroservoError(f"--plot {str(path)!r}: the file must end with one of "
                              f"{', '.join(PLOT_FORMATS)}")


def check_suffix(path: Path | None, suffix: str, flag: str) -> None:
    """An output file must end with ``suffix`` (``--csv FILE.csv``, ``--out FILE.toml``).

    Parameters
    ----------
    path : Path or None
        The path the user gave (None: the flag was not given).
    suffix : str
        The suffix, lower case with its dot (``".csv"``); any case matches.
    flag : str
        The flag, for the message.

    Raises
    ------
    HydroservoError
        Naming the flag, the user's path and the suffix.
    """
    if path is not None and path.suffix.lower() != suffix:
        raise HydroservoError(f"{flag} {path}: the file must end with {suffix}")


@contextlib.contextmanager
def writing(path: Path, flag: str) -> Iterator[None]:
    """Report a failed write by the user's path and flag, never a temporary file's.

    Parameters
    ----------
    path : Path
        The output the user gave.
    flag : str
        Its flag, for the message (``--out``).

    Raises
    ------
    HydroservoError
        In place of an ``OSError`` raised in the block.
    """
    try:
        yield
    except OSError as exc:
        raise HydroservoError(f"{flag} {path}: cannot write it ({exc.strerror or exc})"
                              ) from None


def figure_paths(path: Path, count: int) -> list[Path]:
    """Where ``--plot FILE`` puts ``count`` figures: FILE for one, FILE-1, FILE-2... else.

    Parameters
    ----------
    path : Path
        The file the user gave (``step.png``).
    count : int
        The number of figures.

    Returns
    -------
    list of Path

    Examples
    --------
    >>> [p.name for p in figure_paths(Path("step.png"), 2)]
    ['step-1.png', 'step-2.png']
    """
    if count == 1:
        return [path]
    return [path.with_name(f"{path.stem}-{i}{path.suffix}") for i in range(1, count + 1)]


def save_figures(figures: Sequence, path: Path) -> list[Path]:
    """Save figures atomically as ``path`` (one) or ``stem-1.png``, ``stem-2.png``...

    Parameters
    ----------
    figures : sequence of matplotlib.figure.Figure
    path : Path
        With a suffix of :data:`PLOT_FORMATS`.

    Returns
    -------
    list of Path
        The files written.
    """
    fmt = path.suffix.lower().lstrip(".")
    written = []
    for fig, target in zip(figures, figure_paths(path, len(figures)), strict=True):
        with atomic_path(target) as tmp:
            fig.savefig(tmp, format=fmt, dpi=120)
        written.append(target)
    return written
