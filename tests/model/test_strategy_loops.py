"""The strategies as loops of the one servo: each one's parameter set, its closed loop, and
the open loops its rules close, with the tach lag alone realised exactly."""

from __future__ import annotations

import numpy as np
import pytest

from hydroservo.catalog import NOMINAL
from hydroservo.model import loops
from hydroservo.model.strategy_loops import (
    STRATEGIES,
    STRATEGY_LABELS,
    STRATEGY_RATE,
    pressure_loop_open,
    strategy_loop,
    strategy_params,
    strategy_position_loop_open,
    tach_rate_loop_open,
)


def test_every_strategy_has_a_label_and_a_rate_path():
    assert tuple(STRATEGY_LABELS) == tuple(STRATEGY_RATE) == STRATEGIES
    assert [STRATEGY_LABELS[k][:3] for k in STRATEGIES] == ["(a)", "(b)", "(c)", "(d)"]


def test_the_sets_leave_the_force_path_out_and_set_the_gains():
    none = strategy_params(NOMINAL, "none", 0.5, PG=20.0, PF=1e-3)
    assert (none.TG, none.PG, none.PF, none.FG1) == (0.0, 20.0, 1e-3, 0.0)
    rig = strategy_params(NOMINAL, "leadlag", 0.5, PG=20.0)
    assert (rig.TG, rig.wD, rig.wG, rig.wF) == (0.5, NOMINAL.wD, NOMINAL.wG, NOMINAL.wF)
    with pytest.raises(ValueError, match="rate must be"):
        strategy_params(NOMINAL, "lead", 0.5)


def test_the_tach_lag_alone_is_the_lead_lag_cancelled():
    q = strategy_params(NOMINAL, "tach", 0.5)
    assert (q.wD, q.wG, q.wF) == (0.5 * NOMINAL.wF, NOMINAL.wF, 0.5 * NOMINAL.wF)
    # the rate path is TG wF/(s + wF): its pole is at -wF, the decoupled lag removed
    L = tach_rate_loop_open(NOMINAL)
    assert "iL" not in L.state_labels and L.nstates == 5
    assert np.any(np.isclose(L.poles(), -NOMINAL.wF, rtol=1e-9))


def test_the_closed_loop_is_the_servo_of_the_strategys_set():
    sys = strategy_loop(NOMINAL, "leadlag", 0.5, 20.0)
    ref = loops.servo_loop(strategy_params(NOMINAL, "leadlag", 0.5, 20.0))
    assert list(sys.output_labels) == list(ref.output_labels)
    np.testing.assert_allclose(np.sort_complex(sys.poles()), np.sort_complex(ref.poles()))


def test_the_pressure_loop_holds_a_pressure_without_motion():
    L = pressure_loop_open(NOMINAL, 0.5)
    assert list(L.input_labels) == ["u"] and list(L.output_labels) == ["dP"]
    assert "iL" not in L.state_labels
    assert np.isclose(np.abs(L.zeros()), 0.0, atol=1e-6).any()  # a zero at the origin


def test_the_position_loop_drops_the_unseen_lag_only_where_no_signal_sees_it():
    assert "iL" not in strategy_position_loop_open(NOMINAL, "none", 0.0).state_labels
    assert "iL" in strategy_position_loop_open(NOMINAL, "leadlag", 0.5).state_labels
