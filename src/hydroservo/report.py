"""The report: every experiment run and written to one HTML page, its figures beside it.

More in ``docs/report.md``.
"""

from __future__ import annotations

import datetime as _dt
import html
import io as _io
import json
import math
import os
import re
import traceback
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from rich.markup import escape

from .analysis.poles import pole_text
from .catalog import BUILTIN_SETS, load_parameters
from .comparison import Comparison, compare, side_by_side
from .design.rules import CONTACT_DAMPING_MARGIN, contact_margin
from .errors import HydroservoError, SettingError
from .experiments import (
    Experiment,
    ExperimentResult,
    captions_for,
    experiments,
    figures_for,
    get,
    run_experiment,
)
from .experiments.evidence import EVIDENCE_KINDS
from .experiments.popeye import GROUP as POPEYE_GROUP
from .experiments.popeye import TABLE_2_1
from .files import dumps_json, to_jsonable, write_atomic
from .params import DERIVED, NOMINAL, apply_values, describe
from .progress import progress_bar
from .tables import DIGITS, ZERO_FLOOR, Table, format_number, result_tables, rounded
from .thesis import GLOSSARY, parameter_source
from .version import __version__

__all__ = ["ExperimentFailure", "Section", "BuiltReport", "run_report", "build_report",
           "failures", "format_value", "summary_row", "DEFAULT_TITLE", "EVIDENCE_HEADINGS"]

DEFAULT_TITLE = "hydroservo report"



@dataclass
class ExperimentFailure:
    """An experiment that raised instead of returning a result.

    Parameters
    ----------
    experiment : str
        Its name.
    error : str
        The error message.
    error_type : str
        The exception's class name.
    traceback : str or None
        The traceback, for errors that are not :class:`HydroservoError` (bugs); None for
        input errors, whose message says it all.
    description, group : str
        From the experiment, for the report.
    """

    experiment: str
    error: str
    error_type: str
    traceback: str | None = None
    description: str = ""
    group: str = ""

    @classmethod
    def from_exception(cls, experiment: Experiment, exc: BaseException) -> ExperimentFailure:
        """The failure of ``experiment`` with ``exc``.

        Parameters
        ----------
        experiment : Experiment
        exc : BaseException

        Returns
        -------
        ExperimentFailure
        """
        tb = None if isinstance(exc, HydroservoError) else "".join(
            traceback.format_exception(type(exc), exc, exc.__traceback__))
        return cls(experiment.name, str(exc) or type(exc).__name__, type(exc).__name__, tb,
                   experiment.description, experiment.group)


@dataclass(frozen=True)
class Section:
    """An extra section of the report, after the experiments.

    Parameters
    ----------
    title : str
        Its heading (plain text).
    html : str
        Its body, HTML (self-contained: inline images only).
    """

    title: str
    html: str


@dataclass
class BuiltReport:
    """What :func:`build_report` wrote.

    Parameters
    ----------
    path : Path
        The HTML file.
    failed : list of str
        Experiments that failed to run or to plot (shown as errors in the page).
    summary : Path or None
        ``summary.json`` beside the page: the comparison rows.
    """

    path: Path
    failed: list[str] = field(default_factory=list)
    summary: Path | None = None


# --------------------------------------------------------------------------- running


def run_report(names: Sequence[str] | None = None, params: object = None,
               progress: bool = True) -> list[ExperimentResult | ExperimentFailure]:
    """Run the report's experiments; a failing experiment is recorded and the run goes on.

    Parameters
    ----------
    names : sequence of str, optional
        The experiments to run, in this order; default every registered experiment with
        ``in_report``, in registration order.
    params : str, PathLike or ParameterSet, optional
        One parameter set for all (name, TOML file or set); default each experiment's
        ``default_params``.
    progress : bool, optional
        Show a rich progress bar (with rate and ETA) on stderr.

    Returns
    -------
    list of ExperimentResult or ExperimentFailure
        In the order run.

    Raises
    ------
    SettingError
        On an unknown experiment name (before anything runs).
    ParameterError
        On a bad parameter set (before anything runs).
    """
    selected = [get(n) for n in names] if names else [e for e in experiments() if e.in_report]
    pset = None if params is None else load_parameters(params)
    results: list[ExperimentResult | ExperimentFailure] = []

    def run_one(exp: Experiment) -> ExperimentResult | ExperimentFailure:
        try:
            return run_experiment(exp.name, pset)
        except Exception as exc:  # the report shows it and goes on
            return ExperimentFailure.from_exception(exp, exc)

    if not progress:
        return [run_one(exp) for exp in selected]

    with progress_bar("exp") as bar:
        task = bar.add_task("experiments", total=len(selected))
        for exp in selected:
            bar.update(task, description=exp.name)
            outcome = run_one(exp)
            if isinstance(outcome, ExperimentFailure):
                bar.console.print(f"[red]failed[/red] {escape(exp.name)}: "
                                  f"{escape(outcome.error)}")
            results.append(outcome)
            bar.advance(task)
        bar.update(task, description="done")
    return results


# --------------------------------------------------------------------------- formatting


def _is_number(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _is_pair_list(value) -> bool:
    return isinstance(value, list) and bool(value) and all(
        isinstance(p, list) and len(p) == 2 and all(_is_number(x) or x is None for x in p)
        for p in value)


def _fmt_float(x: float) -> str:
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.4g}"


def _fmt_complex(re: float | None, im: float | None) -> str:
    if re is None or im is None:
        return "—"
    if im == 0:
        return _fmt_float(re)
    return f"{_fmt_float(re)}{'+' if im > 0 else '-'}{_fmt_float(abs(im))}j"


def format_value(value: object) -> str:
    """A metric or setting value as the report prints it.

    Parameters
    ----------
    value : object
        A number, bool, string, None, complex, a list of ``[re, im]`` pairs (poles), a
        list of numbers, or anything :func:`hydroservo.files.to_jsonable` accepts.

    Returns
    -------
    str
        Floats to 4 significant digits, complex values and pole lists as ``a+bj``,
        None as a dash.

    Examples
    --------
    >>> format_value(3.14159), format_value([[-1.5, 2.0], [-1.5, -2.0], [-40.0, 0.0]])
    ('3.142', '-1.5+2j, -1.5-2j, -40')
    """
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, complex):
        return _fmt_complex(value.real, value.imag)
    if _is_number(value):
        return str(value) if isinstance(value, int) else _fmt_float(float(value))
    if isinstance(value, str):
        return value
    value = to_jsonable(value)
    if _is_pair_list(value):
        return ", ".join(_fmt_complex(re, im) for re, im in value)
    if isinstance(value, list) and all(_is_number(x) or x is None for x in value):
        return "[" + ", ".join(format_value(x) for x in value) + "]"
    if _is_number(value) or value is None or isinstance(value, bool | str):
        return format_value(value)
    return json.dumps(value)


# --------------------------------------------------------------------------- HTML

_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 2em auto;
       max-width: 84em; padding: 0 1em; color: #222; line-height: 1.4; }
h1 { border-bottom: 2px solid #345; padding-bottom: .2em; }
h2 { border-bottom: 1px solid #aaa; margin-top: 2em; }
h3 { margin-bottom: .2em; }
article { margin: 1.5em 0 2.5em; }
table { border-collapse: collapse; margin: .5em 0 1em; font-size: .92em; }
th, td { border: 1px solid #ccc; padding: .2em .6em; text-align: left; vertical-align: top; }
th { background: #eef2f5; }
td.num { font-family: ui-monospace, monospace; white-space: nowrap; }
td.diff { font-weight: bold; background: #fff8e0; }
.meta, .desc { color: #555; }
.error { color: #a00; background: #fff0f0; border-left: 4px solid #a00; padding: .4em .8em;
         white-space: pre-wrap; font-family: ui-monospace, monospace; }
.failed h3 { color: #a00; }
figure { margin: 1em 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
nav ul { columns: 2; }
pre { font-size: .85em; overflow-x: auto; }
.wide { overflow-x: auto; max-width: 100%; }
td.key { white-space: nowrap; }
td.source { font-size: .85em; color: #333; min-width: 16em; }
td.source .other { color: #555; }
table.params td:nth-child(3) { max-width: 14em; font-size: .9em; }
tr.units th { background: #f6f8fa; font-weight: normal; font-style: italic; color: #555; }
td.agrees { background: #e8f5e9; color: #1b5e20; font-weight: bold; }
td.differs { background: #fff3e0; color: #bf360c; font-weight: bold; }
td.neutral { color: #555; font-style: italic; }
td.verdict { font-weight: bold; }
td.no, td.UNSAFE { color: #b71c1c; }
figcaption { font-size: .92em; color: #333; margin-top: .3em; max-width: 60em; }
.arith li { margin-bottom: .4em; }
.lead { font-size: 1.05em; }
p.verdict { border-left: 4px solid #345; padding: .3em .8em; background: #f4f6f8; }
dl { display: grid; grid-template-columns: max-content 1fr; gap: .2em 1em; }
dt { font-weight: bold; font-family: ui-monospace, monospace; }
dd { margin: 0; }
a.back { font-size: .6em; font-weight: normal; margin-left: .8em; color: #567; }
p.ran { color: #444; font-size: .95em; }
span.tol { font-size: .85em; font-weight: normal; color: #555; }
@media (max-width: 900px) {
  nav ul { columns: 1; }
  #summary table { min-width: 0; font-size: .8em; }
  #summary td.num { white-space: normal; }
  #summary td:last-child, #summary td:nth-child(4) { overflow-wrap: anywhere; }
  th, td { padding: .15em .35em; }
  body { padding: 0 .5em; }
}
#summary table { font-size: .84em; width: 100%; min-width: 60em; }
table caption { text-align: left; font-style: italic; color: #444; padding: .2em 0; }
"""


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)


def _anchor(name: str) -> str:
    return "exp-" + "".join(c if c.isalnum() or c in "-_" else "-" for c in name)


def _table(header: Sequence[str], rows: Sequence[Sequence[str]], numeric: Sequence[int] = ()
           ) -> str:
    out = ["<table><thead><tr>", *(f"<th>{_e(h)}</th>" for h in header), "</tr></thead><tbody>"]
    for row in rows:
        cells = (_cell(c) if i in numeric else f"<td>{_e(c)}</td>" for i, c in enumerate(row))
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


#: A cell that is a number (as :func:`~hydroservo.tables.format_cell` writes one: digits,
#: thousands commas, an exponent, a complex pair, a range, infinity, or the dash of none):
#: set in the number font; words (yes, no, safe, never, at rest) are not.
_NUMBER_CELL = re.compile(r"^(?=.*[0-9∞—])[-+0-9.,e∞j —%]+(?: to [-+0-9.,e∞j —%]+)?$")


def _cell(text: str, css: str = "") -> str:
    """A table cell: a number in the number font (class ``num``), words in the text's."""
    classes = " ".join(c for c in (css, "num" if _NUMBER_CELL.match(text) else "") if c)
    return f'<td class="{classes}">{_e(text)}</td>' if classes else f"<td>{_e(text)}</td>"


#: The most characters of a result table's row in one piece on the page (about what an
#: 800 px window shows): a wider table is cut into tables of its columns that each repeat
#: the row's keys (collision-safety has fifteen columns: scrolled sideways, the ones on
#: the right were never seen).
MAX_ROW_CHARS = 88


def _column_chars(table: Table, i: int) -> int:
    """A column's width in characters: its widest cell, heading word or unit, padded."""
    words = [w for w in table.columns[i].split()] or [""]
    cells = [len(row[i]) for row in table.rows if i < len(row)]
    return max([*cells, *map(len, words), len(table.units[i]) if i < len(table.units)
                else 0]) + 3


def _result_table(table: Table) -> str:
    """A result table: a heading row (the code name as its tooltip), a unit row, verdict
    cells marked; cut into pieces of at most :data:`MAX_ROW_CHARS` that repeat its keys."""
    keys = list(range(min(table.keys, len(table.columns))))
    rest = [i for i in range(len(table.columns)) if i not in keys]
    if len(table.columns) <= 4:  # a metric, its value, its unit: wrapped, never cut
        return _table_piece(table, keys + rest, 1, 1)
    budget = max(MAX_ROW_CHARS - sum(_column_chars(table, i) for i in keys), 20)
    pieces: list[list[int]] = [[]]
    used = 0
    for i in rest:
        width = _column_chars(table, i)
        if pieces[-1] and used + width > budget:
            pieces.append([])
            used = 0
        pieces[-1].append(i)
        used += width
    return "".join(_table_piece(table, keys + cols, part, len(pieces))
                   for part, cols in enumerate(pieces, 1))


def _table_piece(table: Table, cols: list[int], part: int, parts: int) -> str:
    codes = table.codes or [""] * len(table.columns)

    def th(i: int, text: str) -> str:
        code = codes[i] if i < len(codes) else ""
        return (f'<th title="{_e(code)}">{_e(text)}</th>' if code and code != text
                else f"<th>{_e(text)}</th>")

    title = table.title + (f" ({part} of {parts})" if parts > 1 else "")
    out = [f'<div class="wide"><table><caption>{_e(title)}</caption><thead><tr>',
           *(th(i, table.columns[i]) for i in cols), "</tr>"]
    if any(table.units):
        out += ['<tr class="units">', *(f"<th>{_e(table.units[i])}</th>" for i in cols),
                "</tr>"]
    out.append("</thead><tbody>")
    for r, row in enumerate(table.rows):
        cells = []
        for i in cols:
            c = row[i]
            if i in table.verdicts:
                cells.append(f'<td class="verdict {_e(c)}">{_e(c)}</td>')
            elif i < table.keys:  # the row's name, on one line; its code name as tooltip
                code = table.row_codes[r] if i == 0 and r < len(table.row_codes) else ""
                tip = f' title="{_e(code)}"' if code else ""
                cells.append(f'<td class="key"{tip}>{_e(c)}</td>')
            else:
                cells.append(_cell(c))
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table></div>")
    return "".join(out)


def _summary_value(value: object) -> str:
    if value is None:
        return "not run"
    if isinstance(value, complex):
        return pole_text(value)
    if isinstance(value, float):
        return format_number(value)
    return str(value)


def _value_cell(value: object, unit: str) -> str:
    """A summary value with its unit (a number in the number font, words as words)."""
    text = _summary_value(value)
    if unit and isinstance(value, int | float | complex) and not isinstance(value, bool):
        text = f"{text} {unit}"
    return _cell(text) if not _NUMBER_CELL.match(_summary_value(value)) else \
        f'<td class="num">{_e(text)}</td>'


def _json_number(value: object) -> object:
    """A summary value for ``summary.json``: a number rounded (:func:`rounded`), a complex
    one as ``[re, im]``, words unchanged."""
    if isinstance(value, complex):
        return [rounded(value.real), rounded(value.imag)]
    if isinstance(value, float):
        return rounded(value)
    return value


def _counts(rows: Sequence[Comparison]) -> str:
    counts: dict[str, int] = {}
    for r in rows:
        counts[r.verdict] = counts.get(r.verdict, 0) + 1
    return ", ".join(f"{n} {v}" for v, n in counts.items())


#: The headings of the summary's parts, by kind of evidence (in EVIDENCE_KINDS' order).
EVIDENCE_HEADINGS = {
    "rig": "The rig: observations the model predicts",
    "thesis-arithmetic": "The thesis's own numbers, recomputed",
    "fitted": "Checked on the runs the set was fitted to",
    "input": "Inputs read back",
    "qualitative": "Statements and curves",
}


def _short(quantity: str) -> str:
    """A rig row's quantity as the verdict sentence names it: without its "rig: " or
    its measurement's prefix."""
    if quantity.startswith("rig: "):
        return quantity[len("rig: "):]
    return quantity.rsplit(": ", 1)[-1]


def _rig_sentence(rows: Sequence[Comparison]) -> str:
    """One sentence of verdict on the rig rows (the evidence that can refute the model):
    how many it predicts, and what each difference is."""
    ran = [r for r in rows if r.verdict in ("agrees", "differs")]
    if not ran:
        return "No rig observation was compared in this report."
    agree = sum(r.verdict == "agrees" for r in ran)
    if agree == len(ran):
        return (f"Verdict on the rig: the model predicts all {len(ran)} compared rig "
                "observations within tolerance.")
    unit = {r.quantity: f" {r.unit}" if r.unit else "" for r in ran}
    differ = "; ".join(
        f"{_short(r.quantity)} {_summary_value(r.model)}{unit[r.quantity]} (rig: "
        f"{_summary_value(r.thesis)}{unit[r.quantity]})" for r in ran if r.verdict == "differs")
    return (f"Verdict on the rig: the model predicts {agree or 'none'} of the {len(ran)} "
            f"compared rig observations within tolerance. It differs on {differ}.")


def _summary_section(rows: Sequence[Comparison], ran: set[str]) -> str:
    """The comparison with the thesis, by kind of evidence, the rig first: each part's
    table and counts, then the thesis's arithmetic."""
    by_kind = {k: [r for r in rows if r.evidence == k] for k in EVIDENCE_KINDS}
    said = "; ".join(f"{EVIDENCE_HEADINGS[k].split(':')[0].lower()}: {len(v)}"
                     for k, v in by_kind.items() if v)
    out = [f'<section id="summary"><h2>The model against the thesis{_BACK}</h2>',
           f'<p class="lead verdict">{_e(_rig_sentence(by_kind["rig"]))}</p>'
           f"<p>{len(rows)} quantities the thesis and its rig report, beside what hydroservo "
           f"computes from the parameters, sorted by the kind of evidence they are "
           f"({_e(said)}). The thesis's values are a comparison, never a target. "
           "Tolerance: ±2 % for a number the thesis computed and printed, ±5 % for one read "
           "off a plot or an oscilloscope, or as stated. The same rows are in "
           '<a href="summary.json">summary.json</a>.</p>']
    for kind, part in by_kind.items():
        if not part:
            continue
        out += [f'<h3 id="evidence-{kind}">{_e(EVIDENCE_HEADINGS[kind])}</h3>',
                f"<p>{_e(EVIDENCE_KINDS[kind][0].upper() + EVIDENCE_KINDS[kind][1:])}: "
                f"{len(part)} rows, {_e(_counts(part))}.</p>",
                _rows_table(part, rows, ran)]
    arith = [(i, r) for i, r in enumerate(rows) if r.arithmetic]
    if arith:
        out.append("<h3>Where the thesis's own arithmetic explains a difference</h3>"
                   '<ul class="arith">')
        out += [f'<li id="arith-{i}"><b>{_e(r.quantity)}</b>: {_e(r.arithmetic)}.</li>'
                for i, r in arith]
        out.append("</ul>")
    return "".join(out) + "</section>"


def _rows_table(part: Sequence[Comparison], rows: Sequence[Comparison], ran: set[str]
                ) -> str:
    """The summary's rows ``part`` as a table (``rows``: the whole summary, whose index
    names a row's arithmetic)."""
    # its own sideways-scrolling box; the unit beside each value and the tolerance under
    # the verdict: nine columns did not fit an 800 px window
    out = ['<div class="wide"><table class="summary"><thead><tr>',
           *(f"<th>{h}</th>" for h in ("quantity", "thesis", "hydroservo", "deviation",
                                       "verdict (tolerance)", "reason", "section")),
           "</tr></thead><tbody>"]
    for r in part:
        # a deviation below its printed digits is 0 (36.0 against 36 printed -1.9e-14 %)
        dev = "—" if r.deviation is None else "0 %" if abs(r.deviation) < 5e-3 else \
            f"{r.deviation:+.2g} %" if abs(r.deviation) < 10 else f"{r.deviation:+.0f} %"
        css = {"agrees": "agrees", "differs": "differs"}.get(r.verdict, "neutral")
        link = (f'<a href="#{_anchor(r.section)}">{_e(r.section)}</a>'
                if r.section in ran else _e(r.section))
        if r.arithmetic and r in rows:
            link += f' · <a href="#arith-{rows.index(r)}">arithmetic</a>'
        tol = "" if r.tolerance in ("—", "") else \
            f'<br><span class="tol">{_e(r.tolerance)}</span>'
        out.append(f"<tr><td>{_e(r.quantity)}</td>{_value_cell(r.thesis, r.unit)}"
                   f"{_value_cell(r.model, r.unit)}"
                   f'{_cell(dev)}<td class="{css}">{_e(r.verdict)}{tol}</td>'
                   f"<td>{_e(r.reason)}</td><td>{link}</td></tr>")
    out.append("</tbody></table></div>")
    return "".join(out)


def _table_2_1_section(rows: Sequence[Comparison], ran: set[str]) -> str:
    """The head of the POPEYE section: Table 2-1 beside the arm's model, the summary's
    rows of it gathered from their evidence kinds."""
    part = [r for r in rows if r.quantity.startswith(TABLE_2_1)]
    if not part:
        return ""
    met = sum(r.verdict == "agrees" for r in part)
    missed = sum(r.verdict == "differs" for r in part)
    return ("<h3>Table 2-1 beside the model</h3><p>The arm's goals and specification "
            "(the thesis's Table 2-1) beside what the model's arm computes: "
            f"{met} met or matched, {missed} missed, {len(part) - met - missed} not "
            "computed here. The goals are statements of a design the thesis never built "
            "(in the summary among the statements); the weight, the inertia and the reach "
            "are inputs: the layout was chosen to give them.</p>"
            # the prefix said once, in the heading
            + _rows_table([replace(r, quantity=r.quantity.removeprefix(f"{TABLE_2_1}: "))
                           for r in part], rows, ran))


#: The folder beside the page that holds its figures (one PNG file each).
FIGURES_DIR = "figures"
_FIGURE_DPI = 100


def _figure_file(fig, path: Path) -> tuple[int, int]:
    """Write one figure as a PNG file; its size in pixels, for the page to keep the
    figure's place before it loads."""
    buf = _io.BytesIO()
    width, height = (round(x * _FIGURE_DPI) for x in fig.get_size_inches())
    fig.savefig(buf, format="png", dpi=_FIGURE_DPI)
    write_atomic(path, buf.getvalue())
    return width, height


def _parameter_sets(results: Sequence[ExperimentResult | ExperimentFailure]
                    ) -> list[tuple[str, dict, list[str]]]:
    """The distinct parameter sets the experiments ran with: (label, values, the
    experiments that used it), in the order first used."""
    sets: list[tuple[str, dict, list[str]]] = []
    for r in results:
        if not isinstance(r, ExperimentResult) or not r.parameters:
            continue
        for _label, values, users in sets:
            if values == r.parameters:
                users.append(r.experiment)
                break
        else:
            sets.append((_set_label(r.parameters, {lb for lb, _, _ in sets}), r.parameters,
                         [r.experiment]))
    return sets


def _ran_with(sets: Sequence[tuple[str, dict, list[str]]]) -> dict[str, str]:
    """Per experiment, the set it ran with and its zH, as HTML (a link to the table)."""
    out = {}
    for label, values, users in sets:
        zh = values.get("zH")
        text = (f'the parameter set <a href="#parameters"><b>{_e(label)}</b></a>'
                + (f" (zH = {_e(format_number(zh))})" if isinstance(zh, float) else ""))
        out.update(dict.fromkeys(users, text))
    return out


def _parameter_section(sets: Sequence[tuple[str, dict, list[str]]]) -> str:
    if not sets:
        return "<p>No experiment produced a parameter set.</p>"
    # a set as built in first: the bold values are then the ones a run changed
    sets = sorted(sets, key=lambda st: not st[0].endswith("(as built in)"))
    meta = {row["name"]: (_unit_text(row["unit"]), row["doc"]) for row in describe()}
    meta.update(DERIVED)
    keys: list[str] = []
    for _, values, _ in sets:
        keys += [k for k in values if k != "name" and k not in keys]
    out = ['<div class="wide"><table class="params"><thead><tr>',
           *(f"<th>{_e(h)}</th>" for h in ("parameter", "unit", "description")),
           *(f"<th>{_e(label)}</th>" for label, _, _ in sets),
           "<th>where the value comes from</th></tr></thead><tbody>"]
    first = sets[0][1]
    changed = [_changed_keys(values) for _, values, _ in sets]
    for key in keys:
        unit, doc = meta.get(key, ("", ""))
        cells = [f'<td class="key">{_e(key)}</td><td>{_e(unit)}</td><td>{_e(doc)}</td>']
        for _, values, _ in sets:
            value = values.get(key)
            cells.append(_cell(_fmt_parameter(value), "diff" if value != first.get(key) else ""))
        cells.append(f'<td class="source">{_sources(key, sets, changed)}</td>')
        out.append("<tr>" + "".join(cells) + "</tr>")
    cells = ["<td>contact mode</td><td></td><td>least damping of the 9-state contact loop; "
             f"flagged below {CONTACT_DAMPING_MARGIN:g} (the worn-seal rule's margin)</td>"]
    for _, values, _ in sets:
        flag, text = _contact_flag(values)
        cells.append(_cell(text, "diff" if flag else ""))
    cells.append('<td class="source">derived: design.rules.contact_margin of the set'
                 "</td>")
    out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table></div>")
    used = "".join(f"<li><b>{_e(label)}</b>: {_e(', '.join(users))}</li>"
                   for label, _, users in sets)
    legend = ("<p>Columns are the sets the experiments ran with: a built-in set as printed, "
              "or one changed by the experiment (its designed gains) or by --set, named by "
              "what changed. Values that differ from the first column are in bold; the last "
              "column says where each value comes from (the thesis's table or page, assumed "
              "with its reason, fitted by which command on what data, or derived). Used "
              "by:</p>") if len(sets) > 1 else "<p>Used by:</p>"
    return "".join(out) + legend + f"<ul>{used}</ul>"


def _contact_flag(values: dict) -> tuple[bool, str]:
    """Whether a set's contact mode is within the stated margin of instability, and the
    cell's text (``design.rules.contact_margin`` on the set rebuilt from its values)."""
    try:
        fields = {k: v for k, v in values.items() if k not in DERIVED and k != "name"}
        p = apply_values(NOMINAL, fields, "report", name=str(values.get("name", "custom")))
        m = contact_margin(p)
    except (HydroservoError, ValueError, TypeError) as exc:
        return False, f"not computed ({exc})"[:120]
    state = "UNSTABLE" if m.damping <= 0 else ("NEAR INSTABILITY" if m.near_instability
                                               else "within margin")
    return m.near_instability, f"{state}: damping {m.damping:.3g}"
def _unit_text(unit: str) -> str:
    """A pint unit as a reader writes it (``inch**3/psi`` -> ``in³/psi``)."""
    for code, text in (("**2", "²"), ("**3", "³"), ("inch", "in"), ("lbf", "lb"),
                       ("radian", "rad"), ("*", "·")):
        unit = unit.replace(code, text)
    return unit


def _changed_keys(values: dict) -> set[str]:
    """The keys of a set that differ from the built-in set it is named for (its designed
    gains, or --set): all of them for a set of a file."""
    name = str(values.get("name", "custom"))
    if name not in BUILTIN_SETS:
        return set(values)
    base = BUILTIN_SETS[name]().to_dict()
    return {k for k, v in values.items() if k != "name" and base.get(k) != v}


def _sources(key: str, sets: Sequence[tuple[str, dict, list[str]]],
             changed: Sequence[set[str]]) -> str:
    """Where a parameter's value comes from in each set (:func:`parameter_source`), said
    once for the sets that share it (HTML)."""
    by_source: dict[str, list[str]] = {}
    for (label, values, _), moved in zip(sets, changed, strict=True):
        name = str(values.get("name", "custom"))
        if key in moved and key not in DERIVED:
            where = ("derived in this run: the experiment's design rule (or --set)"
                     if name in BUILTIN_SETS else f"the file {name}")
        else:
            where = parameter_source(key, name if name in BUILTIN_SETS else None)
        by_source.setdefault(where, []).append(label)
    first, *others = by_source.items()
    # the first column's source plainly; the columns whose value comes from elsewhere after
    return _e(first[0]) + "".join(f'<br><span class="other"><i>{_e(", ".join(labels))}'
                                  f"</i>: {_e(where)}</span>" for where, labels in others)


def _set_label(values: dict, taken: set[str]) -> str:
    """A parameter-set column's heading: the set's name, and what differs from it."""
    name = str(values.get("name", "custom"))
    changed: list[str] = []
    if name in BUILTIN_SETS:
        base = BUILTIN_SETS[name]().to_dict()
        changed = [k for k, v in values.items() if k not in DERIVED and k != "name"
                   and base.get(k) != v]
    if not changed:
        label = f"{name} (as built in)" if name in BUILTIN_SETS else name
    elif set(changed) <= {"TG", "PG", "FG", "FG1", "PF"}:
        label = f"{name} with designed {', '.join(changed)}"
    else:
        shown = ", ".join(changed[:3]) + (", ..." if len(changed) > 3 else "")
        label = f"{name} with {shown} changed"
    out, n = label, 2
    while out in taken:
        out, n = f"{label} ({n})", n + 1
    return out


def _fmt_parameter(value: object) -> str:
    if isinstance(value, float) and math.isfinite(value):
        return f"{value:.6g}"
    return format_value(value)


def _lookup(name: str) -> Experiment | None:
    try:
        return get(name)
    except SettingError:  # a result built by hand, of no registered experiment
        return None


def _setting_text(value: object, setting) -> str:
    """A setting's value with its unit, as the line of defaults names it."""
    text = "none" if value is None else format_value(value)
    unit = getattr(setting, "unit", "")
    return f"{text} {unit}" if unit and value is not None and not isinstance(value, bool) \
        and not isinstance(value, str) else text


def _settings_part(exp: Experiment | None, settings: dict) -> list[str]:
    """The settings that differ from their defaults, as a table; the others named in one
    line (every default listed made each section open with a table of nothing)."""
    declared = {s.name: s for s in exp.settings} if exp else {}
    defaults = exp.defaults() if exp else {}
    changed = {k: v for k, v in settings.items() if k not in defaults or v != defaults[k]}
    same = [k for k in settings if k not in changed]
    out = ["<h4>Settings</h4>"]
    if changed:
        rows = [[k, format_value(v), format_value(defaults.get(k)) if k in defaults else "—",
                 getattr(declared.get(k), "unit", ""), getattr(declared.get(k), "doc", "")]
                for k, v in changed.items()]
        out.append(_table(["setting", "value", "default", "unit", "description"], rows,
                          numeric=[1, 2]))
    # a default of None takes its value from the parameters (the arm's overrides): named
    # by their count, not fifty times "none"
    taken = [k for k in same if settings[k] is None]
    same = [k for k in same if settings[k] is not None]
    if same:
        what = ("The other" if changed else "All") if len(same) > 1 else \
            ("The other" if changed else "The only")
        out.append(f'<p class="meta">{what} {len(same) if len(same) > 1 else ""}'
                   f'{" " if len(same) > 1 else ""}setting{"s" * (len(same) > 1)} at '
                   f'{"their defaults" if len(same) > 1 else "its default"}: '
                   + ", ".join(f'<code title="{_e(declared[k].doc) if k in declared else ""}">'
                               f"{_e(k)}</code> {_e(_setting_text(settings[k], declared.get(k)))}"
                               for k in same) + ".</p>")
    if taken:
        out.append(f'<p class="meta">{len(taken)} more take their values from the '
                   'parameters.</p>')
    return out


#: The link back to the contents that ends every heading of a section.
_BACK = ' <a class="back" href="#contents" title="back to the contents">↑ contents</a>'


def _experiment_article(item: ExperimentResult | ExperimentFailure, failed: list[str],
                        out_dir: Path, ran_with: str = "") -> str:
    name = item.experiment
    exp = _lookup(name)
    if isinstance(item, ExperimentFailure):
        failed.append(name)
        parts = [f'<article class="failed" id="{_anchor(name)}"><h3>{_e(name)} — failed</h3>',
                 f'<p class="desc">{_e(item.description)}</p>',
                 f'<p class="error">{_e(item.error_type)}: {_e(item.error)}</p>']
        if item.traceback:
            parts.append(f"<details><summary>traceback</summary><pre>{_e(item.traceback)}"
                         "</pre></details>")
        return "".join(parts) + "</article>"

    parts = [f'<article id="{_anchor(name)}"><h3>{_e(name)}{_BACK}</h3>',
             f'<p class="desc">{_e(exp.description if exp else "")}</p>']
    if ran_with:
        parts.append(f'<p class="ran">Ran with {ran_with}.</p>')
    if item.settings:
        parts += _settings_part(exp, item.settings)
    if item.metrics:
        parts.append("<h4>Results</h4>")
        parts += [_result_table(t) for t in result_tables(item)]
    if item.notes:
        parts += ["<h4>Notes</h4><ul>", *(f"<li>{_e(n)}</li>" for n in item.notes), "</ul>"]
    if get(item.experiment).figures is not None:
        try:
            images = []
            for i, fig in enumerate(figures_for(item), 1):
                rel = f"{FIGURES_DIR}/{_anchor(name)}-{i}.png"
                images.append((rel, *_figure_file(fig, out_dir / rel)))
        except Exception as exc:  # a broken plot must not lose the other sections
            failed.append(name)
            parts.append(f'<p class="error">plot failed: {_e(type(exc).__name__)}: '
                         f"{_e(exc)}</p>")
        else:
            captions = captions_for(item, len(images))
            for i, ((rel, w, h), caption) in enumerate(zip(images, captions, strict=True),
                                                       1):
                # a file beside the page, loaded as the reader scrolls to it: the page
                # itself stays small (45 inlined figures made it 4.6 MB)
                parts.append(f'<figure><img alt="{_e(name)}, figure {i}" loading="lazy" '
                             f'width="{w}" height="{h}" src="{_e(rel)}">'
                             f"<figcaption><b>{_e(name)}, figure {i}.</b> {_e(caption)}"
                             "</figcaption></figure>")
    return "".join(parts) + "</article>"


def build_report(results: Sequence[ExperimentResult | ExperimentFailure],
                 out_dir: str | os.PathLike = "report", title: str = DEFAULT_TITLE,
                 extra_sections: Sequence[Section] = (), progress: bool = False
                 ) -> BuiltReport:
    """Write the report of ``results`` to ``out_dir/index.html``, its figures in
    ``out_dir/figures``.

    Parameters
    ----------
    results : sequence of ExperimentResult or ExperimentFailure
        From :func:`run_report` (or :func:`run_experiment` calls).
    out_dir : str or PathLike, optional
        The directory, created if missing; default ``report``.
    title : str, optional
        The page title.
    extra_sections : sequence of Section, optional
        Sections added after the experiments (sweeps, comparisons).
    progress : bool, optional
        Show a progress bar while the figures are drawn (on stderr).

    Returns
    -------
    BuiltReport
        The file written, ``summary.json`` beside it, and the experiments that failed
        (to run or to plot).
    """
    failed: list[str] = []
    out = Path(out_dir)
    sets = _parameter_sets(results)
    ran_with = _ran_with(sets)
    _clear_figures(out / FIGURES_DIR)
    groups: dict[str, list[str]] = {}
    toc: dict[str, list[tuple[str, bool]]] = {}

    def add(item):
        if isinstance(item, ExperimentFailure):
            group = item.group or "other"
        else:
            exp = _lookup(item.experiment)
            group = exp.group if exp else "other"
        groups.setdefault(group, []).append(
            _experiment_article(item, failed, out, ran_with.get(item.experiment, "")))
        toc.setdefault(group, []).append(
            (item.experiment, isinstance(item, ExperimentFailure)))

    if progress and results:
        with progress_bar("section") as bar:
            task = bar.add_task("writing the page", total=len(results))
            for item in results:
                bar.update(task, description=f"drawing {item.experiment}")
                add(item)
                bar.advance(task)
            bar.update(task, description="page written")
    else:
        for item in results:
            add(item)
    ran = {r.experiment for r in results if isinstance(r, ExperimentResult)}
    comparison = compare(results) if ran else []
    rig_section = nonlinear_section(results)
    if rig_section is not None:
        extra_sections = (rig_section, *extra_sections)

    now = _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    summary = (f"{len(results)} experiments, {len(set(failed))} failed"
               if results else "no experiments")
    nav = ['<nav id="contents"><h2>Contents</h2><ul>',
           '<li><a href="#summary">The model against the thesis</a>: '
           + ", ".join(f'<a href="#evidence-{k}">{_e(EVIDENCE_HEADINGS[k].split(":")[0])}</a>'
                       for k in EVIDENCE_KINDS if any(r.evidence == k for r in comparison))
           + "</li>" if comparison else "",
           '<li><a href="#parameters">Parameter sets</a></li>',
           '<li><a href="#glossary">Glossary of the thesis\'s terms</a></li>']
    for group, items in toc.items():
        links = ", ".join(f'<a href="#{_anchor(n)}">{_e(n)}</a>' + (" (failed)" if bad else "")
                          for n, bad in items)
        nav.append(f'<li><a href="#group-{_anchor(group)}"><b>{_e(group)}</b></a>: {links}'
                   "</li>")
    nav += [f'<li><a href="#extra-{i}">{_e(s.title)}</a></li>'
            for i, s in enumerate(extra_sections)]
    nav.append("</ul></nav>")

    body = [f"<h1>{_e(title)}</h1>",
            f'<p class="meta">Generated {_e(now)} by hydroservo {_e(__version__)}: '
            f'{_e(summary)}. <a href="api/index.html">API reference</a> (written beside '
            "the page by <code>hydroservo report</code> and <code>hydroservo docs</code>). "
            f"Numbers are printed to {DIGITS} significant digits, and a magnitude below "
            f"{ZERO_FLOOR:g} (in the unit shown) as 0: the solvers' tolerances are far "
            "above it. A metric's name in the code (the key of <code>--json</code>) is the "
            "tooltip of its cell.</p>",
            *nav, _summary_section(comparison, ran) if comparison else "",
            f'<section id="parameters"><h2>Parameter sets{_BACK}</h2>',
            _parameter_section(sets), "</section>", _glossary_section()]
    for group, articles in groups.items():
        # the first letter up, the rest as written ("POPEYE: ..." keeps its capitals)
        head = _table_2_1_section(comparison, ran) if group == POPEYE_GROUP else ""
        body += [f'<section id="group-{_anchor(group)}"><h2>{_e(group[:1].upper())}'
                 f'{_e(group[1:])}{_BACK}</h2>', head, *articles, "</section>"]
    for i, section in enumerate(extra_sections):
        body += [f'<section id="extra-{i}"><h2>{_e(section.title)}{_BACK}</h2>',
                 section.html, "</section>"]
    page = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>{_e(title)}</title><style>{_CSS}</style></head><body>\n"
            + "\n".join(body) + "\n</body></html>\n")
    summary_path = write_atomic(Path(out_dir) / "summary.json",
                                dumps_json([summary_row(r) for r in comparison]) + "\n")
    path = write_atomic(Path(out_dir) / "index.html", page)
    return BuiltReport(path, sorted(set(failed), key=failed.index), summary_path)


def _glossary_section() -> str:
    """The thesis's program and symbol names in words (:data:`hydroservo.thesis.GLOSSARY`)."""
    items = "".join(f"<dt>{_e(term)}</dt><dd>{_e(words)}.</dd>"
                    for term, words in GLOSSARY.items())
    return (f'<section id="glossary"><h2>Glossary of the thesis\'s terms{_BACK}</h2>'
            "<p>The names of the thesis's program FEEL (its listing, Appendix B) and of its "
            f"symbols, as the tables and notes use them.</p><dl>{items}</dl></section>")


def _clear_figures(folder: Path) -> None:
    """Remove the PNG files an earlier report left in its figures folder (a report of fewer
    experiments must not leave another's figures beside it); nothing else is touched."""
    if folder.is_dir():
        for old in folder.glob("*.png"):
            old.unlink()


def nonlinear_section(results: Sequence[ExperimentResult | ExperimentFailure]
                      ) -> Section | None:
    """"Linear, nonlinear and rig side by side": the table and the answers of
    :func:`hydroservo.comparison.side_by_side` (None when its experiments did not run)."""
    got = side_by_side(results)
    if got is None:
        return None
    answers = "".join(f"<p>{_e(a)}</p>" for a in got.answers)
    return Section("Linear, nonlinear and rig side by side",
                   "<p>The rig's values are a comparison column, never a target "
                   "(docs/nonlinear-effects.md).</p>"
                   + _table(got.header, [list(r) for r in got.rows]) + answers)


def summary_row(row: Comparison) -> dict[str, object]:
    """A comparison row as ``summary.json`` holds it.

    Parameters
    ----------
    row : Comparison

    Returns
    -------
    dict
        ``quantity``, ``thesis``, ``model`` (numbers to 4 significant digits, a pole as
        ``[re, im]``, or words), ``unit``, ``deviation`` (percent to 3 digits, or null),
        ``verdict``, ``evidence`` (its kind: ``rig``, ``thesis-arithmetic``, ``fitted``,
        ``input`` or ``qualitative``), then ``tolerance``, ``reason``, ``section``,
        ``arithmetic`` and ``metric`` (the section's own ``thesis_*`` check the row
        reports, or "").
    """
    data = row.to_dict()
    out = {k: data[k] for k in ("quantity", "thesis", "model", "unit", "deviation",
                                "verdict", "evidence", "tolerance", "reason", "section",
                                "arithmetic", "metric")}
    for k in ("thesis", "model"):
        out[k] = _json_number(out[k])
    if out["deviation"] is not None:
        out["deviation"] = rounded(out["deviation"], 3)
    return out


def failures(results: Sequence[ExperimentResult | ExperimentFailure]
             ) -> list[ExperimentFailure]:
    """The failures among ``results``.

    Parameters
    ----------
    results : sequence of ExperimentResult or ExperimentFailure

    Returns
    -------
    list of ExperimentFailure
    """
    return [r for r in results if isinstance(r, ExperimentFailure)]
