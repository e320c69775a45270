"""Parameter sweeps: grids of cases, run in chunks in-process or on dask.distributed.

The rooms: :mod:`.grids` (the cases and the ``--grid`` arguments), :mod:`.run` (chunks in
this process or on dask, :mod:`.cluster`; the table assembled by :mod:`.columns`),
:mod:`.table_files` (the table as Parquet or CSV), :mod:`.chunk_store` (the chunks saved as
they finish, what ``--resume`` continues from) and :mod:`.command` (``hydroservo sweep``).
More in ``docs/sweeps.md``.
"""

from __future__ import annotations

from .cluster import SchedulerLostError
from .columns import chunk_rows
from .command import SweepInterrupted, experiment_chunk, sweep_command
from .grids import MAX_CASES, grid, parse_grid_arg, parse_grid_args
from .run import cap_workers, run_sweep, sweep_columns
from .table_files import TABLE_SUFFIXES, write_table

__all__ = ["MAX_CASES", "SchedulerLostError", "SweepInterrupted", "cap_workers", "chunk_rows",
           "experiment_chunk", "grid", "parse_grid_arg", "parse_grid_args", "run_sweep",
           "sweep_columns", "sweep_command", "write_table", "TABLE_SUFFIXES"]
