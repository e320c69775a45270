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


@pytest.mark.parametrize("zeta", [0.3, 0.1])
def test_a_retuning_whose_loop_is_unstable_is_refused_with_its_poles(zeta):
    """At low target damping PG grows until the contact loop's pair crosses the axis: the
    rules' answer is refused (with the poles), never returned as a set to write."""
    from hydroservo.errors import UnstableDesignError

    with pytest.raises(UnstableDesignError, match=r"in contact: [0-9.]+ ± [0-9.]+j") as err:
        retune(load_parameters("worn-calibrated"), zeta=zeta)
    assert f"zeta {zeta:g}" in str(err.value) and "not returned or written" in str(err.value)


@pytest.mark.parametrize("zeta", [0.0, -0.5, 1.0, 3.0, float("nan"), float("inf")])
def test_a_target_damping_outside_the_rules_range_is_refused(zeta):
    from hydroservo.errors import DesignError

    with pytest.raises(DesignError, match="from 0.05 to 0.99"):
        retune(load_parameters("worn-calibrated"), zeta=zeta)
