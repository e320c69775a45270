"""Re-tuning by the design rules (hydroservo.design.retune): each gain is its rule's."""

import pytest

from hydroservo.analysis import limitcycle as lc
from hydroservo.analysis.poles import damping_ratio, dominant_poles, min_damping
from hydroservo.catalog import load_parameters
from hydroservo.computer.scaling import physical_fg
from hydroservo.design import rules
from hydroservo.design.retune import FORCE_SHIFTS, retune


@pytest.mark.parametrize("name", ["worn-as-read", "worn", "worn-calibrated", "nominal"])
def test_each_gain_is_its_rule(name):
    p = load_parameters(name)
    r = retune(p)
    tg, pg, fg = r.gains
    if p.zH < 1:
        assert tg.after == rules.rate_gain(p).value
    else:  # real hydraulic poles: no breakaway, TG kept
        assert tg.after == p.TG and "kept" in tg.rule
    assert pg.after == rules.position_gain(p, tg.after).value
    zeta = damping_ratio(dominant_poles(r.free_after))
    assert zeta == pytest.approx(rules.PG_TARGET_ZETA, abs=1e-3)
    # FG: a force shift's FG, within the margin and below 2 LSB; the next shift up is not
    iface = r.after.interface
    assert fg.after == physical_fg(iface, r.fg_shift)
    assert fg.after <= rules.computer_force_gain(r.after.replace(FG=p.FG)).value
    assert not lc.rule_predicts_limit_cycle(r.after, iface).limit_cycle
    if r.fg_shift - 1 in FORCE_SHIFTS:
        bigger = physical_fg(iface, r.fg_shift - 1)
        assert bigger > r.fg_margin or bigger >= r.fg_two_lsb
    assert (r.after.TG, r.after.PG, r.after.FG) == (tg.after, pg.after, fg.after)


def test_retuning_the_set_as_read_makes_it_stable_in_contact():
    """The thesis's worn-seal story: the gains as read leave the contact loop unstable; the
    rules' gains on the same plant do not."""
    r = retune(load_parameters("worn-as-read"))
    assert min_damping(r.contact_before) < 0 < min_damping(r.contact_after)
