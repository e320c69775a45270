"""A (rate, FG) setting classified over its barrier placements: the summary is the
placements' own, and the calibration runs on the worn set come out as the rig saw them."""

import numpy as np
import pytest

from hydroservo.analysis.classification import classify_case, classify_cases
from hydroservo.catalog import load_parameters
from hydroservo.computer.scaling import CALIBRATION_RUNS

BARRIER, PLACEMENTS, DURATION = 0.005, 8, 3.0
RUNS = {run: (rate, fg, observed) for run, rate, fg, observed in CALIBRATION_RUNS}


@pytest.fixture(scope="module")
def worn():
    return load_parameters("worn")


@pytest.mark.parametrize("run", ["A", "D"])
def test_a_known_calibration_run_is_classified_as_observed(worn, run):
    rate, fg, observed = RUNS[run]
    c = classify_case(worn, rate, fg, BARRIER, PLACEMENTS, DURATION)
    assert c["limit_cycle"] == observed and c["rule"] == observed
    assert not c["diverged"]


def test_the_summary_is_the_placements_own(worn):
    rate, fg, _ = RUNS["D"]
    (c,) = classify_cases(worn, [(rate, fg)], BARRIER, 4, 1.5)
    placements = c["placements"]
    cycling = [m["limit_cycle"] for m in placements]
    assert len(placements) == 4
    assert c["fraction"] == sum(cycling) / 4 and c["limit_cycle"] == any(cycling)
    assert c["amplitude_lb"] == max(m["limit_cycle_amplitude_lb"] for m in placements)
    periods = [m["limit_cycle_period_s"] for m in placements if m["limit_cycle"]]
    assert periods and c["period_s"] == np.median(periods)  # run D hunts somewhere
    first = placements[0]
    for key in ("fg_realised", "fg_shift", "comrat", "rate_realised"):
        assert c[key] == first[key]
    assert (c["delta_thF_lsb"], c["rule"], c["map_fraction"]) == (
        first["delta_thF_lsb"], first["rule_predicts_limit_cycle"],
        first["map_limit_cycle_fraction"])


def _same(a, b):
    return a == b or (isinstance(a, float) and np.isnan(a) and np.isnan(b))


def test_several_settings_in_one_call_are_each_the_one_setting_alone(worn):
    pairs = [(RUNS["A"][0], RUNS["A"][1]), (RUNS["E"][0], RUNS["E"][1])]
    together = classify_cases(worn, pairs, BARRIER, 2, 1.0)
    for (rate, fg), c in zip(pairs, together, strict=True):
        alone = classify_case(worn, rate, fg, BARRIER, 2, 1.0)
        assert set(c) == set(alone)
        for key in set(c) - {"placements"}:
            assert _same(c[key], alone[key]), key
