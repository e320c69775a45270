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
import traceback
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from rich.markup import escape

from .catalog import load_parameters
from .errors import HydroservoError, SettingError
from .experiments import Experiment, ExperimentResult, experiments, get, run_experiment
from .files import to_jsonable, write_atomic
from .params import DERIVED, describe
from .plots.figures import FIGURES, figures_for
from .progress import progress_bar
from .version import __version__

__all__ = ["ExperimentFailure", "Section", "BuiltReport", "run_report", "build_report",
           "failures", "format_value", "DEFAULT_TITLE"]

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
    """

    path: Path
    failed: list[str] = field(default_factory=list)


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
       max-width: 70em; padding: 0 1em; color: #222; line-height: 1.4; }
h1 { border-bottom: 2px solid #345; padding-bottom: .2em; }
h2 { border-bottom: 1px solid #aaa; margin-top: 2em; }
h3 { margin-bottom: .2em; }
article { margin: 1.5em 0 2.5em; }
table { border-collapse: collapse; margin: .5em 0 1em; font-size: .92em; }
th, td { border: 1px solid #ccc; padding: .2em .6em; text-align: left; vertical-align: top; }
th { background: #eef2f5; }
td.num { font-family: ui-monospace, monospace; }
td.diff { font-weight: bold; background: #fff8e0; }
.meta, .desc { color: #555; }
.error { color: #a00; background: #fff0f0; border-left: 4px solid #a00; padding: .4em .8em;
         white-space: pre-wrap; font-family: ui-monospace, monospace; }
.failed h3 { color: #a00; }
figure { margin: 1em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
nav ul { columns: 2; }
pre { font-size: .85em; overflow-x: auto; }
"""


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)


def _anchor(name: str) -> str:
    return "exp-" + "".join(c if c.isalnum() or c in "-_" else "-" for c in name)


def _table(header: Sequence[str], rows: Sequence[Sequence[str]], numeric: Sequence[int] = ()
           ) -> str:
    out = ["<table><thead><tr>", *(f"<th>{_e(h)}</th>" for h in header), "</tr></thead><tbody>"]
    for row in rows:
        cells = (f'<td class="num">{_e(c)}</td>' if i in numeric else f"<td>{_e(c)}</td>"
                 for i, c in enumerate(row))
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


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
            name = str(r.parameters.get("name", "custom"))
            taken = {label for label, _, _ in sets}
            label, n = name, 2
            while label in taken:
                label, n = f"{name} #{n}", n + 1
            sets.append((label, r.parameters, [r.experiment]))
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
            css = "num diff" if value != first.get(key) else "num"
            cells.append(f'<td class="{css}">{_e(_fmt_parameter(value))}</td>')
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table>")
    used = "".join(f"<li><b>{_e(label)}</b>: {_e(', '.join(users))}</li>"
                   for label, _, users in sets)
    legend = ("<p>Columns are the sets the experiments ran with; <i>name #n</i> is a set of "
              "that name changed by the experiment (a designed gain) or by --set. Values that "
              "differ from the first column are in bold. Used by:</p>") if len(sets) > 1 \
        else "<p>Used by:</p>"
    return "".join(out) + legend + f"<ul>{used}</ul>"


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
        rows = [[k, format_value(v)] for k, v in item.metrics.items()]
        parts += ["<h4>Metrics</h4>", _table(["metric", "value"], rows, numeric=[1])]
    if item.notes:
        parts += ["<h4>Notes</h4><ul>", *(f"<li>{_e(n)}</li>" for n in item.notes), "</ul>"]
    if item.experiment in FIGURES:
        try:
            images = [_figure_png(fig) for fig in figures_for(item)]
        except Exception as exc:  # a broken plot must not lose the other sections
            failed.append(name)
            parts.append(f'<p class="error">plot failed: {_e(type(exc).__name__)}: '
                         f"{_e(exc)}</p>")
        else:
            for i, data in enumerate(images, start=1):
                parts.append(f'<figure><img alt="{_e(name)}, figure {i}" '
                             f'src="data:image/png;base64,{data}"></figure>')
    return "".join(parts) + "</article>"


def build_report(results: Sequence[ExperimentResult | ExperimentFailure],
                 out_dir: str | os.PathLike = "report", title: str = DEFAULT_TITLE,
                 extra_sections: Sequence[Section] = ()) -> BuiltReport:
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

    Returns
    -------
    BuiltReport
        The file written and the experiments that failed (to run or to plot).
    """
    failed: list[str] = []
    groups: dict[str, list[str]] = {}
    toc: dict[str, list[tuple[str, bool]]] = {}
    for item in results:
        if isinstance(item, ExperimentFailure):
            group = item.group or "other"
        else:
            exp = _lookup(item.experiment)
            group = exp.group if exp else "other"
        groups.setdefault(group, []).append(_experiment_article(item, failed))
        toc.setdefault(group, []).append(
            (item.experiment, isinstance(item, ExperimentFailure)))

    now = _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    summary = (f"{len(results)} experiments, {len(set(failed))} failed"
               if results else "no experiments")
    nav = ["<nav><h2>Contents</h2><ul>", '<li><a href="#parameters">Parameter sets</a></li>']
    for group, items in toc.items():
        links = ", ".join(f'<a href="#{_anchor(n)}">{_e(n)}</a>' + (" (failed)" if bad else "")
                          for n, bad in items)
        nav.append(f"<li><b>{_e(group)}</b>: {links}</li>")
    nav += [f'<li><a href="#extra-{i}">{_e(s.title)}</a></li>'
            for i, s in enumerate(extra_sections)]
    nav.append("</ul></nav>")

    body = [f"<h1>{_e(title)}</h1>",
            f'<p class="meta">Generated {_e(now)} by hydroservo {_e(__version__)}: '
            f"{_e(summary)}.</p>", *nav,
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
    path = write_atomic(Path(out_dir) / "index.html", page)
    return BuiltReport(path, sorted(set(failed), key=failed.index))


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
