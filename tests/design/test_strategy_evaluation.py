"""What gross-strategies measures of a designed strategy: a step through the one engine,
the closed-loop response and poles, the droop; and the verdict of two designs' ratios."""

from __future__ import annotations

import dataclasses
import doctest
import math

import numpy as np
import pytest

from hydroservo.analysis import poles as pl
from hydroservo.analysis.statics import droop_rad_per_lb
from hydroservo.catalog import NOMINAL
from hydroservo.design import strategy_evaluation
from hydroservo.design.strategies import design_strategies
from hydroservo.design.strategy_evaluation import (
    AS_WELL_TOL,
    compare,
    evaluate_strategy,
    strategy_step,
)
from hydroservo.errors import UnstableDesignError


@pytest.fixture(scope="module")
def designs():
    return design_strategies(NOMINAL)


@pytest.mark.parametrize("bandwidth, settling, verdict", [
    (1.0, 1.0, "about as well"), (1.0 + AS_WELL_TOL / 2, 1.0, "about as well"),
    (1.5, 1.0, "better"), (1.0, 0.5, "better"), (0.5, 1.0, "worse"), (1.0, 1.5, "worse"),
    (1.5, 1.5, "mixed"), (math.nan, 1.0, "undetermined"), (1.0, math.inf, "undetermined"),
])
def test_the_verdict_of_two_designs_ratios(bandwidth, settling, verdict):
    assert compare(bandwidth, settling) == verdict


def test_the_modules_examples_hold():
    assert doctest.testmod(strategy_evaluation).failed == 0


def test_a_strategy_is_stepped_and_measured(designs):
    s = designs["leadlag"]
    r = evaluate_strategy(s, 0.1, 0.3, 1e-3, f_hz=np.logspace(-1, 1.5, 60))
    assert r.step["t_s"][-1] == pytest.approx(0.3) and r.step["th_rad"].shape == r.step["t_s"].shape
    assert r.step_metrics["overshoot_pct"] >= 0.0
    assert r.mag_db[0] == pytest.approx(0.0, abs=0.1)  # th follows thc at low frequency
    assert r.phase_deg[-1] < r.phase_deg[0]
    assert r.dominant_zeta == pytest.approx(float(pl.damping_ratio(r.dominant_pole)))
    assert r.peak_current_mA == pytest.approx(float(np.max(np.abs(r.step["i_mA"]))))
    assert r.droop_rad_per_lb == droop_rad_per_lb(s.closed_loop)


def test_a_strategy_unstable_in_free_space_is_refused_before_it_runs(designs):
    s = designs["rate"]
    unstable = dataclasses.replace(s, PG_choice=dataclasses.replace(
        s.PG_choice, closed_loop_poles=np.array([-3.0 + 0j, 0.5 + 0j])))
    with pytest.raises(UnstableDesignError, match="strategy rate is unstable in free space"):
        strategy_step(unstable, 0.1, 0.1, 1e-3)
