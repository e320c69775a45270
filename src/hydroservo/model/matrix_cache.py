"""The loops' state-space matrices kept on disk between runs, so that a run that only steps
the engine (a sweep) does not import python-control to build them again; and arrays the
engine derives from them (balancing, exact transitions), filed by the bytes of their inputs.

More in ``docs/engine.md`` ("The loops' matrix cache").
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import importlib.metadata
import os
import platform
import sys
import tempfile
import time
import zipfile
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy  # its version (scipy loads its submodules only when first read)

from ..caches import model_cache_dir
from ..params import ParameterSet

__all__ = ["CACHE_FORMAT", "LOOP_SOURCES", "MAX_CACHE_FILES", "STALE_TEMP_S", "LoopMatrices",
           "array_key", "cache_key", "cache_path", "cached_arrays", "cached_loop",
           "cached_values", "machine_key", "parameter_text", "prune", "read_loop",
           "sources_digest", "write_loop"]

#: The layout of a cache file; a change of layout changes every key.
CACHE_FORMAT = 1
#: The most files the folder keeps: past it, the least recently used go (a fit through the
#: engine builds a loop for every trial value, each filed once).
MAX_CACHE_FILES = 2048
#: How old a half-written temporary file is when pruning removes it (its writer is gone).
STALE_TEMP_S = 3600.0

#: What a loop's matrices follow from besides the parameter values and the libraries: the
#: sources that build them (the blocks, the interconnections, the derived parameters), as
#: patterns in the package folder (the fields' checks too: they turn what a set holds into
#: its values).
LOOP_SOURCES = ("model/*.py", "params.py", "computer/rig_interface.py", "validated_fields.py")


@dataclass(frozen=True, eq=False)
class LoopMatrices:
    """A loop's state-space matrices and signal names, ``x' = A x + B u, y = C x + D u``.

    Attributes
    ----------
    A, B, C, D : np.ndarray
        float64, read-only.
    states, inputs, outputs : tuple of str
        The names of ``x``, ``u`` and ``y`` in order.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]

    @classmethod
    def of(cls, sys) -> LoopMatrices:
        """The matrices of a ``control.StateSpace`` (copied, float64)."""
        return cls(*(_frozen(np.array(m, dtype=float)) for m in (sys.A, sys.B, sys.C, sys.D)),
                   tuple(sys.state_labels), tuple(sys.input_labels), tuple(sys.output_labels))

    def shapes_agree(self) -> bool:
        """Whether the matrices are float64 and fit the names (n states, m inputs, p
        outputs)."""
        n, m, p = len(self.states), len(self.inputs), len(self.outputs)
        want = {"A": (n, n), "B": (n, m), "C": (p, n), "D": (p, m)}
        return all(getattr(self, k).dtype == np.float64 and getattr(self, k).shape == s
                   for k, s in want.items())


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)  # shared by every user of the in-process cache
    return a


def sources_digest(root: Path | None = None, patterns: tuple[str, ...] = LOOP_SOURCES) -> str:
    """A digest of the sources a loop's matrices follow from (the model layer, the
    parameter set with its derived values, the interface inside it), names and bytes.

    Parameters
    ----------
    root : Path, optional
        The package folder (default: this hydroservo's).
    patterns : tuple of str
        The sources, as patterns in the package folder (default :data:`LOOP_SOURCES`).

    Returns
    -------
    str
        32 hex digits.
    """
    root = Path(__file__).resolve().parents[1] if root is None else Path(root)
    digest = hashlib.blake2b(digest_size=16)
    for pattern in patterns:
        for path in sorted(root.glob(pattern)):
            digest.update(path.relative_to(root).as_posix().encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


@functools.cache
def machine_key() -> str:
    """The host, its architecture and platform, and numpy's BLAS/LAPACK (name, version,
    configuration): the last bits of python-control's and scipy's results may differ from
    one CPU or BLAS build to another (OpenBLAS picks its kernels per CPU), so a cache folder
    shared between hosts (a network home, a cluster's workers) keeps one file per host."""
    try:
        build = np.show_config(mode="dicts")["Build Dependencies"]
        blas = "; ".join(f"{k} {build[k].get('name')} {build[k].get('version')} "
                         f"{build[k].get('openblas configuration', '')}".strip()
                         for k in ("blas", "lapack") if k in build)
    except Exception:  # an older or unusual numpy build: its version is in the key anyway
        blas = "unknown"
    return f"host {platform.node()} {platform.machine()} {sys.platform}\nblas {blas}"


@functools.cache
def _environment() -> str:
    """The part of every key that is the same for the whole process: the format, the
    sources' digest, the versions of the libraries that compute the matrices, and the
    machine."""
    versions = (f"numpy {np.__version__}", f"scipy {scipy.__version__}",
                f"control {importlib.metadata.version('control')}")
    return (f"hydroservo loop matrices, format {CACHE_FORMAT}\nsources {sources_digest()}\n"
            + "\n".join(versions) + f"\n{machine_key()}")


def cache_key(p: ParameterSet, loop: str, contact: bool) -> str:
    """The text a cached loop is filed under: everything its matrices follow from.

    Parameters
    ----------
    p : ParameterSet
        Every value that takes part in comparing sets (not the name), each by ``repr``
        (floats exactly), the interface's fields included.
    loop : str
        The loop's name (``"servo"``, ``"valve"``, ``"fine"``).
    contact : bool

    Returns
    -------
    str
        With the file format, :func:`sources_digest` and the versions of numpy, scipy and
        python-control.
    """
    return f"{_environment()}\nloop {loop}, contact {bool(contact)}\n{parameter_text(p)}"


def parameter_text(p: ParameterSet) -> str:
    """Every value of ``p`` that takes part in comparing sets (not the name), a line
    each, by ``repr`` (floats exactly), the interface's fields included."""
    return "\n".join(f"{f.name} = {getattr(p, f.name)!r}" for f in dataclasses.fields(p)
                     if f.compare)


def cache_path(folder: Path, key: str, loop: str, contact: bool) -> Path:
    """The file of a key in ``folder``: the loop, free or contact, and the key's digest."""
    digest = hashlib.blake2b(key.encode(), digest_size=16).hexdigest()
    return folder / f"{loop}-{'contact' if contact else 'free'}-{digest}.npz"


_MATRICES = ("A", "B", "C", "D")
_NAMES = ("states", "inputs", "outputs")


def _read(path: Path, key: str, names: tuple[str, ...]) -> dict[str, np.ndarray] | None:
    """The arrays ``names`` of the file at ``path`` filed under ``key``, or None when the
    file is missing, unreadable, corrupt (the zip's CRC-32 of each array is checked as it
    is read), filed under another key or lacks one of them: a file is used whole or not at
    all."""
    try:
        with np.load(path, allow_pickle=False) as data:
            if str(data["key"][()]) != key:
                return None
            got = {k: np.array(data[k]) for k in names}
    except (OSError, EOFError, ValueError, KeyError, IndexError, zipfile.BadZipFile):
        return None
    with contextlib.suppress(OSError):
        os.utime(path)  # used now: the last to go when the folder is pruned
    return got


def _write(path: Path, key: str, arrays: dict[str, np.ndarray]) -> None:
    """File ``arrays`` under ``key`` at ``path``, atomically (another process reading or
    writing the same file sees the old file or the new one, never a part). A folder that
    cannot be written is left alone: the cache only saves time."""
    global _writes
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if _writes % (MAX_CACHE_FILES // 8) == 0:
            prune(path.parent)
        _writes += 1
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, key=np.array(key), **arrays)
        os.replace(tmp, path)
        tmp = None
    except OSError:
        pass
    finally:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)


#: Files this process has written (the folder is pruned at the first and every so often).
_writes = 0


def prune(folder: Path, keep: int = MAX_CACHE_FILES) -> int:
    """Remove the least recently used cache files of ``folder`` when it holds more than
    ``keep``, down to three quarters of ``keep``, and temporary files older than
    :data:`STALE_TEMP_S`; returns how many cache files it removed (a file that another
    process removed first is not counted)."""
    try:
        entries = [(e.stat().st_mtime, e.name, e.path) for e in os.scandir(folder)]
    except OSError:
        return 0
    for mtime, name, path in entries:  # left by a process killed while it wrote
        if name.endswith(".tmp") and mtime < time.time() - STALE_TEMP_S:
            with contextlib.suppress(OSError):
                os.remove(path)
    files = [(mtime, path) for mtime, name, path in entries if name.endswith(".npz")]
    if len(files) <= keep:
        return 0
    gone = 0
    for _, name in sorted(files)[:len(files) - 3 * keep // 4]:
        with contextlib.suppress(OSError):
            os.remove(name)
            gone += 1
    return gone


def read_loop(path: Path, key: str) -> LoopMatrices | None:
    """The loop cached in ``path`` under ``key``, or None.

    None when the file is missing, unreadable, corrupt (the zip's CRC-32 of each array is
    checked as it is read), filed under another key, or its matrices do not fit its names:
    a file is used whole or not at all.
    """
    data = _read(path, key, _MATRICES + _NAMES)
    if data is None:
        return None
    got = LoopMatrices(*(_frozen(data[k]) for k in _MATRICES),
                       *(tuple(str(s) for s in data[k]) for k in _NAMES))
    return got if got.shapes_agree() else None


def write_loop(path: Path, key: str, m: LoopMatrices) -> None:
    """File ``m`` under ``key`` at ``path`` (atomically; an unwritable folder is left
    alone)."""
    arrays = {k: getattr(m, k) for k in _MATRICES}
    _write(path, key, arrays | {k: np.array(getattr(m, k), dtype=str) for k in _NAMES})


def cached_loop(p: ParameterSet, loop: str, contact: bool,
                build: Callable[[ParameterSet, bool], object]) -> LoopMatrices:
    """A loop's matrices from the cache folder, else ``build(p, contact)`` (a
    ``control.StateSpace``) filed there for the next run.

    Parameters
    ----------
    p : ParameterSet
    loop : str
        The loop's name, part of the key.
    contact : bool
    build : callable
        Builds the loop with python-control on a miss.

    Returns
    -------
    LoopMatrices
        Bitwise the matrices ``build`` gives.
    """
    folder = model_cache_dir()
    if folder is None:
        return LoopMatrices.of(build(p, contact))
    key = cache_key(p, loop, contact)
    path = cache_path(folder, key, loop, contact)
    got = read_loop(path, key)
    if got is None:
        got = LoopMatrices.of(build(p, contact))
        write_loop(path, key, got)
    return got


@functools.cache
def _file_digest(filename: str) -> str:
    """A digest of a source file's bytes ("" for code without a file)."""
    try:
        return hashlib.blake2b(Path(filename).read_bytes(), digest_size=16).hexdigest()
    except OSError:
        return ""


def array_key(kind: str, inputs: Mapping[str, np.ndarray | float | int],
              code: str = "") -> str:
    """The text :func:`cached_arrays` files a result under: what it is, a digest of the
    source file ``code`` that computes it, the versions of numpy and scipy, the machine
    (:func:`machine_key`), and each input by its dtype, shape and a digest of its bytes (a
    number by ``repr``)."""
    lines = [f"hydroservo cached arrays, format {CACHE_FORMAT}", kind,
             f"code {_file_digest(code) if code else ''}",
             f"numpy {np.__version__}", f"scipy {scipy.__version__}", machine_key()]
    for name, value in inputs.items():
        if isinstance(value, np.ndarray):
            a = np.ascontiguousarray(value)
            digest = hashlib.blake2b(a.tobytes(), digest_size=16).hexdigest()
            lines.append(f"{name} {a.dtype.str} {a.shape} {digest}")
        else:
            lines.append(f"{name} {value!r}")
    return "\n".join(lines)


def cached_values(kind: str, inputs: Mapping[str, np.ndarray | float | int | str],
                  compute: Callable[[], Mapping[str, float | str]],
                  names: tuple[str, ...]) -> dict[str, float | str]:
    """Numbers and texts computed from ``inputs`` alone (a design rule's gains and the
    reasons it gives), from the cache folder when the same inputs gave them before: as
    :func:`cached_arrays`, each value a float or a text.

    Parameters
    ----------
    kind : str
    inputs : mapping of str to array, number or text
        Everything the result follows from besides numpy's and scipy's versions (the
        sources ``compute`` calls: :func:`sources_digest` of their patterns).
    compute : callable
        Gives the values on a miss (they are then filed).
    names : tuple of str
        The values it gives: a file that does not hold each of them as a float or a text
        is refused.

    Returns
    -------
    dict of str to float or str
        Exactly what ``compute`` gives (floats bit for bit).
    """
    folder = model_cache_dir()
    if folder is None:
        return dict(compute())
    key = array_key(kind, inputs, compute.__code__.co_filename)
    path = folder / f"{kind}-{hashlib.blake2b(key.encode(), digest_size=16).hexdigest()}.npz"
    got = _read(path, key, names)
    if got is not None and all(a.shape == () and a.dtype.kind in "fU" for a in got.values()):
        return {k: float(a) if a.dtype.kind == "f" else str(a) for k, a in got.items()}
    value = dict(compute())
    arrays = {k: np.array(v if isinstance(v, str) else float(v)) for k, v in value.items()}
    _write(path, key, arrays)
    return {k: float(a) if a.dtype.kind == "f" else str(a) for k, a in arrays.items()}


def cached_arrays(kind: str, inputs: Mapping[str, np.ndarray | float | int],
                  compute: Callable[[], Mapping[str, np.ndarray]],
                  shapes: Mapping[str, tuple[int, ...]]) -> dict[str, np.ndarray]:
    """Float arrays computed from ``inputs`` alone, from the cache folder when the same
    inputs (bit for bit) gave them before, by the same source file of ``compute`` (its
    bytes are in the key, so an edit of the code that computes them files anew).

    Parameters
    ----------
    kind : str
        What ``compute`` computes (part of the key and of the file's name).
    inputs : mapping of str to array or number
        Everything the result follows from besides numpy's and scipy's versions.
    compute : callable
        Gives the arrays on a miss (they are then filed). The file it is written in is
        part of the key; what it calls elsewhere is not, beyond numpy and scipy.
    shapes : mapping of str to tuple
        The arrays it gives and their shapes (float64): a file that does not hold them so
        is refused.

    Returns
    -------
    dict of str to np.ndarray
        Bitwise what ``compute`` gives.
    """
    folder = model_cache_dir()
    if folder is None:
        return dict(compute())
    key = array_key(kind, inputs, compute.__code__.co_filename)
    path = folder / f"{kind}-{hashlib.blake2b(key.encode(), digest_size=16).hexdigest()}.npz"
    got = _read(path, key, tuple(shapes))
    if got is not None and all(got[k].dtype == np.float64 and got[k].shape == tuple(shape)
                               for k, shape in shapes.items()):
        return got
    got = {k: np.asarray(v, dtype=float) for k, v in compute().items()}
    _write(path, key, got)
    return got
