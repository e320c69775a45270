"""The report: every experiment run and written to one self-contained HTML page.

More in ``docs/report.md``.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import io as _io
import json
import math
import os
import re
import traceback
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from rich.markup import escape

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
from .files import dumps_json, to_jsonable, write_atomic
from .params import DERIVED, NOMINAL, apply_values, describe
from .progress import progress_bar
from .tables import Table, format_number, result_tables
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
figure img { max-width: 100%; border: 1px solid #ddd; }
nav ul { columns: 2; }
pre { font-size: .85em; overflow-x: auto; }
.wide { overflow-x: auto; max-width: 100%; }
td.key { white-space: nowrap; }
tr.units th { background: #f6f8fa; font-weight: normal; font-style: italic; color: #555; }
td.agrees { background: #e8f5e9; color: #1b5e20; font-weight: bold; }
td.differs { background: #fff3e0; color: #bf360c; font-weight: bold; }
td.neutral { color: #555; font-style: italic; }
td.verdict { font-weight: bold; }
td.no, td.UNSAFE { color: #b71c1c; }
figcaption { font-size: .92em; color: #333; margin-top: .3em; max-width: 60em; }
.arith li { margin-bottom: .4em; }
.lead { font-size: 1.05em; }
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


def _result_table(table: Table) -> str:
    """A result table: a heading row, a unit row, verdict cells marked."""
    head = "".join(f"<th>{_e(c)}</th>" for c in table.columns)
    units = "".join(f"<th>{_e(u)}</th>" for u in table.units)
    # in a box of its own that scrolls sideways: a table of many columns (collision-safety
    # has fifteen) wider than the page must not widen the page with it
    out = [f'<div class="wide"><table><caption>{_e(table.title)}</caption>'
           f"<thead><tr>{head}</tr>"]
    if any(table.units):
        out.append(f'<tr class="units">{units}</tr>')
    out.append("</thead><tbody>")
    for row in table.rows:
        cells = []
        for i, c in enumerate(row):
            if i in table.verdicts:
                cells.append(f'<td class="verdict {_e(c)}">{_e(c)}</td>')
            elif i < table.keys:  # the row's name, on one line
                cells.append(f'<td class="key">{_e(c)}</td>')
            else:
                cells.append(_cell(c))
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table></div>")
    return "".join(out)


def _summary_value(value: object) -> str:
    if value is None:
        return "not run"
    if isinstance(value, float):
        return format_number(value)
    return str(value)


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


def _rig_sentence(rows: Sequence[Comparison]) -> str:
    """One sentence of verdict on the rig rows (the evidence that can refute the model)."""
    ran = [r for r in rows if r.verdict in ("agrees", "differs")]
    if not ran:
        return "No rig observation was compared in this report."
    agree = sum(r.verdict == "agrees" for r in ran)
    if agree == len(ran):
        return f"The model predicts all {len(ran)} compared rig observations within tolerance."
    return (f"The model predicts {agree} of the {len(ran)} compared rig observations within "
            f"tolerance; {len(ran) - agree} differ (below, with the reasons offered).")


def _summary_section(rows: Sequence[Comparison], ran: set[str]) -> str:
    """The comparison with the thesis, by kind of evidence, the rig first: each part's
    table and counts, then the thesis's arithmetic."""
    by_kind = {k: [r for r in rows if r.evidence == k] for k in EVIDENCE_KINDS}
    said = "; ".join(f"{EVIDENCE_HEADINGS[k].split(':')[0].lower()}: {len(v)}"
                     for k, v in by_kind.items() if v)
    out = ['<section id="summary"><h2>The model against the thesis</h2>',
           f'<p class="lead">{_e(_rig_sentence(by_kind["rig"]))} '
           f"{len(rows)} quantities the thesis and its rig report, beside what hydroservo "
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
                # its own sideways-scrolling box: nine columns do not fit a narrow window
                '<div class="wide"><table><thead><tr>', *(f"<th>{h}</th>" for h in (
                    "quantity", "thesis", "hydroservo", "unit", "deviation", "verdict",
                    "tolerance", "reason", "section")), "</tr></thead><tbody>"]
        for r in part:
            dev = "—" if r.deviation is None else f"{r.deviation:+.2g} %" \
                if abs(r.deviation) < 10 else f"{r.deviation:+.0f} %"
            css = {"agrees": "agrees", "differs": "differs"}.get(r.verdict, "neutral")
            link = (f'<a href="#{_anchor(r.section)}">{_e(r.section)}</a>'
                    if r.section in ran else _e(r.section))
            if r.arithmetic:
                link += f' · <a href="#arith-{rows.index(r)}">arithmetic</a>'
            out.append(f"<tr><td>{_e(r.quantity)}</td>{_cell(_summary_value(r.thesis))}"
                       f"{_cell(_summary_value(r.model))}<td>{_e(r.unit)}</td>"
                       f'{_cell(dev)}<td class="{css}">{_e(r.verdict)}</td>'
                       f"<td>{_e(r.tolerance)}</td><td>{_e(r.reason)}</td><td>{link}</td></tr>")
        out.append("</tbody></table></div>")
    arith = [(i, r) for i, r in enumerate(rows) if r.arithmetic]
    if arith:
        out.append("<h3>Where the thesis's own arithmetic explains a difference</h3>"
                   '<ul class="arith">')
        out += [f'<li id="arith-{i}"><b>{_e(r.quantity)}</b>: {_e(r.arithmetic)}.</li>'
                for i, r in arith]
        out.append("</ul>")
    return "".join(out) + "</section>"


def _figure_png(fig) -> str:
    buf = _io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _parameter_section(results: Sequence[ExperimentResult | ExperimentFailure]) -> str:
    sets: list[tuple[str, dict, list[str]]] = []  # label, values, experiments using it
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
    if not sets:
        return "<p>No experiment produced a parameter set.</p>"
    meta = {row["name"]: (row["unit"], row["doc"]) for row in describe()}
    meta.update(DERIVED)
    keys: list[str] = []
    for _, values, _ in sets:
        keys += [k for k in values if k != "name" and k not in keys]
    out = ["<table><thead><tr>",
           *(f"<th>{_e(h)}</th>" for h in ("parameter", "unit", "description")),
           *(f"<th>{_e(label)}</th>" for label, _, _ in sets), "</tr></thead><tbody>"]
    first = sets[0][1]
    for key in keys:
        unit, doc = meta.get(key, ("", ""))
        cells = [f"<td>{_e(key)}</td><td>{_e(unit)}</td><td>{_e(doc)}</td>"]
        for _, values, _ in sets:
            value = values.get(key)
            cells.append(_cell(_fmt_parameter(value), "diff" if value != first.get(key) else ""))
        out.append("<tr>" + "".join(cells) + "</tr>")
    cells = ["<td>contact mode</td><td></td><td>least damping of the 9-state contact loop; "
             f"flagged below {CONTACT_DAMPING_MARGIN:g} (the worn-seal rule's margin)</td>"]
    for _, values, _ in sets:
        flag, text = _contact_flag(values)
        cells.append(_cell(text, "diff" if flag else ""))
    out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table>")
    used = "".join(f"<li><b>{_e(label)}</b>: {_e(', '.join(users))}</li>"
                   for label, _, users in sets)
    legend = ("<p>Columns are the sets the experiments ran with: a built-in set as printed, "
              "or one changed by the experiment (its designed gains) or by --set, named by "
              "what changed. Values that differ from the first column are in bold. Used "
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


def _experiment_article(item: ExperimentResult | ExperimentFailure, failed: list[str]) -> str:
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

    parts = [f'<article id="{_anchor(name)}"><h3>{_e(name)}</h3>',
             f'<p class="desc">{_e(exp.description if exp else "")}</p>']
    if item.settings:
        declared = {s.name: s for s in exp.settings} if exp else {}
        rows = [[k, format_value(v), getattr(declared.get(k), "unit", ""),
                 getattr(declared.get(k), "doc", "")] for k, v in item.settings.items()]
        parts += ["<h4>Settings</h4>", _table(["setting", "value", "unit", "description"],
                                              rows, numeric=[1])]
    if item.metrics:
        parts.append("<h4>Results</h4>")
        parts += [_result_table(t) for t in result_tables(item)]
    if item.notes:
        parts += ["<h4>Notes</h4><ul>", *(f"<li>{_e(n)}</li>" for n in item.notes), "</ul>"]
    if get(item.experiment).figures is not None:
        try:
            images = [_figure_png(fig) for fig in figures_for(item)]
        except Exception as exc:  # a broken plot must not lose the other sections
            failed.append(name)
            parts.append(f'<p class="error">plot failed: {_e(type(exc).__name__)}: '
                         f"{_e(exc)}</p>")
        else:
            captions = captions_for(item, len(images))
            for i, (data, caption) in enumerate(zip(images, captions, strict=True), 1):
                parts.append(f'<figure><img alt="{_e(name)}, figure {i}" '
                             f'src="data:image/png;base64,{data}">'
                             f"<figcaption><b>{_e(name)}, figure {i}.</b> {_e(caption)}"
                             "</figcaption></figure>")
    return "".join(parts) + "</article>"


def build_report(results: Sequence[ExperimentResult | ExperimentFailure],
                 out_dir: str | os.PathLike = "report", title: str = DEFAULT_TITLE,
                 extra_sections: Sequence[Section] = (), progress: bool = False
                 ) -> BuiltReport:
    """Write the report of ``results`` to ``out_dir/index.html`` (one self-contained file).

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
    groups: dict[str, list[str]] = {}
    toc: dict[str, list[tuple[str, bool]]] = {}

    def add(item):
        if isinstance(item, ExperimentFailure):
            group = item.group or "other"
        else:
            exp = _lookup(item.experiment)
            group = exp.group if exp else "other"
        groups.setdefault(group, []).append(_experiment_article(item, failed))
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
    nav = ["<nav><h2>Contents</h2><ul>",
           '<li><a href="#summary">The model against the thesis</a></li>' if comparison
           else "", '<li><a href="#parameters">Parameter sets</a></li>']
    for group, items in toc.items():
        links = ", ".join(f'<a href="#{_anchor(n)}">{_e(n)}</a>' + (" (failed)" if bad else "")
                          for n, bad in items)
        nav.append(f"<li><b>{_e(group)}</b>: {links}</li>")
    nav += [f'<li><a href="#extra-{i}">{_e(s.title)}</a></li>'
            for i, s in enumerate(extra_sections)]
    nav.append("</ul></nav>")

    body = [f"<h1>{_e(title)}</h1>",
            f'<p class="meta">Generated {_e(now)} by hydroservo {_e(__version__)}: '
            f'{_e(summary)}. <a href="api/index.html">API reference</a> (written beside '
            "the page by <code>hydroservo report</code> and <code>hydroservo docs</code>).</p>",
            _summary_section(comparison, ran) if comparison else "", *nav,
            '<section id="parameters"><h2>Parameter sets</h2>', _parameter_section(results),
            "</section>"]
    for group, articles in groups.items():
        body += [f"<section><h2>{_e(group.capitalize())}</h2>", *articles, "</section>"]
    for i, section in enumerate(extra_sections):
        body += [f'<section id="extra-{i}"><h2>{_e(section.title)}</h2>', section.html,
                 "</section>"]
    page = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>{_e(title)}</title><style>{_CSS}</style></head><body>\n"
            + "\n".join(body) + "\n</body></html>\n")
    summary_path = write_atomic(Path(out_dir) / "summary.json",
                                dumps_json([summary_row(r) for r in comparison]) + "\n")
    path = write_atomic(Path(out_dir) / "index.html", page)
    return BuiltReport(path, sorted(set(failed), key=failed.index), summary_path)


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
        ``quantity``, ``thesis``, ``model``, ``unit``, ``deviation`` (percent, or null),
        ``verdict``, ``evidence`` (its kind: ``rig``, ``thesis-arithmetic``, ``fitted``,
        ``input`` or ``qualitative``), then ``tolerance``, ``reason``, ``section`` and
        ``arithmetic``.
    """
    return {k: row.to_dict()[k] for k in ("quantity", "thesis", "model", "unit", "deviation",
                                          "verdict", "evidence", "tolerance", "reason",
                                          "section", "arithmetic")}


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
