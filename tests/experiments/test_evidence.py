"""The rows of the thesis comparison (hydroservo.experiments.evidence): deviations, the
pole nearest the thesis's, the verdict at the tolerance, and the kind of evidence."""

from __future__ import annotations

import pytest

from hydroservo.experiments.evidence import (
    EVIDENCE_KINDS,
    Comparison,
    deviation_pct,
    fact_row,
    not_run_rows,
    number_row,
    pole_row,
)


def test_the_deviation_is_relative_to_the_thesis_in_percent_with_its_sign():
    assert deviation_pct(110.0, 100.0) == pytest.approx(10.0)
    assert deviation_pct(-90.0, -100.0) == pytest.approx(10.0)  # |ref|: the sign is the model's


def test_a_number_agrees_exactly_up_to_its_tolerance():
    edge = number_row("q", 100.0, 105.0, "Hz", 5.0, "s", "why", evidence="rig")
    past = number_row("q", 100.0, 105.1, "Hz", 5.0, "s", "why", evidence="rig")
    assert (edge.verdict, past.verdict) == ("agrees", "differs")
    assert edge.tolerance == "±5 %" and edge.evidence == "rig"


def test_a_pole_is_compared_with_the_models_nearest_in_the_upper_half_plane():
    poles = [[-19.0, -34.5], [-250.0, 430.0], [-490.0, 0.0]]
    row = pole_row("hydraulics", complex(-19.6, 34.0), poles, 2.0, "s", evidence="input")
    # complex values: the page prints them as a ± bj, summary.json as [re, im]
    assert row.model == complex(-19, 34.5) and row.thesis == complex(-19.6, 34)
    assert row.deviation == pytest.approx(abs(complex(-19, 34.5) - complex(-19.6, 34)) /
                                          abs(complex(-19.6, 34)) * 100)


def test_every_row_names_one_of_the_kinds_of_evidence():
    with pytest.raises(ValueError, match="evidence 'hearsay'"):
        Comparison("q", 1, 1, "", None, "agrees", "—", "", "s", evidence="hearsay")
    with pytest.raises(TypeError):
        fact_row("q", "a", "b", True, "c", "s", "r")  # the kind has no default
    rows = not_run_rows("s", [("a", "Hz", "rig"), ("b", "", "input")])
    assert [(r.verdict, r.evidence) for r in rows] == [("not run", "rig"), ("not run", "input")]
    assert set(EVIDENCE_KINDS) == {"rig", "thesis-arithmetic", "fitted", "input",
                                   "qualitative"}
