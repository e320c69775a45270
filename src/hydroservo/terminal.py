"""What the command line prints to the terminal: the rich consoles, the messages (an input
error exits with code 2, "wrote FILE"), the tables of the quick commands (the experiments,
an experiment's settings, a parameter set) and any :class:`hydroservo.tables.Table` laid
out to fit the terminal's width.

It imports typer and rich and nothing of the numerics: ``list``, ``params`` and ``run NAME --help``
print with it and start at once (``docs/cli.md``, "Start-up").
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from .errors import HydroservoError
from .progress import progress_bar

__all__ = ["console", "err_console", "error_text", "experiments_table", "fail", "fit_columns",
           "format_parameter_value", "parameter_summary", "parameter_table", "print_experiment",
           "run_steps", "settings_table", "user_errors", "wrap_phrases", "wrote"]


def console() -> Console:
    """A rich console on stdout (resolved at call time, so test runners can capture it)."""
    return Console(highlight=False)


def err_console() -> Console:
    """A rich console on stderr, for progress and messages."""
    return Console(stderr=True, highlight=False)


# --------------------------------------------------------------------------- messages


def fail(message: str, code: int = 2) -> None:
    """Print ``error: message`` on stderr and exit with ``code``.

    Parameters
    ----------
    message : str
        One paragraph.
    code : int, optional
        The exit code; 2 for input errors.

    Raises
    ------
    typer.Exit
        Always.
    """
    typer.echo(error_text(message), err=True)
    raise typer.Exit(code)


def error_text(message: str, width: int | None = None) -> str:
    """``error: message``, wrapped to the terminal's width when stderr is one (a person
    reads it there); one line otherwise, so a log or a pipe keeps it whole for grep.

    Parameters
    ----------
    message : str
    width : int, optional
        Wrap to this width whatever stderr is (default: the terminal's, if a terminal).

    Returns
    -------
    str
    """
    import shutil
    import sys
    import textwrap

    text = f"error: {message}"
    if width is None:
        if not sys.stderr.isatty():
            return text
        width = shutil.get_terminal_size().columns
    # long words (a path, a number with its unit) stay whole
    return textwrap.fill(text, width=width, subsequent_indent="  ",
                         break_long_words=False, break_on_hyphens=False)


@contextlib.contextmanager
def user_errors() -> Iterator[None]:
    """Turn input errors raised in the block into :func:`fail` (message, exit code 2).

    Every :class:`~hydroservo.errors.HydroservoError`, and an ``OSError`` (an unwritable
    output path, a folder given for a file).

    Yields
    ------
    None
    """
    try:
        yield
    except HydroservoError as exc:
        fail(str(exc))
    except OSError as exc:  # an unwritable output path, a directory given for a file
        fail(f"cannot write or read {exc.filename or 'a file'}: {exc.strerror or exc}")


def wrote(path: Path | str) -> None:
    """Say on stderr that a file was written.

    Parameters
    ----------
    path : Path or str
    """
    typer.echo(f"wrote {path}", err=True)


def run_steps(steps: Sequence[tuple[str, Callable[[], object]]], description: str) -> None:
    """Run labelled steps one after the other under the progress bar, each one's label
    shown while it runs.

    Parameters
    ----------
    steps : sequence of (str, callable)
        Label and the call that does the step.
    description : str
        The bar's label before the first step.
    """
    with progress_bar("step") as bar:
        task = bar.add_task(description, total=len(steps))
        for label, call in steps:
            bar.update(task, description=label)
            call()
            bar.advance(task)


# --------------------------------------------------------------------------- quick tables


def experiments_table(experiments: Sequence[Mapping[str, object]]) -> Table:
    """The experiments, one a row: the name, then the one-line description (cut to fit).

    Parameters
    ----------
    experiments : sequence of dict
        The experiments' ``info`` of the catalogue (``name``, ``description``), at least
        one.

    Returns
    -------
    rich.table.Table
    """
    table = Table("experiment", "what it does (hydroservo list NAME: its settings)",
                  box=None, pad_edge=False, show_edge=False)
    table.columns[0].no_wrap = True
    table.columns[0].min_width = max(len(e["name"]) for e in experiments)
    table.columns[1].no_wrap = True
    table.columns[1].overflow = "ellipsis"
    for e in experiments:
        table.add_row(Text(e["name"], style="bold"), Text(e["description"]))
    return table


def settings_table(entry: dict[str, object]) -> Table:
    """An experiment's settings: name, default, unit and rule, its meaning below.

    Parameters
    ----------
    entry : dict
        A catalogue entry (:func:`hydroservo.experiment_catalogue.find_entry`).

    Returns
    -------
    rich.table.Table
    """
    table = Table("setting", "default", "rule", title=f"settings of {entry['info']['name']}",
                  title_justify="left")
    for setting, default, rule in entry["table"]:
        table.add_row(Text(setting, style="bold"), Text(default), Text(rule))
    return table


def print_experiment(entry: Mapping[str, object], details: bool = False) -> None:
    """Print an experiment's name and description, then its settings (or "no settings").

    Parameters
    ----------
    entry : dict
        A catalogue entry (:func:`hydroservo.experiment_catalogue.find_entry`).
    details : bool, optional
        Also its group, default parameter set and whether the report runs it (``list
        NAME``; ``run NAME --help`` leaves them out).
    """
    exp = entry["info"]
    out = console()
    out.print(Text(f"{exp['name']}: {exp['description']}", style="bold"))
    if details:
        out.print(Text(f"group: {exp['group']}; default parameters: "
                       f"{exp['default_params']}; "
                       f"in report: {'yes' if exp['in_report'] else 'no'}"))
    if entry["table"]:
        out.print(settings_table(entry))
    else:
        out.print("no settings")


def format_parameter_value(value: object) -> str:
    """A parameter's value as ``hydroservo params`` prints it.

    Parameters
    ----------
    value : object
        The value (None: an optional limit that is off).

    Returns
    -------
    str
        ``"none"``, a float to 6 significant digits, else ``str(value)``.

    Examples
    --------
    >>> format_parameter_value(None), format_parameter_value(1 / 3), format_parameter_value(12)
    ('none', '0.333333', '12')
    """
    if value is None:
        return "none"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def parameter_summary(name: str, values: Mapping[str, object],
                      rows: Sequence[Mapping[str, object]],
                      derived: Mapping[str, tuple[str, str]]) -> dict[str, object]:
    """A parameter set as ``hydroservo params --json`` prints it.

    Parameters
    ----------
    name, values, rows, derived
        As :func:`parameter_table`.

    Returns
    -------
    dict
        ``name``; ``parameters`` (``values``); ``units`` and ``descriptions`` of every
        value but the name ("" where a value has none).
    """
    units = {r["name"]: r["unit"] for r in rows}
    units |= {k: u for k, (u, _) in derived.items()}
    docs = {r["name"]: r["doc"] for r in rows}
    docs |= {k: d for k, (_, d) in derived.items()}
    return {"name": name,
            "parameters": values,
            "units": {k: units.get(k, "") for k in values if k != "name"},
            "descriptions": {k: docs.get(k, "") for k in values if k != "name"}}


def parameter_table(name: str, values: Mapping[str, object],
                    rows: Sequence[Mapping[str, object]],
                    derived: Mapping[str, tuple[str, str]]) -> Table:
    """A parameter set: each value with its unit and meaning, by group, the derived last.

    Parameters
    ----------
    name : str
        The set's name, for the title.
    values : mapping
        The set's values (``ParameterSet.to_dict``), derived ones included.
    rows : sequence of dict
        The parameters in order (:func:`hydroservo.params.describe`): ``name``,
        ``group``, ``unit``, ``doc``.
    derived : mapping of str to (str, str)
        The derived quantities: unit and meaning (:data:`hydroservo.params.DERIVED`).

    Returns
    -------
    rich.table.Table
    """
    table = Table("name", "value", "unit", "description", title=f"parameter set {name}")
    group = None
    for row in rows:
        if row["group"] != group:
            group = row["group"]
            table.add_section()
            table.add_row(Text(str(group), style="italic"), "", "", "")
        table.add_row(Text(row["name"], style="bold"), format_parameter_value(values[row["name"]]),
                      Text(row["unit"]), Text(row["doc"]))
    table.add_section()
    table.add_row(Text("derived", style="italic"), "", "", "")
    for key, (unit, doc) in derived.items():
        table.add_row(Text(key, style="bold"), format_parameter_value(values.get(key)),
                      Text(unit), Text(doc))
    return table


# --------------------------------------------------------------------------- wide tables


def _rich_table(table, columns: Sequence[int], narrow: bool = False, width: int = 80
                ) -> Table:
    """Columns ``columns`` of a :class:`hydroservo.tables.Table` as a rich table; narrow:
    its text column wraps into the width the other columns leave."""
    wrapped = [i for i in columns if i in table.wrap]
    # a narrow table's one text column gets what the fixed columns leave of the width
    room = width - 1 - sum(_column_width(table, j, wrapped=j >= table.keys) for j in columns
                           if j not in wrapped) - 3 \
        if narrow and len(wrapped) == 1 else 0
    # a phrase ("moving away,") wider than that: the edge cells' outer padding goes to it,
    # so that the text breaks only after its commas
    tight = 0 < room < max((_longest_phrase(r[i]) for i in wrapped for r in table.rows),
                           default=0)
    room += 2 if tight else 0
    out = Table(title=table.title, title_justify="left", pad_edge=not tight)
    for i in columns:
        unit = table.units[i]
        # Text, not markup: "[lb]" or "[s]" would be read as a style and vanish
        out.add_column(Text(f"{table.columns[i]}\n[{unit}]" if unit else table.columns[i]),
                       justify="left" if i < table.keys or narrow and i in table.wrap
                       else "right",
                       no_wrap=i < table.keys and len(columns) > 2, overflow="fold",
                       # too wide, a text wraps and the other columns keep their width
                       width=_column_width(table, i, wrapped=i >= table.keys) - 3
                       if narrow and i not in table.wrap else None)
    for row in table.rows:
        out.add_row(*(Text(wrap_phrases(row[i], room) if i in wrapped and room > 0 else row[i],
                           style="bold" if i in table.verdicts else "") for i in columns))
    return out


def wrap_phrases(text: str, width: int) -> str:
    """``text`` broken after its commas where it is wider than ``width``, so that a phrase
    ("at rest, in contact") wraps after the comma, not inside "in contact"; rich wraps a
    phrase wider than ``width`` at its words.

    Parameters
    ----------
    text : str
        A cell's text.
    width : int
        The room of its column, characters.

    Returns
    -------
    str
        ``text`` with a newline after each comma where the next phrase would not fit.

    Examples
    --------
    >>> print(wrap_phrases("at rest, in contact", 11))
    at rest,
    in contact
    """
    if len(text) <= width or ", " not in text:
        return text
    phrases = text.split(", ")
    lines = [phrases[0]]
    for phrase in phrases[1:]:
        lines[-1] += ","
        if len(lines[-1]) + 1 + len(phrase) > width:
            lines.append(phrase)
        else:
            lines[-1] += " " + phrase
    return "\n".join(lines)


def _longest_phrase(text: str) -> int:
    """The widest line :func:`wrap_phrases` can give ``text``: a phrase with its comma."""
    phrases = text.split(", ")
    return max(len(p) + (k < len(phrases) - 1) for k, p in enumerate(phrases))


def _column_width(table, i: int, wrapped: bool = True) -> int:
    """Column ``i``'s width in a terminal, padding and rule included: its widest cell (a
    text that may wrap: its longest word) or heading word; unwrapped: its widest cell or
    heading line."""
    cells = [max(map(len, r[i].split()), default=0) if i in table.wrap and wrapped
             else len(r[i]) for r in table.rows] or [0]
    unit = f"[{table.units[i]}]" if table.units[i] else ""  # on a line of its own
    head = f"{table.columns[i]} {unit}".split() if wrapped else [table.columns[i], unit]
    return max(max(cells), max(map(len, head)) if table.columns[i] else 0) + 3


def fit_columns(out: Console, table) -> list[Table]:
    """A wide table split into tables of its columns that fit the terminal, each
    repeating the row's name (as pandas wraps a wide frame).

    A table wider than the terminal gives its one text column the width the other
    columns leave, broken after its commas (:func:`wrap_phrases`); a number or a word is
    never cut (``docs/cli.md``, "Narrow tables").

    Parameters
    ----------
    out : rich.console.Console
        The console the tables go to (its width is the terminal's).
    table : hydroservo.tables.Table
        Formatted cells, units, the row's name columns (``keys``) and the text columns
        that may wrap (``wrap``).

    Returns
    -------
    list of rich.table.Table
        Print them in order.
    """
    keys = list(range(table.keys))
    rest = list(range(table.keys, len(table.columns)))
    width = out.width
    parts: list[list[int]] = []
    current: list[int] = []
    # the row's names do not wrap (_rich_table): their whole heading and cells
    base = sum(_column_width(table, i, wrapped=False) for i in keys) + 1
    for i in rest:
        if current and base + sum(_column_width(table, j) for j in current + [i]) > width:
            parts.append(current)
            current = [i]
        else:
            current.append(i)
    if current or not parts:
        parts.append(current)
    return [_rich_table(table, keys + p, narrow=table.wrap and 1 + sum(
        _column_width(table, i, wrapped=False) for i in keys + p) > width, width=width)
        for p in parts]
