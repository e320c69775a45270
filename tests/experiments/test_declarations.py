"""Each experiment is one declaration: its name is spelled in one source file (the module
that declares it), and what hangs off it (table layout, figures, captions, thesis rows) is
consistent."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from hydroservo.experiments import experiments

SRC = Path(__file__).resolve().parents[2] / "src" / "hydroservo"
SOURCES = {p: p.read_text(encoding="utf-8") for p in sorted(SRC.rglob("*.py"))}
EXPERIMENTS = experiments()
#: Words that are an experiment's name and, in another file, the name of something else.
HOMONYMS = {("touch", "live/scenarios.py"): "the live rig's scenario of that name, "
            "FEEL touching a barrier (the experiment is the analog force loop's touch)"}


def spelled_in(name: str) -> list[Path]:
    """The source files that spell an experiment's name as a literal: a string or a
    docstring's ``literal``."""
    pattern = re.compile(rf"""(["'`]){re.escape(name)}\1""")
    return [p for p, text in SOURCES.items() if pattern.search(text)]


@pytest.mark.parametrize("exp", EXPERIMENTS, ids=lambda e: e.name)
def test_an_experiment_is_named_in_one_source_file_its_own_module(exp):
    files = [f for f in spelled_in(exp.name)
             if (exp.name, str(f.relative_to(SRC))) not in HOMONYMS]
    own = Path(SRC.parent, *exp.run.__module__.split(".")).with_suffix(".py")
    assert files == [own], f"{exp.name!r} is spelled in {[str(f.relative_to(SRC)) for f in files]}"


@pytest.mark.parametrize("exp", EXPERIMENTS, ids=lambda e: e.name)
def test_an_experiment_that_draws_figures_says_what_each_shows(exp):
    if exp.figures is None:
        assert not exp.captions and not exp.thesis_figures
    else:
        assert exp.captions, f"{exp.name}: figures without captions"
        assert len(exp.thesis_figures) <= max(len(exp.captions), 1)


def test_the_thesis_rows_come_from_the_declarations_in_the_order_of_the_experiments():
    from hydroservo.comparison import compare

    declared = [e for e in EXPERIMENTS if e.thesis_rows is not None]
    each = [e.thesis_rows(None, {}) for e in declared]
    for exp, rows in zip(declared, each, strict=True):  # nothing ran: each says so
        assert any(r.verdict == "not run" and r.section == exp.name for r in rows), exp.name
    assert compare({}) == [r for rows in each for r in rows]


@pytest.mark.parametrize("exp", EXPERIMENTS, ids=lambda e: e.name)
def test_an_experiments_metric_labels_are_words_and_a_unit(exp):
    """A declared label reads as words (no code name's underscores) with a unit string."""
    bad = {k: v for k, v in exp.table.labels.items()
           if not (isinstance(v, tuple) and len(v) == 2 and all(isinstance(x, str) for x in v)
                   and v[0] and "_" not in v[0] + v[1])}
    assert bad == {}
