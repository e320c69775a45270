"""An experiment's metrics as tables a person reads: scenarios as rows, metrics as columns,
a unit row, verdict columns, numbers to their meaningful digits, no list or dict in a cell.

The report and the command line draw the same tables. How a multi-scenario result is laid
out is declared on its experiment (:class:`~hydroservo.experiments.layout.TableLayout`);
the metrics themselves stay as the experiments return them.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import SettingError
from .experiments.layout import Matrix, Pivot, Records, TableLayout
from .experiments.registry import ExperimentResult, get
from .files import to_jsonable

__all__ = ["Table", "result_tables", "format_number", "format_cell", "split_unit", "layout_of",
           "metric_label", "WORDS",
           "ZERO_FLOOR", "DIGITS", "rounded"]

#: Below this magnitude (in the unit shown) a value is printed as 0: the solvers' own
#: tolerances are far above it, so such a number (a force of 2.5e-14 lb) is round-off.
ZERO_FLOOR = 1e-9
#: Significant digits the tables and ``summary.json`` keep: the model's parameters are
#: known to three or four digits at best.
DIGITS = 4


def rounded(x: float, digits: int = DIGITS) -> float:
    """``x`` to ``digits`` significant digits, 0 below :data:`ZERO_FLOOR` (non-finite
    values unchanged).

    Examples
    --------
    >>> rounded(22.164973), rounded(2.5e-14), rounded(-1234567.0)
    (22.16, 0.0, -1235000.0)
    """
    if not math.isfinite(x):
        return x
    if abs(x) < ZERO_FLOOR:
        return 0.0
    return float(f"{x:.{digits - 1}e}")


@dataclass
class Table:
    """A table of formatted cells.

    Parameters
    ----------
    title : str
        What the rows are.
    columns : list of str
        Column headings (names without their unit).
    units : list of str
        The unit of each column ("" for none).
    rows : list of list of str
        Formatted cells.
    verdicts : set of int
        Indexes of the columns that answer a question (yes/no, safe/unsafe).
    keys : int
        How many leading columns name the row (the scenario).
    wrap : set of int
        Indexes of the text columns that may wrap onto several lines in a narrow terminal
        (sentences, not numbers).
    codes : list of str
        The code name (metric or field) of each column, "" where none: the report's
        tooltip of a heading.
    row_codes : list of str
        The code name of each row's metric, for a table of one metric a row (the scalar
        metrics): the report's tooltip of its first cell.
    """

    title: str
    columns: list[str]
    units: list[str]
    rows: list[list[str]] = field(default_factory=list)
    verdicts: set[int] = field(default_factory=set)
    keys: int = 1
    wrap: set[int] = field(default_factory=set)
    codes: list[str] = field(default_factory=list)
    row_codes: list[str] = field(default_factory=list)


# --------------------------------------------------------------------------- units

#: Unit suffixes of metric names, longest first, and how they print.
_UNIT_SUFFIXES = (
    ("_lb_in_per_rad", "lb in/rad"), ("_lb_in_s2", "lb in s²"), ("_lb_per_in", "lb/in"),
    ("_rad_s_mA", "rad/(s mA)"), ("_lb_in", "lb in"), ("_in3", "in³"),
    ("_db_per_decade", "dB/decade"), ("_rad_per_lb", "rad/lb"),
    ("_rad_s_lb", "rad/(s lb)"), ("_mA_lb", "mA/lb"),
    ("_lb_rad", "lb/rad"), ("_mA_rad", "mA/rad"), ("_rad_s", "rad/s"), ("_lb_s", "lb/s"),
    ("_in3_s", "in³/s"), ("_rad", "rad"), ("_lb", "lb"), ("_psia", "psi abs"),
    ("_psi", "psi"), ("_hz", "Hz"),
    ("_Hz", "Hz"), ("_mA", "mA"), ("_s", "s"), ("_pct", "%"), ("_db", "dB"),
    ("_lsb", "LSB"), ("_in", "in"), ("_deg", "deg"),
)
#: Names whose suffix does not tell the unit, and their unit.
_UNIT_OF = {"iae_lb_s": "lb s", "optimal_iae_lb_s": "lb s", "set_KC_iae_lb_s": "lb s",
            "TG": "mA s/rad", "PG": "mA/rad", "PF": "mA/psi", "FG": "rad/(s lb)",
            "FG1": "mA/lb", "rate": "rad/s", "update_rates_hz": "updates/s",
            "update_hz": "updates/s", "fg_values": "rad/(s lb)", "fg_requested":
            "rad/(s lb)", "fg_realised": "rad/(s lb)", "rate_requested": "rad/s",
            "rate_realised": "rad/s", "FG1_rule": "mA/lb", "FG_rule": "rad/(s lb)",
            "FG1_stability_limit": "mA/lb", "rule_boundary_fg": "rad/(s lb)",
            "fg_limit_continuous": "rad/(s lb)", "fg_limit_digital": "rad/(s lb)",
            "fg_limit_sampled_linear": "rad/(s lb)", "FG1_on_mA_lb": "mA/lb",
            "fail_s": "s", "period_s": "s", "amplitude_lb": "lb",
            "boundary_fg_per_rate": "rad/(s lb)",
            "update_rate_to_match_analog_hz": "updates/s"}
#: Names that read badly split at their unit: name -> (words, unit).
_NAMED = {"rates_rad_s": ("rate", "rad/s"), "fg_values": ("FG", "rad/(s lb)"),
          "bandwidth_hz_at_95pct_wD": ("bandwidth at 0.95 wD", "Hz"),
          "phase90_hz": ("-90 deg at", "Hz"), "delta_thF_lsb": ("dthF per D/A step", "LSB"),
          "min_damping_9state": ("min damping (9 states)", ""),
          "poles_9state": ("poles (9 states)", "rad/s")}
#: Dict metrics: name -> (key heading, key unit).
DICT_KEYS = {"boundary_fg_per_rate": ("rate", "rad/s")}
_UNIT_OF_PREFIX = {"TG": "mA s/rad", "PG": "mA/rad", "PF": "mA/psi"}


def split_unit(key: str) -> tuple[str, str]:
    """A metric name as (quantity in words, unit).

    Parameters
    ----------
    key : str
        A metric name ending with its unit (``peak_force_lb``).

    Returns
    -------
    name, unit : str

    Examples
    --------
    >>> split_unit("peak_force_lb"), split_unit("rolloff_db_per_decade")
    (('peak force', 'lb'), ('rolloff', 'dB/decade'))
    """
    if key in _NAMED:
        return _NAMED[key]
    if key in _UNIT_OF:
        unit = _UNIT_OF[key]
        for suffix, _ in _UNIT_SUFFIXES:
            if key.endswith(suffix) and len(key) > len(suffix):
                return key[:-len(suffix)].replace("_", " "), unit
        return key.replace("_", " "), unit
    for suffix, unit in _UNIT_SUFFIXES:
        if key.endswith(suffix) and len(key) > len(suffix):
            return key[:-len(suffix)].replace("_", " "), unit
    return key.replace("_", " "), _UNIT_OF_PREFIX.get(key.split("_")[0], "")


#: Words of a code name that a reader would stumble on, and what they read as.
WORDS = {
    "n": "number of", "wn": "natural frequency ωn", "zeta": "damping ratio ζ",
    "phase90": "-90 deg frequency", "rolloff": "roll-off", "iae": "IAE", "fg": "FG",
    "fg1": "FG1", "nofg1": "without FG1", "comrat": "COMRAT", "limitc": "LIMITC",
    "rforce": "RFORCE", "uprate": "UPRATE", "da": "D/A", "dc": "DC", "rk4": "RK4",
    "rel": "relative", "vs": "against", "min": "minimum", "max": "maximum",
    "leadlag": "lead/lag", "nondecreasing": "non-decreasing", "10hz": "10 Hz",
    "coulomb": "Coulomb", "pct": "%", "thF": "θF", "KC": "KC", "pg": "PG", "tg": "TG",
}


def _words(name: str) -> str:
    """A split code name with its abbreviations in words (:data:`WORDS`)."""
    return " ".join(WORDS.get(w, w) for w in name.split(" "))


def metric_label(key: str, labels: Mapping[str, tuple[str, str]] | None = None
                 ) -> tuple[str, str]:
    """How a table heads a metric: (words, unit).

    The experiment's declared label (:attr:`TableLayout.labels`) where it has one, else
    the name split at its unit (:func:`split_unit`) with its abbreviations in words.

    Examples
    --------
    >>> metric_label("dominant_wn_rad_s"), metric_label("n_cases")
    (('dominant natural frequency ωn', 'rad/s'), ('number of cases', ''))
    >>> metric_label("x_lb", {"x_lb": ("the force on x", "lb")})
    ('the force on x', 'lb')
    """
    if labels and key in labels:
        return tuple(labels[key])
    name, unit = split_unit(key)
    return _words(name), unit


# --------------------------------------------------------------------------- cells

_NEVER_WORDS = ("time_to", "_time_s", "period_s", "_at_s")


def format_number(x: float, digits: int = 4) -> str:
    """A number to ``digits`` significant digits, without float noise; 0 below
    :data:`ZERO_FLOOR`.

    Examples
    --------
    >>> format_number(0.009600000000000001), format_number(14297.75), format_number(3.0)
    ('0.0096', '14,300', '3')
    >>> format_number(2.5e-14)
    '0'
    """
    if math.isnan(x):
        return "—"
    if math.isinf(x):
        return "∞" if x > 0 else "-∞"
    if abs(x) < ZERO_FLOOR:
        return "0"
    mag = math.floor(math.log10(abs(x)))
    if 4 <= mag < 9:
        return f"{round(x, digits - 1 - mag):,.0f}"
    if -4 <= mag < 4:
        text = f"{x:.{max(digits - 1 - mag, 0)}f}"
        return text.rstrip("0").rstrip(".") if "." in text else text
    return f"{x:.{digits - 1}e}"


def _complex(re: float, im: float) -> str:
    # a part below the pair's last printed digit is round-off (a double real pole solved
    # as -83.29 - 1.7e-06j): shown to DIGITS digits the pair has no such part
    size = math.hypot(re, im)
    if abs(im) < 10.0 ** -DIGITS * size:
        im = 0.0
    if abs(re) < 10.0 ** -DIGITS * size:
        re = 0.0
    if im == 0:
        return format_number(re)
    return f"{format_number(re)} {'+' if im > 0 else '-'} {format_number(abs(im))}j"


def format_cell(value: object, key: str = "") -> str:
    """A value as a table cell: never a list or dict.

    Parameters
    ----------
    value : object
        A number, bool, string, None, complex or ``[re, im]`` pair.
    key : str, optional
        Its metric name: a missing time (``time_to_*``) reads "never".

    Returns
    -------
    str
    """
    if isinstance(value, np.generic):
        value = value.item()
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "never" if any(w in key for w in _NEVER_WORDS) else "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return format_number(value)
    if isinstance(value, complex):
        return _complex(value.real, value.imag)
    if isinstance(value, str):
        return value
    value = to_jsonable(value)
    if isinstance(value, list) and len(value) == 2 and all(
            isinstance(v, int | float) for v in value) and ("pole" in key or "zero" in key):
        return _complex(float(value[0]), float(value[1]))
    if isinstance(value, list) and len(value) == 2 and "range" in key:
        return f"{format_cell(value[0], key)} to {format_cell(value[1], key)}"
    if isinstance(value, list):
        return ", ".join(format_cell(v, key) for v in value)
    if isinstance(value, dict):
        return "; ".join(f"{k} {format_cell(v, k)}" for k, v in value.items())
    return str(value)


# --------------------------------------------------------------------------- layout


#: Lists that label a matrix axis beside its values: axis -> (list, words).
AXIS_COMPANIONS = {"rates_rad_s": ("comrat_words", "COMRAT"), "fg_values": ("fg_shifts",
                                                                           "shift")}


def _heading(key: str, labels: Mapping[str, tuple[str, str]] | None = None
             ) -> tuple[str, str]:
    return metric_label(key, labels)


def _pivot_table(pivot: Pivot, metrics: dict, traces: Sequence[str],
                 labels: Mapping[str, tuple[str, str]] | None = None
                 ) -> tuple[Table | None, set[str]]:
    scenarios = list(pivot.scenarios if pivot.scenarios is not None else traces)
    by_len = sorted(scenarios, key=len, reverse=True)
    cells: dict[str, dict[str, object]] = {}
    used: set[str] = set()
    for key, value in metrics.items():
        for s in by_len:
            if pivot.where == "suffix" and key.endswith("_" + s):
                base = key[:-len(s) - 1]
            elif pivot.where == "prefix" and key.startswith(s + "_"):
                base = key[len(s) + 1:]
            else:
                continue
            cells.setdefault(base, {})[s] = value
            used.add(key)
            break
    if pivot.bare is not None:
        scenarios = [pivot.bare, *scenarios]
        for base in list(cells):
            if base in metrics:
                cells[base][pivot.bare] = metrics[base]
                used.add(base)
    # a base named for one scenario only is a scalar of its own, not a column
    for base in [b for b, v in cells.items() if len(v) < 2]:
        for s in cells.pop(base):
            used.discard(base if s == pivot.bare else
                         f"{base}_{s}" if pivot.where == "suffix" else f"{s}_{base}")
    if not cells:
        return None, set()
    bases = list(cells)
    if pivot.verdict and pivot.verdict[0] in bases:
        bases.remove(pivot.verdict[0])
        bases.insert(0, pivot.verdict[0])
    head = list(pivot.heading)
    units = [""] * len(head)
    verdicts = set()
    for k, base in enumerate(bases):
        name, unit = _heading(base, labels)
        if pivot.verdict and base == pivot.verdict[0]:
            name = f"verdict ({name.replace('below', 'below the')})"
        head.append(name)
        units.append(unit)
        if all(isinstance(v, bool) for v in cells[base].values()):
            verdicts.add(len(pivot.heading) + k)
    numbers = _numbers(metrics)  # a label's {metric} (the pressure limit it ran with)
    rows = []
    for s in scenarios:
        if not any(s in cells[b] for b in bases):
            continue
        label = [_filled(pivot.labels.get(part, part), numbers) or part
                 for part in (s.split("_") if pivot.split else [s])]
        row = label
        for base in bases:
            value = cells[base].get(s)
            if pivot.verdict and base == pivot.verdict[0] and isinstance(value, bool):
                row.append(pivot.verdict[1] if value else pivot.verdict[2])
            else:
                row.append(format_cell(value, base) if s in cells[base] else "—")
        rows.append(row)
    codes = [""] * len(pivot.heading) + bases
    return (Table("by scenario", head, units, rows, verdicts, len(pivot.heading),
                  codes=codes), used)


def _poleish(key: str) -> bool:
    return "pole" in key or "zero" in key


def _is_list(v) -> bool:
    return isinstance(v, list | tuple | np.ndarray)


def _list_tables(index: str | None, metrics: dict, skip: set[str],
                 labels: Mapping[str, tuple[str, str]] | None = None
                 ) -> tuple[list[Table], set[str]]:
    lists = {k: to_jsonable(v) for k, v in metrics.items()
             if k not in skip and _is_list(v) and len(v) > 1 and "range" not in k
             and not all(isinstance(x, dict) for x in v)
             and not any(_is_list(x) and not (len(x) == 2 and _poleish(k)) for x in v)}
    groups: dict[int, list[str]] = {}
    for k, v in lists.items():
        groups.setdefault(len(v), []).append(k)
    tables, used = [], set()
    for n, keys in groups.items():
        if index in keys:
            keys = [index, *(k for k in keys if k != index)]
            head, units, rows_key = [], [], []
        else:
            head, units, rows_key = ["#"], [""], [str(i + 1) for i in range(n)]
        for k in keys:
            name, unit = _heading(k, labels)
            head.append(name)
            units.append("rad/s" if "pole" in k and not unit else unit)
        verdicts = {i + len(rows_key and [1]) for i, k in enumerate(keys)
                    if all(isinstance(x, bool) for x in lists[k])}
        rows = []
        for i in range(n):
            row = [rows_key[i]] if rows_key else []
            row += [format_cell(lists[k][i], k) for k in keys]
            rows.append(row)
        title = (f"against {_heading(index, labels)[0]}" if index in keys else
                 ", ".join(_heading(k, labels)[0] for k in keys))
        codes = ([] if index in keys else [""]) + list(keys)
        tables.append(Table(title, head, units, rows, verdicts, 1, codes=codes))
        used |= set(keys)
    return tables, used


def _record_tables(layouts: Mapping[str, Records], metrics: dict, skip: set[str],
                   parameters: Mapping | None = None,
                   labels: Mapping[str, tuple[str, str]] | None = None
                   ) -> tuple[list[Table], set[str]]:
    tables, used = [], set()
    for key, value in metrics.items():
        if key in skip:
            continue
        value = to_jsonable(value)
        if isinstance(value, list) and value and all(isinstance(x, dict) for x in value):
            tables += _records_as_tables(_heading(key, labels)[0], value,
                                         layouts.get(key, Records()), parameters, labels)
            used.add(key)
        elif isinstance(value, dict) and value:
            name, unit = _heading(key, labels)
            kname, kunit = DICT_KEYS.get(key, ("key", ""))
            rows = [[format_cell(_number_or_text(k)), format_cell(v, key)]
                    for k, v in value.items()]
            tables.append(Table(name, [kname, name], [kunit, unit], rows, codes=["", key]))
            used.add(key)
    return tables, used


def _records_as_tables(name: str, records: list[dict], layout: Records,
                       parameters: Mapping | None = None,
                       labels: Mapping[str, tuple[str, str]] | None = None) -> list[Table]:
    """A list of records as tables: one per combination of the ``by`` fields' values; a
    field heads its column as the records declare it, else as the experiment labels the
    metric of that name (one vocabulary for a section)."""
    groups: dict[tuple, list[dict]] = {}
    for row in records:
        groups.setdefault(tuple(row.get(f) for f in layout.by), []).append(row)
    tables = []
    for group, rows in groups.items():
        fields = list(dict.fromkeys(c for row in rows for c in row if c not in layout.by))
        keys = [f for f in layout.keys if f in fields]
        cols = keys + [c for c in fields if c not in keys]
        head, units = zip(*(layout.headings.get(c) or _heading(c, labels) for c in cols),
                          strict=True)
        cells = [[_label(layout, c, row.get(c)) for c in cols] for row in rows]
        verdicts = {i for i, c in enumerate(cols) if i >= len(keys)
                    and c not in layout.facts
                    and all(isinstance(row.get(c), bool) for row in rows)}
        wrap = {i for i, c in enumerate(cols) if c in layout.wrap}
        title = ", ".join(_label(layout, f, v, named=True, parameters=parameters)
                          for f, v in zip(layout.by, group, strict=True)) or name
        title = _said_once(title, cells, wrap)
        tables.append(Table(title, list(head), list(units), cells, verdicts,
                            max(len(keys), 1), wrap, codes=list(cols)))
    return tables


def _label(layout: Records, key: str, value: object, named: bool = False,
           parameters: Mapping | None = None) -> str:
    """A field's value in words: its label (its ``{parameter}`` filled in), else its cell
    (after its name, in a title)."""
    words = layout.labels.get(key)
    if words is not None and isinstance(value, str | bool | int | float) and value in words:
        return _filled(words[value], _numbers(parameters or {}))
    if value is None and not layout.never:
        return "—"
    return f"{key} {format_cell(value, key)}" if named else format_cell(value, key)


def _numbers(values: Mapping) -> dict[str, str]:
    """The numbers among ``values`` (parameters or metrics), as their cells show them."""
    return {k: format_cell(v, k) for k, v in values.items()
            if isinstance(v, int | float) and not isinstance(v, bool)}


def _filled(words: str, numbers: Mapping[str, str]) -> str:
    """``words`` with each ``{name}`` replaced by its number; without that number (a result
    run outside the CLI), the words less the value and its unit."""
    if "{" not in words:
        return words
    try:
        return words.format_map(numbers)
    except KeyError:
        return re.sub(r"\s*\{\w+\}(\s+\w+)?", "", words).strip()


#: A parenthesis of fewer words stays in its cells: ``(thesis)`` is a tag, not an
#: explanation, and lifted to the title it would read "pair: thesis".
EXPLANATION_WORDS = 4


def _said_once(title: str, cells: list[list[str]], wrap: set[int]) -> str:
    """A parenthesis of :data:`EXPLANATION_WORDS` words or more that ends two or more
    cells of a text column alike is said once, in the title (``cavitation (a chamber
    pressure fell below vacuum, ...)``)."""
    for i in sorted(wrap):
        endings: dict[str, int] = {}
        for row in cells:
            if row[i].endswith(")") and " (" in row[i]:
                said = row[i][row[i].rindex(" ("):]
                if len(said.split()) < EXPLANATION_WORDS:
                    continue
                endings[said] = endings.get(said, 0) + 1
        for said, n in endings.items():
            if n < 2:
                continue
            head = next(row[i][:-len(said)] for row in cells if row[i].endswith(said))
            word = head.split()[-1] if head.split() else ""
            for row in cells:
                if row[i].endswith(said):
                    row[i] = row[i][:-len(said)]
            title += f"; {word}: {said[2:-1]}" if word else f"; {said[2:-1]}"
    return title


def _number_or_text(text: str) -> object:
    try:
        return float(text)
    except ValueError:
        return text


def _matrix_tables(spec: Matrix | None, metrics: dict,
                   labels: Mapping[str, tuple[str, str]] | None = None
                   ) -> tuple[list[Table], set[str]]:
    if spec is None:
        return [], set()
    keys, row_axis, col_axis = spec.metrics, spec.rows, spec.columns
    if row_axis not in metrics or col_axis not in metrics:
        return [], set()
    rows_v, cols_v = list(metrics[row_axis]), list(metrics[col_axis])
    rname, runit = _heading(row_axis, labels)
    cname, cunit = _heading(col_axis, labels)
    tables, used = [], {row_axis, col_axis}

    def labelled(axis, values):
        comp, word = AXIS_COMPANIONS.get(axis, (None, ""))
        extra = metrics.get(comp)
        if comp is None or extra is None or len(extra) != len(values):
            return [format_cell(v) for v in values]
        used.add(comp)
        return [f"{format_cell(v)} ({word} {format_cell(e)})"
                for v, e in zip(values, extra, strict=True)]

    row_labels, col_labels = labelled(row_axis, rows_v), labelled(col_axis, cols_v)
    for key in keys:
        if key not in metrics:
            continue
        grid = to_jsonable(metrics[key])
        name, unit = _heading(key, labels)
        head = [f"{rname} \\ {cname}"] + col_labels
        units = [f"{runit} \\ {cunit}"] + [unit] * len(cols_v)
        rows = [[row_labels[i]] + [format_cell(v, key) for v in grid[i]]
                for i in range(len(rows_v))]
        tables.append(Table(f"{name} by {rname} and {cname}", head, units, rows))
        used.add(key)
    return tables, used


def layout_of(experiment: str) -> TableLayout:
    """The table layout its declaration gives an experiment (the default for a name that
    is not registered: a result read back from a file of another version)."""
    try:
        return get(experiment).table
    except SettingError:
        return TableLayout()


def result_tables(result: ExperimentResult, layout: TableLayout | None = None
                  ) -> list[Table]:
    """The tables of a result: the scalar metrics first, then each family of scenarios.

    Parameters
    ----------
    result : ExperimentResult
    layout : TableLayout, optional
        How its metrics lay out (default: as its experiment declares, :func:`layout_of`).

    Returns
    -------
    list of Table
        The first holds the scalar metrics (metric, value, unit); then, by the
        experiment's :class:`~hydroservo.experiments.layout.TableLayout`, the per-scenario
        table (its pivot), the matrices, the lists of records and the swept lists side by
        side (its index first).
    """
    if layout is None:
        layout = layout_of(result.experiment)
    metrics = dict(result.metrics)
    used: set[str] = set()
    tables: list[Table] = []
    if layout.pivot is not None:
        table, taken = _pivot_table(layout.pivot, metrics, list(result.traces),
                                    layout.labels)
        if table is not None:
            tables.append(table)
            used |= taken
    matrix, taken = _matrix_tables(layout.matrix, metrics, layout.labels)
    tables += matrix
    used |= taken
    records, taken = _record_tables(layout.records, metrics, used, result.parameters,
                                    layout.labels)
    tables += records
    used |= taken
    lists, taken = _list_tables(layout.index, metrics, used, layout.labels)
    tables += lists
    used |= taken
    scalar_rows, row_codes = [], []
    for key, value in metrics.items():
        if key in used:
            continue
        value = to_jsonable(value)
        if _is_list(value) and value and all(_is_list(x) and len(x) == 2 for x in value):
            cell = ", ".join(format_cell(x, "pole") for x in value)
        elif _is_list(value):
            cell = ", ".join(format_cell(x, key) for x in value)
        else:
            cell = format_cell(value, key)
        name, unit = _heading(key, layout.labels)
        # the metric in words; its code name (the key of --json) is the row's code
        scalar_rows.append([name, cell, "rad/s" if "pole" in key and not unit else unit])
        row_codes.append(key)
    if scalar_rows:
        tables.insert(0, Table("metrics", ["metric", "value", "unit"], ["", "", ""],
                               scalar_rows, wrap={1}, row_codes=row_codes))
    return tables
