"""A sweep's chunks written as they finish, each file atomically, beside the table: what an
interrupted sweep resumes from (``hydroservo sweep ... --resume``), and the record of what
made the table (the command, the grid, the version, the parameter digest).

More in ``docs/sweeps.md``, "Sweeps that resume".
"""

from __future__ import annotations

import json
import os
import re
import shutil
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..errors import SettingError
from ..files import atomic_path

__all__ = ["STORE_FORMAT", "WHAT_DIFFERS", "ChunkStore", "differences", "parts_folder"]

#: The layout of a chunk folder and its files; a folder of another layout is refused.
STORE_FORMAT = 1
#: The manifest of a chunk folder: the provenance, the chunk size and the count.
MANIFEST = "sweep.json"
_CHUNK = re.compile(r"chunk-(\d{6})\.npz")

#: The fields of the provenance that a resumed sweep must match, in the words of a message.
WHAT_DIFFERS = {"experiment": "the experiment", "grid": "the grid (--grid)",
                "overrides": "the --set values", "params": "the parameter set (--params)",
                "parameter_digest": "the parameter set's values (its digest)",
                "version": "the hydroservo version", "n_cases": "the number of cases",
                "format": "the chunk folder's format"}


def parts_folder(out: str | os.PathLike) -> Path:
    """The folder of a table's chunks: ``map.parquet`` -> ``map.parquet.parts``."""
    out = Path(out)
    return out.with_name(out.name + ".parts")


def differences(stored: Mapping[str, object], current: Mapping[str, object]) -> list[str]:
    """The provenance fields in which ``stored`` and ``current`` differ, in words.

    Parameters
    ----------
    stored, current : mapping
        Two provenances (:data:`WHAT_DIFFERS` keys).

    Returns
    -------
    list of str
        ``"the grid (--grid): {...} there, {...} here"``, one a field; empty if they match.
    """
    out = []
    for key, words in WHAT_DIFFERS.items():
        if stored.get(key) != current.get(key):
            out.append(f"{words}: {_short(stored.get(key))} there, {_short(current.get(key))} "
                       "here")
    return out


def _short(value: object) -> str:
    text = json.dumps(value, sort_keys=True)
    return text if len(text) <= 120 else text[:117] + "..."


class ChunkStore:
    """A sweep's finished chunks in ``<out>.parts/``: one ``.npz`` file a chunk, each written
    to a temporary name and renamed (a reader never sees a torn file), and ``sweep.json``,
    the manifest (written first).

    A chunk holds what the case function returned for it (:func:`hydroservo.sweep.columns.
    as_chunk`): columns as numpy arrays (numbers, bools and strings in their own dtype, a
    masked column with its mask, a column of other objects as JSON), or rows as JSON. Both
    read back as they were, so the table assembled from stored chunks is the table the
    uninterrupted sweep assembles. No pickle: the files can be read without trusting them.

    Parameters
    ----------
    out : path
        The sweep's table.
    provenance : mapping
        What makes the sweep (:data:`WHAT_DIFFERS`): compared on resume.
    """

    def __init__(self, out: str | os.PathLike, provenance: Mapping[str, object]):
        self.out = Path(out)
        self.folder = parts_folder(out)
        # as JSON holds it (tuples as lists), so that a stored one compares equal
        self.provenance = json.loads(json.dumps(dict(provenance), sort_keys=True))
        self.chunk_size: int | None = None

    # ------------------------------------------------------------------ set-up

    def exists(self) -> bool:
        """Whether an interrupted sweep's chunks are there."""
        return self.folder.is_dir()

    def manifest(self) -> dict:
        """The folder's manifest.

        Raises
        ------
        SettingError
            When it is missing or unreadable (the folder is no sweep's).
        """
        path = self.folder / MANIFEST
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise SettingError(f"{self.folder}: no readable {MANIFEST} ({exc}); it is no "
                               "chunk folder of a sweep: delete it to start again") from None
        if not isinstance(data, dict) or not isinstance(data.get("provenance"), dict):
            raise SettingError(f"{path}: not a sweep's manifest: delete {self.folder} to "
                               "start again")
        return data

    def start(self, chunk_size: int, n_chunks: int) -> None:
        """Make the folder and write the manifest (a fresh sweep)."""
        self.folder.mkdir(exist_ok=False)
        self.chunk_size = int(chunk_size)
        self._write_json(self.folder / MANIFEST, {"provenance": self.provenance,
                                                  "chunk_size": self.chunk_size,
                                                  "n_chunks": int(n_chunks)})

    def resume(self, chunk_size: int | None) -> int:
        """Check the folder's manifest against this sweep; its chunk size.

        Parameters
        ----------
        chunk_size : int or None
            ``--chunk-size`` if given (it must be the stored one).

        Returns
        -------
        int
            The stored chunk size (the chunks' boundaries must not move).

        Raises
        ------
        SettingError
            Naming what differs: the command, the grid, the version, the parameters, or
            the chunk size.
        """
        data = self.manifest()
        diff = differences(data["provenance"], self.provenance)
        if diff:
            raise SettingError(f"--resume: {self.folder} was made by a different sweep "
                               f"({'; '.join(diff)}): run it as it was, or delete the folder "
                               "to start again")
        stored = data.get("chunk_size")
        if not isinstance(stored, int) or stored < 1:
            raise SettingError(f"{self.folder / MANIFEST}: no chunk size: delete the folder "
                               "to start again")
        if chunk_size is not None and chunk_size != stored:
            raise SettingError(f"--resume: the chunks in {self.folder} hold {stored} cases "
                               f"each; give --chunk-size {stored} or leave it out")
        self.chunk_size = stored
        return stored

    def done(self) -> list[int]:
        """The indices of the chunks stored, in order."""
        found = []
        for path in self.folder.iterdir():
            m = _CHUNK.fullmatch(path.name)
            if m:
                found.append(int(m.group(1)))
        return sorted(found)

    # ------------------------------------------------------------------ chunks

    def _chunk_path(self, i: int) -> Path:
        return self.folder / f"chunk-{i:06d}.npz"

    def save(self, i: int, result) -> None:
        """Store chunk ``i``'s result (rows or columns), atomically.

        Raises
        ------
        RuntimeError
            If chunk ``i`` is stored already: no chunk is computed twice (a resumed sweep
            runs only the chunks missing; dask hands each chunk's result back once).
        """
        path = self._chunk_path(i)
        if path.exists():
            raise RuntimeError(f"{path}: chunk {i} is stored already; a sweep computes each "
                               "chunk once")
        meta: dict = {"format": STORE_FORMAT}
        arrays: dict[str, np.ndarray] = {}
        if isinstance(result, dict):
            meta["kind"] = "columns"
            meta["names"] = list(result)
            objects = {}
            masked = []
            for k, column in enumerate(result.values()):
                data = np.ma.getdata(column)
                if np.ma.isMaskedArray(column):
                    masked.append(k)
                    arrays[f"m{k}"] = np.ma.getmaskarray(column)
                if data.dtype.kind == "O":
                    objects[str(k)] = [_jsonable(v) for v in data.tolist()]
                else:
                    arrays[f"c{k}"] = data
            meta["objects"], meta["masked"] = objects, masked
        else:
            meta["kind"] = "rows"
            meta["rows"] = [{str(k): _jsonable(v) for k, v in row.items()} for row in result]
        arrays["meta"] = np.array(json.dumps(meta))
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as f:
                np.savez(f, **arrays)
                f.flush()
                os.fsync(f.fileno())

    def load(self, i: int):
        """Chunk ``i``'s result as it was stored (rows or columns).

        Raises
        ------
        SettingError
            When the file is unreadable or of another format (naming it).
        """
        path = self._chunk_path(i)
        try:
            with np.load(path, allow_pickle=False) as z:
                meta = json.loads(str(z["meta"]))
                if meta.get("format") != STORE_FORMAT:
                    raise ValueError(f"format {meta.get('format')!r}")
                if meta["kind"] == "rows":
                    return [dict(row) for row in meta["rows"]]
                out = {}
                masked = set(meta["masked"])
                for k, name in enumerate(meta["names"]):
                    if str(k) in meta["objects"]:
                        data = np.empty(len(meta["objects"][str(k)]), dtype=object)
                        data[:] = meta["objects"][str(k)]
                    else:
                        data = z[f"c{k}"]
                    out[name] = np.ma.MaskedArray(data, mask=z[f"m{k}"]) if k in masked \
                        else data
                return out
        except (OSError, ValueError, KeyError) as exc:
            raise SettingError(f"{path}: cannot read this chunk back ({exc}); delete the file "
                               "and resume: its chunk runs again") from None

    def finish(self) -> None:
        """Remove the folder (the table is written)."""
        shutil.rmtree(self.folder, ignore_errors=True)

    @staticmethod
    def _write_json(path: Path, data) -> None:
        with atomic_path(path) as tmp:
            tmp.write_text(json.dumps(data, indent=1, sort_keys=True), encoding="utf-8")


def _jsonable(value):
    """A chunk's value as JSON holds it exactly: Python numbers, bools, strings and None
    (a float's repr round-trips; NaN and the infinities as JSON's extension tokens)."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bool | int | float | str) or value is None:
        return value
    raise SettingError(f"a sweep's chunk holds a {type(value).__name__} ({value!r}), which "
                       "its chunk file cannot hold: a metric is a number, bool or string")
