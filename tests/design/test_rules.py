"""The gain rules: each gain is where its stated rule puts it."""

import pytest

from hydroservo import design
from hydroservo.analysis import poles as pl
from hydroservo.analysis import rootlocus as rl
from hydroservo.catalog import NOMINAL
from hydroservo.sim.hybrid import build_model
from hydroservo.sim.simulate import simulate


def test_TG_rule_puts_a_double_real_root_at_the_breakaway():
    choice = design.rate_gain(NOMINAL)
    assert rl.is_double_root(choice.closed_loop_poles)


def test_PG_rule_gives_the_target_dominant_damping():
    g = design.gross_design(NOMINAL)
    dom = pl.dominant_poles(g.PG.closed_loop_poles)
    assert pl.damping_ratio(dom[0]) == pytest.approx(design.PG_TARGET_ZETA, abs=1e-6)


def test_force_gain_rules_keep_the_stated_gain_margin():
    for choice in (design.direct_force_gain(NOMINAL), design.computer_force_gain(NOMINAL)):
        k_max = rl.max_stable_gain(choice.open_loop, (1e-7, 10))
        assert choice.value * 10 ** (design.FORCE_GAIN_MARGIN_DB / 20) == pytest.approx(k_max)
        assert pl.min_damping(choice.closed_loop_poles) > 0


def test_worn_set_as_read_is_refused_as_unstable_in_contact():
    from hydroservo.catalog import WORN_AS_READ
    from hydroservo.errors import UnstableDesignError

    model = build_model(WORN_AS_READ, "fine")
    assert any(m.contact == 1 for m in model.unstable_poles())
    with pytest.raises(UnstableDesignError, match="in contact"):
        simulate(model, 0.1, 1e-3, model.initial_z(inputs={"thB": 0.01}))

