"""The tachometer-quality study: the lead zero as far left as the tach lag allows, the loops
re-designed at a tach lag, and the sweep's checks."""

from __future__ import annotations

import math

import pytest

from hydroservo.analysis import rootlocus as rl
from hydroservo.catalog import NOMINAL
from hydroservo.design import rules
from hydroservo.design.tach_quality import (
    POPEYE_BANDWIDTH_HZ,
    tach_design,
    tach_sweep,
    wD_limit,
    wF_for_bandwidth,
)
from hydroservo.model import loops


def _meets(p) -> bool:
    return len(rl.breakaway_points(loops.rate_loop_open(p))) > 0


def test_the_lead_zero_limit_is_the_last_wD_with_a_breakaway():
    limit = wD_limit(NOMINAL, rtol=1e-6)
    assert _meets(NOMINAL.replace(wD=limit))
    if limit < NOMINAL.wG * (1 - 1e-6):  # else the lag pole itself bounds it
        assert not _meets(NOMINAL.replace(wD=limit * (1 + 1e-4)))


def test_a_design_at_the_rigs_lead_zero_is_the_rigs_design():
    row = tach_design(NOMINAL, NOMINAL.wF, wD_fraction=NOMINAL.wD / wD_limit(NOMINAL))
    g = rules.gross_design(NOMINAL)
    assert row["TG"] == pytest.approx(g.TG.value, rel=1e-6)
    assert row["PG"] == pytest.approx(g.PG.value, rel=1e-6)
    assert set(row) == {"wF_rad_s", "wD_limit_rad_s", "wD_rad_s", "TG", "PG", "bandwidth_hz",
                        "phase90_hz", "dominant_zeta", "design"}


def test_a_goal_reached_nowhere_or_at_the_first_lag_has_no_wF():
    assert math.isnan(wF_for_bandwidth(NOMINAL, [100.0, 200.0], [3.0, 4.0], 10.0))
    assert math.isnan(wF_for_bandwidth(NOMINAL, [100.0, 200.0], [12.0, 14.0], 10.0))


def test_a_short_sweep_checks_the_rule_and_reports_its_columns():
    values = [NOMINAL.wF, 2 * NOMINAL.wF]
    sweep = tach_sweep(NOMINAL, values, goal_hz=1e6)  # out of reach: no root to find
    assert sweep.column("wF_rad_s") == values and len(sweep.bandwidth_hz_below) == 2
    assert math.isnan(sweep.wF_for_goal_rad_s) and sweep.goal_hz == 1e6
    assert sweep.bandwidth_rises_toward_wD_rule
    assert sweep.set_wD_fraction == pytest.approx(NOMINAL.wD / sweep.rows[0]["wD_limit_rad_s"])
    assert POPEYE_BANDWIDTH_HZ == 10.0
