"""What the command line prints with rich: a wide table split into parts that fit the
terminal, a narrow one wrapped after its commas, never a word or a number cut; the quick
commands' tables; and the module imports no numerics."""

from __future__ import annotations

import doctest
import json
import subprocess
import sys

import pytest
from rich.console import Console

from hydroservo import tables, terminal
from hydroservo.params import DERIVED, PLAIN_SETS, describe
from hydroservo.terminal import (
    error_text,
    experiments_table,
    fit_columns,
    format_parameter_value,
    parameter_table,
    settings_table,
    wrap_phrases,
)


def _printed(table, width: int) -> list[str]:
    out = Console(width=width, record=True, color_system=None)
    for part in fit_columns(out, table):
        out.print(part)
    return out.export_text().splitlines()


def _words(lines: list[str]) -> set[str]:
    rules = str.maketrans({c: " " for c in "│┃┡┩━─┏┓┗┛┳┻╇╈┼┠┨┯┷╭╮╰╯"})
    return {w for line in lines for w in line.translate(rules).split()}


def test_a_narrow_text_cell_wraps_after_its_commas_not_inside_a_phrase():
    assert wrap_phrases("at rest, in contact", 11) == "at rest,\nin contact"
    assert wrap_phrases("at rest, in contact", 19) == "at rest, in contact"
    assert wrap_phrases("a, b, over rating", 11) == "a, b,\nover rating"
    assert wrap_phrases("at rest", 3) == "at rest"  # one phrase: rich wraps its words


def test_a_number_is_never_split_across_lines_when_the_row_names_have_long_headings():
    # The row's names do not wrap: a name column is as wide as its whole heading ("pressure
    # limit"), and a split that counted its widest word left the rest too little room
    # (collision-safety's table printed "0.668" over "5" and "verdic" over "t").
    heads = ["failure", "pressure limit", "FG1", "verdict (below the safety load)",
             "force at failure", "peak force", "final force", "peak pressure",
             "time to full scale", "time to safety load", "below full scale",
             "command lead", "static bound", "tail force range", "force slope"]
    units = ["", "", "", "", "lb", "lb", "lb", "psi", "s", "s", "", "rad", "lb", "lb",
             "lb/s"]
    rows = [["force reading lost", "none", "on", "UNSAFE", "22.3", "485.4", "485.4", "7745",
             "0.199", "0.6685", "no", "—", "—", "—", "468.7"],
            ["command frozen", "1200 psi", "off", "safe", "37.79", "55.57", "32.36",
             "670.3", "never", "never", "yes", "0.01356", "32.36", "—", "—"]]
    lines = _printed(tables.Table("by scenario", heads, units, rows, {3}, 3), 80)
    assert max(map(len, lines)) <= 80
    words = _words(lines)
    for cell in ("0.6685", "0.01356", "485.4", "UNSAFE", "verdict", "failure", "pressure",
                 "safety", "[lb/s]"):
        assert cell in words, cell  # whole, not folded over two lines


def test_a_narrow_table_keeps_its_row_names_heading_whole():
    table = tables.Table("t", ["pressure limit", "state", "peak force"], ["", "", "lb"],
                         [["none", "moving on, never at rest, in contact", "12.5"],
                          ["1200 psi", "at rest", "3.25"]], set(), 1, {1})
    text = "\n".join(_printed(table, 40))
    assert max(map(len, text.splitlines())) <= 40
    assert "pressure limit" in text and "12.5" in text and "1200 psi" in text


@pytest.mark.parametrize("width", [60, 80, 120])
def test_a_wide_table_fits_the_width_and_keeps_every_word_and_the_row_names(width):
    heads = [f"metric number {k}" for k in range(12)]
    units = ["", *(["rad/s", "lb", "psi"] * 4)][:12]
    rows = [[f"case {r}", *(f"{(r + 1) * 1.2345 * 10 ** (k % 4):.4g}" for k in range(11))]
            for r in range(3)]
    table = tables.Table("by case", heads, units, rows)
    out = Console(width=width, record=True, color_system=None)
    parts = fit_columns(out, table)
    assert len(parts) > 1  # split: twelve columns do not fit
    for part in parts:
        out.print(part)
    lines = out.export_text().splitlines()
    assert max(map(len, lines)) <= width
    words = _words(lines)
    for row in rows:
        assert set(" ".join(row).split()) <= words
    # each part repeats the row's names: "case 0" once per part
    assert sum(line.count("case 0") for line in lines) == len(parts)


def test_a_sentence_column_wraps_within_the_width_and_keeps_its_words():
    sentence = "leaves the range at t = 0.218 s, cavitation, a chamber below vacuum"
    table = tables.Table("t", ["case", "verdict", "peak force"], ["", "", "lb"],
                         [["alpha", sentence, "12.5"], ["beta", "within the supply", "3.25"]],
                         {1}, 1, {1})
    lines = _printed(table, 50)
    assert max(map(len, lines)) <= 50
    assert set(sentence.replace(",", "").split()) <= {w.rstrip(",") for w in _words(lines)}


def test_the_experiments_table_cuts_a_long_description_not_the_names():
    exps = [{"name": "rig-collision", "description": "a collision on the digital rig " * 5},
            {"name": "touch", "description": "touching"}]
    out = Console(width=60, record=True, color_system=None)
    out.print(experiments_table(exps))
    lines = out.export_text().splitlines()
    assert max(map(len, lines)) <= 60
    assert lines[1].startswith("rig-collision  a collision on the digital rig")
    assert lines[2].split() == ["touch", "touching"]


def test_the_settings_table_has_a_row_per_setting():
    entry = {"info": {"name": "toy"}, "table": [["PG", "20.0", "> 0: position gain"],
                                                ["duration_s", "0.5", "> 0: how long"]]}
    out = Console(width=80, record=True, color_system=None)
    out.print(settings_table(entry))
    text = out.export_text()
    assert text.splitlines()[0].rstrip() == "settings of toy"
    assert "duration_s" in text and "> 0: position gain" in text


def test_the_parameter_table_shows_every_parameter_and_the_derived_ones():
    pset = PLAIN_SETS["nominal"]
    rows = describe()
    out = Console(width=200, record=True, color_system=None)
    out.print(parameter_table(pset.name, pset.to_dict(), rows, DERIVED))
    text = out.export_text()
    assert text.splitlines()[0].strip() == "parameter set nominal"
    words = _words(text.splitlines())
    assert {r["name"] for r in rows} | set(DERIVED) | {"derived"} <= words
    assert format_parameter_value(pset.to_dict()["zH"]) in words


def test_the_modules_examples_hold():
    assert doctest.testmod(terminal).failed == 0


def test_the_module_imports_no_numerics():
    code = ("import sys, json\nimport hydroservo.terminal\n"
            "print(json.dumps(sorted(m for m in ('numpy', 'hydroservo.tables', "
            "'hydroservo.experiments', 'hydroservo.files') if m in sys.modules)))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert json.loads(done.stdout) == []


def test_an_error_wraps_to_the_terminal_and_keeps_every_word_and_long_token():
    message = ("--set: parameter 'lateral_error_in' = 5.0: must lie within the chamfer's "
               "capture, |error| < (D - d)/2 + chamfer = 0.052 in: beyond it the peg "
               "lands on the block's top face, which the model does not have")
    text = error_text(message, width=80)
    lines = text.splitlines()
    assert len(lines) > 1 and max(map(len, lines)) <= 80
    assert " ".join(x.strip() for x in lines) == f"error: {message}"
    assert all(x.startswith("  ") for x in lines[1:])
    # not a terminal (a test runner, a pipe, a log): one line, whole for grep
    assert error_text(message) == f"error: {message}"
