"""The report opens with the model against the thesis: the page's tables and summary.json
hold a row for every quantity of the specification's thesis-results.md, and no table cell
holds a list or a dict."""

import json
import re
from html.parser import HTMLParser

import pytest

from hydroservo.comparison import COMPARED_EXPERIMENTS, VERDICTS
from hydroservo.report import build_report, run_report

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
    "dominant damping ratio, natural frequency", "time constant", "damped frequency",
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


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    results = run_report(list(COMPARED_EXPERIMENTS), progress=False)
    return build_report(results, out)


def test_summary_json_has_a_row_per_thesis_quantity_with_the_documented_keys(built):
    rows = json.loads(built.summary.read_text())
    assert all({"quantity", "thesis", "model", "unit", "deviation", "verdict"} <= set(r)
               for r in rows)
    assert all(r["verdict"] in VERDICTS for r in rows)
    names = [r["quantity"] for r in rows]
    missing = [q for q in THESIS_QUANTITIES + RIG_ROWS if not any(q in n for n in names)]
    assert not missing
    assert not [r for r in rows if r["verdict"] == "not run"]


def test_report_opens_with_the_summary_table_holding_every_row(built):
    page = built.path.read_text(encoding="utf-8")
    parser = Tables()
    parser.feed(page)
    section, first = parser.tables[0]
    assert section == "summary"
    assert first[0][:6] == ["quantity", "thesis", "hydroservo", "unit", "deviation",
                            "verdict"]
    assert len(first) - 1 == len(json.loads(built.summary.read_text()))
    assert page.index('id="summary"') < page.index('id="parameters"')


def test_no_table_cell_of_the_report_holds_a_list_or_a_dict(built):
    parser = Tables()
    parser.feed(built.path.read_text(encoding="utf-8"))
    cells = [c for _, rows in parser.tables for row in rows for c in row]
    assert cells
    bad = [c for c in cells if c.startswith(("[", "{"))
           or re.search(r"\{['\"]|\[['\"\[\d-]|0000000|9999999", c)]
    assert not bad
