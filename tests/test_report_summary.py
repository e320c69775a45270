"""The report opens with the model against the thesis: the page's tables and summary.json
hold a row for every quantity of the specification's thesis-results.md, and no table cell
holds a list or a dict."""

import json
import re
from html.parser import HTMLParser

import pytest

from hydroservo.comparison import COMPARED_EXPERIMENTS, VERDICTS, compare, thesis_checks
from hydroservo.experiments.evidence import EVIDENCE_KINDS
from hydroservo.experiments.registry import (
    Experiment,
    ExperimentResult,
    register,
    run_experiment,
    scoped_registry,
)
from hydroservo.report import build_report, run_report
from hydroservo.tables import layout_of, metric_label, result_tables

#: The module's fixture runs the report of every compared experiment.
pytestmark = pytest.mark.slow

#: The quantity column of thesis-results.md (the specification, outside the repository),
#: transcribed: each must name a summary row.
THESIS_QUANTITIES = [
    "rate-loop open-loop poles: hydraulics", "servovalve", "tachometer lag filter",
    "lead zero of the rate lead/lag", "lag pole of the rate lead/lag",
    "order of the rate loop", "TG chosen where the hydraulic poles meet on the real axis",
    "lag pole of the lead/lag with TG 0.5 (rate loop closed)",
    "PG for a dominant damping between 0.7 and 0.8",
    "dominant damping ratio, natural frequency", "time constant",
    "a frequency whose symbol the scan lost",
    "step response", "frequency response, analysis",
    "frequency response, rig (oscilloscope)", "analysis against rig", "reasons offered",
    "the tachometer limit",
    "poles in contact (7 states, FG1 = 0): lag of the lead/lag", "lag of the rate filter",
    "lead of the rate lead/lag", "contact natural frequency",
    "FG1 (root locus, Fig 4-4, order 7)", "FG (root locus, Fig 4-5, order 9)",
    "collision, no force feedback, 0.25 rad/s, KC 48165.37 lb/rad",
    "collision with force feedback, barrier 0.05 rad, 0.25 rad/s",
    "50 lb load on the sensor, arm at rest", "worn seal", "worn-seal simulated collision",
    "rig: limit cycle on contact", "rig: limit-cycle runs",
    "rig: a slight force pulse at contact", "rig: steady-state loading",
    "update rate of all rig runs",
]
#: The rig's measurements of experiments.md: the frequency response and runs A-E.
RIG_ROWS = ["frequency response, rig (oscilloscope): bandwidth",
            "frequency response, rig (oscilloscope): -90 deg",
            "frequency response, rig (oscilloscope): roll-off",
            *(f"rig: limit-cycle runs: run {r}" for r in "ABCDE")]


#: The words a metric's undeclared heading (its code name split, :func:`metric_label`) may
#: be made of: plain words a reader needs no key for. A metric whose fallback has any
#: other word gets a label in its experiment's declaration (``TableLayout.labels``).
PLAIN_WORDS = {"overshoot", "below", "safety", "load"}


class Tables(HTMLParser):
    """Every table of a page as lists of cell texts, with the id of its section."""

    def __init__(self):
        super().__init__()
        self.tables, self.section, self._cell = [], None, None

    def handle_starttag(self, tag, attrs):
        if tag == "section":
            self.section = dict(attrs).get("id")
        elif tag == "table":
            self.tables.append((self.section, []))
        elif tag == "tr" and self.tables:
            self.tables[-1][1].append([])
        elif tag in ("td", "th"):
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None and self.tables:
            self.tables[-1][1][-1].append("".join(self._cell).strip())
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


#: nonlinear-effects runs only its rig run here (its rows of the summary; the rest is slow).
EFFECTS = "nonlinear-effects"


@pytest.fixture(scope="module")
def ran():
    results = run_report([n for n in COMPARED_EXPERIMENTS if n != EFFECTS], progress=False)
    return [*results, run_experiment(EFFECTS, overrides={"runs": "rig"})]


@pytest.fixture(scope="module")
def built(tmp_path_factory, ran):
    return build_report(ran, tmp_path_factory.mktemp("report"))


def test_summary_json_has_a_row_per_thesis_quantity_with_the_documented_keys(built):
    rows = json.loads(built.summary.read_text())
    assert all({"quantity", "thesis", "model", "unit", "deviation", "verdict"} <= set(r)
               for r in rows)
    assert all(r["verdict"] in VERDICTS for r in rows)
    assert all(r["evidence"] in EVIDENCE_KINDS for r in rows)
    names = [r["quantity"] for r in rows]
    missing = [q for q in THESIS_QUANTITIES + RIG_ROWS if not any(q in n for n in names)]
    assert not missing
    assert not [r for r in rows if r["verdict"] == "not run"]


def test_report_opens_with_the_summary_tables_the_rig_first_holding_every_row(built):
    page = built.path.read_text(encoding="utf-8")
    parser = Tables()
    parser.feed(page)
    parts = [rows for section, rows in parser.tables if section == "summary"]
    assert parser.tables[0][0] == "summary"
    assert all(t[0][:5] == ["quantity", "thesis", "hydroservo", "deviation",
                            "verdict (tolerance)"] for t in parts)
    rows = json.loads(built.summary.read_text())
    assert sum(len(t) - 1 for t in parts) == len(rows)
    # the first part is the rig's: the evidence that can refute the model opens the page
    assert [r[0] for r in parts[0][1:]] == [r["quantity"] for r in rows
                                            if r["evidence"] == "rig"]
    assert page.index('id="evidence-rig"') < page.index('id="evidence-thesis-arithmetic"')
    assert page.index('id="summary"') < page.index('id="parameters"')


def test_no_table_cell_of_the_report_holds_a_list_or_a_dict(built):
    parser = Tables()
    parser.feed(built.path.read_text(encoding="utf-8"))
    cells = [c for _, rows in parser.tables for row in rows for c in row]
    assert cells
    bad = [c for c in cells if c.startswith(("[", "{"))
           or re.search(r"\{['\"]|\[['\"\[\d-]|0000000|9999999", c)]
    assert not bad


def test_each_row_says_what_kind_of_evidence_it_is(built):
    rows = {r["quantity"]: r for r in json.loads(built.summary.read_text())}
    for q in RIG_ROWS[:3]:  # the oscilloscope's numbers: the model was fitted to none
        assert rows[q]["evidence"] == "rig"
    runs = [r for q, r in rows.items() if q.startswith("rig: limit-cycle runs: run ")]
    # the digital experiments run the set whose zH was fitted to runs A-E
    assert runs and all(r["evidence"] == "fitted" for r in runs)
    poles = rows["rate-loop open-loop poles: servovalve"]
    assert poles["evidence"] == "input"  # wV and zV read back
    decay = next(r for q, r in rows.items() if q.startswith("a frequency whose symbol"))
    assert decay["evidence"] == "thesis-arithmetic" and decay["verdict"] == "agrees"


def test_every_thesis_check_in_a_sections_metrics_is_on_the_summary(built, ran):
    rows = json.loads(built.summary.read_text())
    on_summary = {(r["section"], r["metric"]) for r in rows if r.get("metric")}
    checks = [(r.experiment, k) for r in ran for k in thesis_checks(r)]
    assert checks  # fg1-tradeoff's two halves of the thesis's statement at least
    assert [c for c in checks if c not in on_summary] == []
    # and a check that does not hold is a disagreement there, with its reason
    for r in ran:
        for k in thesis_checks(r):
            row = next(x for x in rows if (x["section"], x["metric"]) == (r.experiment, k))
            assert (row["verdict"] == "agrees") == r.metrics[k] and row["reason"]


def test_a_thesis_check_no_row_declares_still_reaches_the_summary():
    def run(params, settings):
        return ExperimentResult("toy-check", metrics={"thesis_arm_stays_holds": False})

    with scoped_registry():
        register(Experiment("toy-check", "a toy with a check and no rows", run))
        rows = compare([run_experiment("toy-check")])
    assert [(r.metric, r.verdict, r.section) for r in rows] == [
        ("thesis_arm_stays_holds", "differs", "toy-check")]


def test_summary_json_holds_numbers_rounded_and_poles_as_pairs(built):
    rows = json.loads(built.summary.read_text())
    pole = next(r for r in rows if r["quantity"] == "rate-loop open-loop poles: hydraulics")
    assert isinstance(pole["thesis"], list) and len(pole["model"]) == 2
    numbers = [v for r in rows for v in (r["thesis"], r["model"], r["deviation"])
               if isinstance(v, float)]
    assert numbers and all(len(repr(abs(v)).replace(".", "").strip("0")) <= 5
                           for v in numbers if v and 1e-3 < abs(v) < 1e4)


def test_every_metric_of_the_results_tables_is_headed_in_words(ran):
    """Each column or row a result's tables name by a metric is headed by the experiment's
    declared label, or by a fallback made of plain words only: a new metric cannot slip
    back to its code name (``peak_pressure_over_limit``)."""
    coded = []
    for r in ran:
        layout = layout_of(r.experiment)
        declared = set(layout.labels).union(*(rec.headings for rec in
                                              layout.records.values()))
        for table in result_tables(r):
            for code in {*table.codes, *table.row_codes} - {""} - declared:
                words = metric_label(code)[0]
                if not set(words.split()) <= PLAIN_WORDS:
                    coded.append((r.experiment, code, words))
    assert coded == []
