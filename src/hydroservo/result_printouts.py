"""What ``hydroservo run`` and ``hydroservo sweep`` print: an experiment's result as tables
fitted to the terminal, and a sweep's summary (cases, failures, yes/no counts, a head).

The cells are :mod:`hydroservo.tables`'s; the layout is :mod:`hydroservo.terminal`'s.
"""

from __future__ import annotations

import math
import sys
from collections import Counter
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from rich.table import Table
from rich.text import Text

from .experiments.registry import ExperimentResult
from .tables import format_cell, result_tables
from .terminal import console, fit_columns

__all__ = ["print_result", "print_sweep_summary"]


def print_result(result: ExperimentResult) -> None:
    """Print an experiment's result: its name and set, its settings, its metrics as tables
    that fit the terminal (:func:`hydroservo.terminal.fit_columns`), and its notes.

    Parameters
    ----------
    result : hydroservo.experiments.ExperimentResult
    """
    out = console()
    pname = result.parameters.get("name", "?")
    out.print(Text(f"{result.experiment} (parameters: {pname})", style="bold"))
    given = {k: v for k, v in result.settings.items() if v is not None}
    if given:
        # a setting left at None takes its value from the parameters (the arm's overrides):
        # "name=—" fifty times would bury the settings that were given
        taken = len(result.settings) - len(given)
        out.print(Text("settings: " + ", ".join(f"{k}={format_cell(v, k)}"
                                                for k, v in given.items())
                       + (f" ({taken} more from the parameters)" if taken else "")))
    for table in result_tables(result):
        if table.row_codes:
            # no tooltip in a terminal: a metric goes by its code name, the key of --json
            # and of a sweep's columns (the page heads it in words, the code its tooltip)
            table = replace(table, rows=[[code, *row[1:]] for row, code in
                                         zip(table.rows, table.row_codes, strict=True)])
        for part in fit_columns(out, table):
            out.print(part)
    for note in result.notes:
        out.print(Text(f"note: {note}"))


def _held(value) -> bool:
    """A value a table's cell holds: not None, not NaN, and not one of pandas's missing
    values (``pd.NA``, ``NaT``: a table of rows may hold them, and pandas is then loaded)."""
    if value is None or isinstance(value, float) and math.isnan(value):
        return False
    pandas = sys.modules.get("pandas")
    return pandas is None or isinstance(value, str | bool | int | float) or \
        pandas.isna(value) is not True


def print_sweep_summary(table: dict, grid: Sequence[str], out_path: Path | None) -> None:
    """Cases, failures grouped by message, the counts of each yes/no metric, a short
    head, and where the whole table went.

    Parameters
    ----------
    table : dict of str to np.ndarray
        The sweep's columns (:func:`hydroservo.sweep.sweep_columns`).
    grid : sequence of str
        The ``--grid`` arguments (their keys are the swept columns).
    out_path : Path or None
        Where the whole table was written (None: nowhere).
    """
    out = console()
    swept = [g.partition("=")[0].strip() for g in grid]
    n = len(next(iter(table.values()))) if table else 0
    errors = [str(v) for v in table["error"].tolist() if _held(v)] if "error" in table else []
    out.print(Text(f"{n} cases over {', '.join(swept)}; {len(errors)} failed", style="bold"))
    for message, count in Counter(errors).most_common():  # ties: first seen first
        first = message.split(": ")[0] if len(message) > 70 else message
        out.print(Text(f"  {count} x {first[:70]}" + ("..." if len(first) > 70 else "")))
    flags = [c for c in table if c not in swept and _is_flag(table[c])]
    for col in flags[:4]:
        held = [v for v in table[col].tolist() if _held(v)]
        yes = sum(bool(v) for v in held)
        out.print(Text(f"  {col}: {yes} yes, {len(held) - yes} no"))
    shown = swept + [c for c in table if c not in swept and c != "error"
                     and c not in flags][:max(0, 5 - len(swept))] + flags[:1]
    head = Table(*shown, title=f"first {min(n, 8)} of {n} cases", title_justify="left")
    for i in range(min(n, 8)):
        head.add_row(*(format_cell(table[c][i], c) for c in shown))
    out.print(head)
    if out_path is not None:
        out.print(Text(f"the whole table ({n} rows, {len(table)} columns): {out_path}"))
    else:
        out.print(Text("the whole table: --out FILE.parquet|.csv, or --json"))


def _is_flag(column) -> bool:
    """A yes/no column of a sweep's table: it holds a value, and every value it holds is a
    bool. Decided by the dtype where that settles it (a bool array holds only bools, a
    number array none), else value by value."""
    kind = column.dtype.kind
    if kind == "b":
        return len(column) > 0
    if kind in "iufcmM":
        return False
    held = [v for v in column.tolist() if _held(v)]
    return len(held) > 0 and all(isinstance(v, bool) for v in held)
