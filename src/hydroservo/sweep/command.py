"""``hydroservo sweep``: an experiment over a grid, every case checked before any runs; the
case functions that run a registered experiment on a chunk of cases.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from ..catalog import load_parameters
from ..errors import ResultError, SettingError, SimulationDivergedError, UnstableDesignError
from ..experiments import get, run_experiment, scalar_metrics
from ..experiments.registry import overridden, resolve_columns
from ..version import __version__
from .chunk_store import STORE_FORMAT, ChunkStore, differences
from .cluster import SchedulerLostError, scheduler_address
from .columns import is_columnar
from .grids import grid, parse_grid_args
from .run import cap_workers, default_chunk_size, run_sweep, sweep_columns
from .table_files import read_provenance, read_table_columns, table_format, write_table

__all__ = ["SweepInterrupted", "experiment_chunk", "parameter_digest", "sweep_command",
           "sweep_provenance"]


class SweepInterrupted(KeyboardInterrupt):
    """A sweep stopped by an interrupt (Ctrl-C, SIGINT): its message says where the chunks
    it finished are, and how to continue (``--resume``)."""


def parameter_digest(pset) -> str:
    """A digest of a parameter set's values (SHA-256 of its JSON, keys sorted).

    Parameters
    ----------
    pset : ParameterSet

    Returns
    -------
    str
        64 hex digits.
    """
    text = json.dumps(pset.to_dict(), sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def sweep_provenance(experiment: str, spec: Mapping[str, object], overrides: Mapping,
                     params, pset, n_cases: int) -> dict[str, object]:
    """What makes a sweep's table: the command (experiment, grid, ``--set``, ``--params``),
    the package version and the parameter digest (:func:`parameter_digest`). The executor
    (``--workers``, ``--scheduler``) is not part of it: it never changes the table.

    Returns
    -------
    dict
        JSON types only (the keys of :data:`hydroservo.sweep.chunk_store.WHAT_DIFFERS`).
    """
    named = pset.name if params is None or not isinstance(params, str | os.PathLike) \
        else os.fspath(params)
    return {"format": STORE_FORMAT, "experiment": experiment,
            "grid": {k: list(v) for k, v in spec.items()},
            "overrides": {str(k): v if isinstance(v, int | float | str | bool) else repr(v)
                          for k, v in overrides.items()},
            "params": named, "parameter_digest": parameter_digest(pset),
            "version": __version__, "n_cases": int(n_cases)}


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
    return got if is_columnar(got) else list(got)


def sweep_command(experiment: str, grid_args: Sequence[str], workers: int | None = None,
                  scheduler: str | None = None, out: str | os.PathLike | None = None,
                  params=None, overrides: Mapping[str, object] | None = None,
                  chunk_size: int | None = None, progress: bool = True,
                  as_columns: bool = False, resume: bool = False,
                  notify: Callable[[str], None] | None = None):
    """``hydroservo sweep EXPERIMENT --grid key=start:stop:num ...``: run and write a sweep.

    Parameters
    ----------
    experiment : str
        A registered experiment. If it declares a batch hook (an attribute ``batch``:
        ``batch(params, cases) -> list[dict]`` or columns (see
        :func:`hydroservo.sweep.run_sweep`), the cases with ``overrides`` merged in),
        whole chunks go to it; otherwise each case runs through
        :func:`hydroservo.experiments.run_experiment` (:func:`experiment_chunk`).
    grid_args : sequence of str
        The ``--grid`` arguments (:func:`hydroservo.sweep.parse_grid_arg`).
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
        Return the table as columns (:func:`hydroservo.sweep.sweep_columns`), as the
        command line does: no pandas import where the experiment's chunks come as columns.
    resume : bool
        Continue the interrupted sweep whose chunks are in ``out``'s chunk folder
        (``<out>.parts``): the chunks stored there are read back, the others run. The
        folder's provenance (:func:`sweep_provenance`) must be this sweep's.
    notify : callable, optional
        ``notify(message)`` for what a resume found (the chunks read back, or a finished
        table); the command line prints it on stderr.

    Returns
    -------
    pandas.DataFrame or dict of str to np.ndarray
        The table (also written to ``out``), or its columns.

    Raises
    ------
    SettingError
        On a bad ``--grid``, ``--out``, ``--workers``, ``--scheduler`` or a key that is
        neither a setting nor a parameter of the experiment (checked before anything runs).
    ParameterError
        On a bad parameter value in any case.
    SweepInterrupted
        On an interrupt while it runs; the chunks that finished are in ``<out>.parts``.

    Notes
    -----
    Every case is checked before anything runs: its settings against their rules, each
    distinct combination of parameter overrides by building the set, and by the
    experiment's ``validate_batch`` where it has one (the rig collision's sets every case
    up: FEEL's rate limits, the rate hold).

    With ``out``, each chunk is written to ``<out>.parts/`` as it finishes (atomically),
    then the table (atomically, with its provenance), and the folder is removed: a sweep
    stopped on the way (an interrupt, a killed process, a lost scheduler) leaves its
    finished chunks, and ``resume=True`` continues it to the table an uninterrupted run
    writes (``docs/sweeps.md``, "Sweeps that resume").
    """
    exp = get(experiment)
    workers, capped = cap_workers(workers)
    if capped:
        warnings.warn(capped, UserWarning, stacklevel=2)
    if out is not None:
        table_format(Path(out))
    if isinstance(scheduler, str):
        scheduler_address(scheduler)  # its form now; whether it answers, when it runs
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
    provenance = sweep_provenance(experiment, spec, base, params, pset, len(cases))
    store = None
    if out is not None:
        store = ChunkStore(out, provenance)
        chunk_size = _open_store(store, out, resume, chunk_size, len(cases), workers,
                                 scheduler, exp.sweep_chunk_cases)
        if resume and notify is not None:
            notify(f"{out} is complete: nothing to run" if chunk_size is None else
                   f"resuming: {_saved(store, len(cases))}; they are read back, the rest run")
        if chunk_size is None:  # resumed a finished sweep: its table is the answer
            columns = read_table_columns(out)
            if as_columns:
                return columns
            import pandas as pd

            return pd.DataFrame(columns)
    elif resume:
        raise SettingError("--resume needs --out: the table of the sweep it continues")
    try:
        table = (sweep_columns if as_columns else run_sweep)(
            case_fn, cases, workers=workers, scheduler=scheduler,
            chunk_size=chunk_size or exp.sweep_chunk_cases,
            progress=progress, description=experiment, store=store)
    except KeyboardInterrupt:
        if store is None:
            raise
        if not store.done():
            store.finish()
            raise SweepInterrupted("before any chunk finished: nothing is saved") from None
        raise SweepInterrupted(f"{_saved(store, len(cases))}; run the same command with "
                               "--resume to continue") from None
    except SchedulerLostError as exc:
        if store is None:
            raise
        raise SchedulerLostError(f"{exc}; {_saved(store, len(cases))}: run the same command "
                                 "with --resume (on a scheduler that answers, or in this "
                                 "process) to continue") from None
    except BaseException:
        if store is not None and not store.done():
            store.finish()  # nothing saved: no folder left to resume from
        raise
    if out is not None:
        write_table(table, out, provenance=store.provenance)
        store.finish()
    return table


def _open_store(store: ChunkStore, out, resume: bool, chunk_size, n_cases: int, workers,
                scheduler, experiment_chunk_size: int | None = None) -> int | None:
    """Start the chunk folder, or check it (and the table) for a resume; the chunk size the
    sweep runs with (None: the table is there, complete, and this sweep's). A new folder
    takes ``chunk_size``, else the experiment's own, else the default."""
    if store.exists():
        if not resume:
            raise SettingError(f"{_saved(store, n_cases)} by an interrupted sweep: run it "
                               f"again with --resume to continue it, or delete "
                               f"{store.folder} to start again")
        return store.resume(chunk_size)
    if resume:
        stored = read_provenance(out) if Path(out).is_file() else None
        if stored is None:
            raise SettingError(f"--resume: nothing to resume: no chunk folder {store.folder} "
                               f"and no table of a sweep at {out}")
        diff = differences(stored, store.provenance)
        if diff:
            raise SettingError(f"--resume: {out} was made by a different sweep "
                               f"({'; '.join(diff)}): run it as it was, or without "
                               "--resume to replace it")
        return None
    size = (chunk_size or experiment_chunk_size
            or default_chunk_size(n_cases, workers, scheduler))
    store.start(size, math.ceil(n_cases / size) if n_cases else 0)
    return size


def _saved(store: ChunkStore, n_cases: int) -> str:
    """``"3 of 10 chunks (300 of 1,000 cases) are saved in map.parquet.parts"``."""
    size = store.chunk_size or 1
    done = store.done() if store.exists() else []
    n_chunks = math.ceil(n_cases / size) if n_cases else 0
    cases = sum(min(size, n_cases - i * size) for i in done if i < n_chunks)
    return (f"{len(done)} of {n_chunks} chunks ({cases:,} of {n_cases:,} cases) are saved in "
            f"{store.folder}")
