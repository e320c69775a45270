"""``hydroservo sweep``: an experiment over a grid, every case checked before any runs; the
case functions that run a registered experiment on a chunk of cases.
"""

from __future__ import annotations

import functools
import os
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path

from ..catalog import load_parameters
from ..errors import ResultError, SettingError, SimulationDivergedError, UnstableDesignError
from ..experiments import get, run_experiment, scalar_metrics
from ..experiments.registry import overridden, resolve_columns
from .cluster import scheduler_address
from .columns import is_columnar
from .grids import grid, parse_grid_args
from .run import cap_workers, run_sweep, sweep_columns
from .table_files import table_format, write_table

__all__ = ["experiment_chunk", "sweep_command"]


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
                  as_columns: bool = False):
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

    Notes
    -----
    Every case is checked before anything runs: its settings against their rules, each
    distinct combination of parameter overrides by building the set, and by the
    experiment's ``validate_batch`` where it has one (the rig collision's sets every case
    up: FEEL's rate limits, the rate hold).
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
    table = (sweep_columns if as_columns else run_sweep)(
        case_fn, cases, workers=workers, scheduler=scheduler, chunk_size=chunk_size,
        progress=progress, description=experiment)
    if out is not None:
        write_table(table, out)
    return table
