"""The HTML report (its file writers: tests/test_files.py; the generic plots: tests/plots)."""

from __future__ import annotations

import re

import numpy as np
import pytest
from typer.testing import CliRunner

from hydroservo.cli import app
from hydroservo.errors import SimulationDivergedError
from hydroservo.experiments import registry
from hydroservo.experiments.registry import Experiment, ExperimentResult, Setting, register
from hydroservo.plots.bode import bode_plot
from hydroservo.plots.time import time_traces_plot
from hydroservo.report import (
    ExperimentFailure,
    Section,
    build_report,
    format_value,
    run_report,
)

runner = CliRunner()


def _lag(params, settings):
    tau = settings["tau_s"]
    t = np.linspace(0.0, 0.5, 51)
    return ExperimentResult(
        "rep-lag",
        metrics={"bandwidth_hz": 1 / (2 * np.pi * tau), "poles": [complex(-1 / tau, 0.0)],
                 "stable": True},
        traces={"step": {"t_s": t, "th_rad": 1 - np.exp(-t / tau)}},
        notes=["first-order lag, for the report tests"])


def _lag_plot(result):
    f = np.logspace(-1, 2, 60)
    h = 1.0 / (1.0 + 2j * np.pi * f * result.settings["tau_s"])
    return [time_traces_plot(result.traces["step"], title="step"),
            bode_plot(f, np.abs(h), np.angle(h), markers={"bandwidth": 1.59})]


def _diverges(params, settings):
    raise SimulationDivergedError("state left the physical range at t = 0.12 s")


def _bug(params, settings):
    raise RuntimeError("an unexpected bug")


def _bad_plot(result):
    raise RuntimeError("plot broke")


LAG = Experiment("rep-lag", "first-order lag, step and Bode", _lag,
                 settings=(Setting("tau_s", 0.1, "s", "time constant", low=1e-3),),
                 group="gross motion", figures=_lag_plot)
DIVERGES = Experiment("rep-diverges", "always diverges", _diverges, group="fine motion")
BUG = Experiment("rep-bug", "raises a plain exception", _bug, group="fine motion")
BAD_PLOT = Experiment("rep-bad-plot", "runs, but its plot raises",
                      lambda p, s: ExperimentResult("rep-bad-plot", metrics={"x": 1.0}),
                      group="fine motion", figures=_bad_plot)
HIDDEN = Experiment("rep-hidden", "not in the report", _bug, in_report=False)


@pytest.fixture(autouse=True)
def toy_registry(experiment_registry, monkeypatch):
    for exp in (LAG, DIVERGES, BUG, BAD_PLOT, HIDDEN):
        register(exp)


# --------------------------------------------------------------------------- report via CLI


@pytest.mark.slow  # runs the report
def test_report_writes_a_page_with_its_figures_beside_it_loaded_lazily(tmp_path):
    result = runner.invoke(app, ["report", "--out", str(tmp_path), "--only", "rep-lag"])
    assert result.exit_code == 0, result.stderr
    # the page, its comparison rows, its figures and the API reference beside it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["api", "figures", "index.html",
                                                          "summary.json"]
    page = (tmp_path / "index.html").read_text(encoding="utf-8")
    images = re.findall(r'<img [^>]*src="([^"]+)"', page)
    assert len(images) == 2 and page.count('loading="lazy"') == 2
    # relative paths to PNG files that exist: the folder opens offline as it is
    assert all((tmp_path / src).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for src in images)
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", page)
    assert "<script" not in page and "<link" not in page
    assert "rep-lag" in page and "first-order lag, step and Bode" in page
    assert "first-order lag, for the report tests" in page
    assert "1.592" in page          # bandwidth to 4 significant digits
    assert "-10" in page            # the pole, as a+bj
    assert "in³/psi" in page        # the parameter table, its units as a reader writes them


@pytest.mark.slow  # runs the report
def test_report_shows_a_failed_experiment_and_exits_nonzero(tmp_path):
    result = runner.invoke(app, ["report", "--out", str(tmp_path), "--only", "rep-lag",
                                 "--only", "rep-diverges", "--no-progress"])
    assert result.exit_code == 1
    assert "rep-diverges" in result.stderr and "Traceback" not in result.stderr
    page = (tmp_path / "index.html").read_text(encoding="utf-8")
    assert "state left the physical range at t = 0.12 s" in page
    assert 'src="figures/exp-rep-lag-1.png"' in page  # the other one is still reported


def test_report_with_unknown_only_name_exits_2_before_running(tmp_path):
    result = runner.invoke(app, ["report", "--out", str(tmp_path), "--only", "nope"])
    assert result.exit_code == 2 and "'nope'" in result.stderr
    assert not (tmp_path / "index.html").exists()


# --------------------------------------------------------------------------- report API


def test_run_report_runs_in_report_experiments_and_records_failures():
    results = run_report(progress=False)
    assert [r.experiment for r in results] == ["rep-lag", "rep-diverges", "rep-bug",
                                               "rep-bad-plot"]  # not rep-hidden
    bug = results[2]
    assert isinstance(bug, ExperimentFailure) and bug.error == "an unexpected bug"
    assert "Traceback" in bug.traceback
    assert results[1].traceback is None  # an input/model error needs no traceback


def test_run_report_with_a_progress_bar_gives_the_same_results():
    results = run_report(["rep-lag"], params="nominal", progress=True)
    assert isinstance(results[0], ExperimentResult)


def test_build_report_groups_sections_and_lists_plot_failures(tmp_path):
    built = build_report(run_report(progress=False), tmp_path, title="Toy report",
                         extra_sections=[Section("Sweeps", "<p>sweep table here</p>")])
    assert built.failed == ["rep-diverges", "rep-bug", "rep-bad-plot"]
    page = built.path.read_text(encoding="utf-8")
    assert page.index("<h2>Gross motion") < page.index("<h2>Fine motion") \
        < page.index("<h2>Sweeps")
    # the contents come first, and every section's heading links back to them
    assert page.index('id="contents"') < page.index("<h2>Gross motion")
    assert page.count('href="#contents"') >= page.count("<h2>") - 1
    assert "<title>Toy report</title>" in page and "sweep table here" in page
    assert "plot failed: RuntimeError: plot broke" in page
    assert "<details><summary>traceback</summary>" in page


def test_report_parameter_table_has_one_column_per_set_used(tmp_path):
    results = [registry.run_experiment("rep-lag"),
               registry.run_experiment("rep-lag", overrides={"PG": "20"})]
    page = build_report(results, tmp_path).path.read_text(encoding="utf-8")
    # each column says what it is: the built-in set, and the set changed by --set PG
    assert "<th>nominal (as built in)</th>" in page and "<th>nominal with designed PG</th>" in page


@pytest.mark.parametrize(("value", "text"), [
    (3.14159265, "3.142"),
    (12345.678, "1.235e+04"),
    (7, "7"),
    (True, "yes"),
    (None, "—"),
    (complex(-2, -3.5), "-2-3.5j"),
    ([[-1.0, 2.0], [-1.0, -2.0], [-40.0, 0.0]], "-1+2j, -1-2j, -40"),
    ([complex(-1, 1), complex(-1, -1)], "-1+1j, -1-1j"),
    ([0.5, 0.25], "[0.5, 0.25]"),
    ("stable", "stable"),
])
def test_format_value_uses_4_significant_digits_and_a_plus_bj(value, text):
    assert format_value(value) == text


def test_only_number_cells_are_set_in_the_number_font():
    from hydroservo import report
    from hydroservo.tables import Table

    table = Table("t", ["case", "peak", "state", "safe", "when"], ["", "lb", "", "", "s"],
                  [["a", "1,200", "at rest, in contact", "yes", "never"],
                   ["b", "-3.2e-05", "moving on", "no", "0.5 to 1.2"]], verdicts={3})
    html = report._result_table(table)
    for number in ("1,200", "-3.2e-05", "0.5 to 1.2"):
        assert f'<td class="num">{number}</td>' in html
    for words in ("at rest, in contact", "moving on", "never"):
        assert f"<td>{words}</td>" in html
    for name in ("a", "b"):  # the row's name: words, on one line
        assert f'<td class="key">{name}</td>' in html
    assert '<td class="verdict yes">yes</td>' in html
    # a table wider than the page scrolls in its own box, numbers unbroken
    assert html.startswith('<div class="wide"><table>') and html.endswith("</table></div>")
    assert ".wide { overflow-x: auto;" in report._CSS
    assert "white-space: nowrap" in report._CSS.split("td.num")[1].split("}")[0]
