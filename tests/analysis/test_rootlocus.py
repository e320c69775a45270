"""Root-locus helpers against closed-form cases (hydroservo.analysis.rootlocus, plots)."""

import doctest

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hydroservo.analysis.rootlocus as rl
import hydroservo.plots.rootlocus as prl
from hydroservo.analysis.poles import damping_ratio, dominant_poles, natural_frequency, pole_table
from hydroservo.analysis.rootlocus import (
    breakaway_gain,
    breakaway_points,
    closed_loop_poles,
    gain_for_damping,
    is_double_root,
    max_stable_gain,
    root_locus_data,
)
from hydroservo.plots.rootlocus import pole_zero_plot, root_locus_plot

S = ct.tf("s")
SECOND = 1 / (S * (S + 2))  # 1 / (s (s + 2))
THIRD = 1 / (S * (S + 1) * (S + 2))  # 1 / (s (s + 1) (s + 2))
WITH_ZERO = (S + 2) / (S * (S + 1))  # locus: circle |s + 2| = sqrt 2


def _rate_loop():
    """The rig's gross-motion rate loop (servovalve, hydraulics, tach lag, lead/lag), order 6,
    from the thesis's Table 3-1 values, as a state-space system."""
    wV, zV, KH, wH, zH, wF, wD, wG = 502.0, 0.5, 2.3, 39.286, 0.5, 490.0, 29.53, 628.3
    valve = wV**2 / (S**2 + 2 * zV * wV * S + wV**2)
    hyd = KH * wH**2 / (S**2 + 2 * zH * wH * S + wH**2)
    lead_lag = (wG / wD) * (S + wD) / (S + wG)
    tach = wF / (S + wF)
    return ct.ss(valve * hyd * tach * lead_lag)


# ---------------------------------------------------------------- closed-loop poles


@pytest.mark.parametrize("L", [THIRD, ct.ss(THIRD), WITH_ZERO, ct.ss(WITH_ZERO)])
@pytest.mark.parametrize("k", [0.1, 1.0, 7.5])
def test_closed_loop_poles_equal_poles_of_control_feedback(L, k):
    expected = np.sort_complex(ct.poles(ct.feedback(k * L, 1)))
    np.testing.assert_allclose(closed_loop_poles(L, k), expected, atol=1e-9)


def test_closed_loop_poles_of_biproper_loop_include_feedthrough():
    L = (S + 2) / (S + 1)  # 1 + K L = 0  ->  s = -(1 + 2K) / (1 + K)
    for k in (0.5, 3.0):
        np.testing.assert_allclose(closed_loop_poles(L, k), [-(1 + 2 * k) / (1 + k)])


def test_closed_loop_poles_raise_where_one_plus_k_d_vanishes():
    with pytest.raises(ValueError, match="not proper"):
        closed_loop_poles(-(S + 2) / (S + 1), 1.0)


def test_closed_loop_poles_of_array_of_gains_have_one_row_per_gain():
    p = closed_loop_poles(THIRD, [0.0, 1.0, 6.0])
    assert p.shape == (3, 3)
    np.testing.assert_allclose(p[0], [-2, -1, 0], atol=1e-12)


def test_closed_loop_poles_of_rate_loop_are_roots_of_one_plus_k_l():
    L = _rate_loop()
    for k in (0.05, 0.5, 2.0):
        for p in closed_loop_poles(L, k):
            assert abs(1 + k * L(p)) < 1e-6


@settings(max_examples=25, deadline=None)
@given(
    a=st.floats(0.1, 50.0),
    b=st.floats(0.1, 50.0),
    z=st.floats(0.1, 50.0),
    k=st.floats(1e-3, 1e3),
)
def test_closed_loop_poles_are_roots_of_characteristic_equation(a, b, z, k):
    num, den = [1.0, z], np.polymul([1.0, a, 0.0], [1.0, b])  # (s + z) / (s (s + a) (s + b))
    for p in closed_loop_poles(ct.ss(ct.tf(num, den)), k):
        d, n = np.polyval(den, p), k * np.polyval(num, p)
        scale = np.polyval(np.abs(den), abs(p)) + k * np.polyval(np.abs(num), abs(p))
        assert abs(d + n) < 1e-9 * scale


def test_mimo_and_discrete_loops_are_refused():
    with pytest.raises(ValueError, match="SISO"):
        closed_loop_poles(ct.rss(2, 2, 2), 1.0)
    with pytest.raises(ValueError, match="continuous"):
        closed_loop_poles(ct.tf([1], [1, -0.5], 0.1), 1.0)


# ---------------------------------------------------------------- breakaway


def test_second_order_breakaway_is_at_minus_one_with_gain_one():
    bp = breakaway_points(SECOND)
    assert bp.size == 1
    assert bp["s"][0] == pytest.approx(-1.0, abs=1e-12)
    assert bp["gain"][0] == pytest.approx(1.0, rel=1e-12)


def test_third_order_breakaway_is_at_minus_one_plus_inverse_sqrt3():
    bp = breakaway_points(THIRD)  # the other root of N D' - N' D, -1 - 1/sqrt3, has K < 0
    assert bp.size == 1
    assert bp["s"][0] == pytest.approx(-1 + 1 / np.sqrt(3), abs=1e-12)
    assert bp["gain"][0] == pytest.approx(2 / (3 * np.sqrt(3)), rel=1e-10)  # 0.3849


def test_zero_gives_breakaway_and_break_in_on_circle_around_it():
    for L in (WITH_ZERO, ct.ss(WITH_ZERO)):  # ss -> tf leaves a spurious leading coefficient
        bp = breakaway_points(L)
        np.testing.assert_allclose(bp["s"], [-2 - np.sqrt(2), -2 + np.sqrt(2)], rtol=1e-10)
        np.testing.assert_allclose(bp["gain"], [3 + 2 * np.sqrt(2), 3 - 2 * np.sqrt(2)], rtol=1e-9)


def test_breakaway_gain_between_poles_matches_closed_form():
    assert breakaway_gain(SECOND, between=(-2, 0)) == pytest.approx(1.0, rel=1e-12)
    assert breakaway_gain(THIRD, between=(0, -1)) == pytest.approx(0.3849, abs=1e-4)
    assert breakaway_gain(WITH_ZERO, near=-3.5) == pytest.approx(3 + 2 * np.sqrt(2), rel=1e-9)


@pytest.mark.parametrize(
    ("L", "s"), [(SECOND, -1.0), (THIRD, -1 + 1 / np.sqrt(3)), (WITH_ZERO, -2 + np.sqrt(2))]
)
def test_closed_loop_has_double_real_root_at_breakaway_gain(L, s):
    k = breakaway_gain(L, near=s)
    poles = closed_loop_poles(L, k)
    assert is_double_root(poles, at=s)
    assert not is_double_root(closed_loop_poles(L, 0.9 * k), at=s)
    assert not is_double_root(closed_loop_poles(L, 1.1 * k), at=s)


def test_hydraulic_poles_of_rate_loop_meet_as_a_double_real_root():
    L = _rate_loop()
    k = breakaway_gain(L, near=-39.286 * 0.5 * 2)  # the complex hydraulic pair comes down here
    s = breakaway_points(L)["s"]
    assert is_double_root(closed_loop_poles(L, k), at=s[np.argmin(np.abs(s + 39.3))])
    assert k == pytest.approx(breakaway_gain(ct.tf(L), near=-80.0), rel=1e-9)


def test_breakaway_gain_raises_when_segment_holds_no_breakaway():
    with pytest.raises(ValueError, match="no branches meet"):
        breakaway_gain(THIRD, between=(-2, -1))  # not on the locus
    with pytest.raises(ValueError, match="meet"):
        breakaway_gain(1 / (S + 1), near=-1.0)  # first order: no meeting at all


def test_breakaway_gain_needs_exactly_one_of_between_and_near():
    with pytest.raises(ValueError, match="exactly one"):
        breakaway_gain(SECOND)
    with pytest.raises(ValueError, match="exactly one"):
        breakaway_gain(SECOND, between=(-2, 0), near=-1)
    with pytest.raises(ValueError, match="real-axis"):
        breakaway_gain(SECOND, between=(-1 + 1j, -1 - 1j))


def test_is_double_root_needs_two_coincident_real_poles():
    assert is_double_root([-1 + 1e-9j, -1 - 1e-9j, -3])
    assert not is_double_root([-1 + 0.1j, -1 - 0.1j])
    assert not is_double_root([-1.0, -1.1, -3.0])
    assert not is_double_root([-1.0, -1.0], at=-2.0)


# ---------------------------------------------------------------- dominant poles, damping


def test_dominant_poles_are_the_complex_pair_when_it_is_slowest():
    dom = dominant_poles([-10, -2 + 3j, -2 - 3j, -5])
    np.testing.assert_array_equal(dom, [-2 + 3j, -2 - 3j])


def test_dominant_pole_is_the_real_pole_when_it_is_slowest():
    np.testing.assert_array_equal(dominant_poles([-0.5, -2 + 3j, -2 - 3j]), [-0.5])


def test_dominant_poles_skip_a_pole_cancelled_by_a_near_zero():
    poles = [-1.01, -20, -5 + 5j, -5 - 5j]
    np.testing.assert_array_equal(dominant_poles(poles), [-1.01])
    dom = dominant_poles(poles, zeros=[-1.0], cancel_tol=0.05)
    np.testing.assert_array_equal(dom, [-5 + 5j, -5 - 5j])
    with pytest.raises(ValueError, match="both"):
        dominant_poles(poles, zeros=[-1.0])


def test_damping_ratio_and_natural_frequency_of_pole():
    assert damping_ratio(-3 + 4j) == pytest.approx(0.6)
    assert natural_frequency(-3 + 4j) == pytest.approx(5.0)
    assert damping_ratio(-2.0) == 1.0
    assert damping_ratio(2.0) == -1.0
    assert np.isnan(damping_ratio(0.0))
    np.testing.assert_allclose(damping_ratio([-1j, -1 + 0j]), [0.0, 1.0])


def test_pole_table_is_sorted_slowest_first_with_time_constants():
    rows = pole_table([-10, -3 - 4j, -3 + 4j, 0.5])
    assert [r["re"] for r in rows] == [0.5, -3.0, -3.0, -10.0]
    assert rows[1]["im"] == 4.0
    assert rows[1]["wn_rad_s"] == pytest.approx(5.0)
    assert rows[1]["zeta"] == pytest.approx(0.6)
    assert rows[1]["tau_s"] == pytest.approx(1 / 3)
    assert rows[0]["tau_s"] == pytest.approx(-2.0)  # growing mode
    assert set(rows[0]) == {"re", "im", "wn_rad_s", "zeta", "tau_s"}


@pytest.mark.parametrize("a", [1.0, 2.0, 5.0])
@pytest.mark.parametrize("zeta", [0.5, 0.7, 0.8])
def test_gain_for_damping_of_s_s_plus_a_is_a_over_two_zeta_squared(a, zeta):
    L = 1 / (S * (S + a))
    assert gain_for_damping(L, zeta) == pytest.approx((a / (2 * zeta)) ** 2, rel=1e-9)


def test_gain_for_damping_of_third_order_gives_that_damping_to_dominant_pair():
    # (s^2 + w s + w^2)(s + c) = s^3 + 3 s^2 + 2 s + K  ->  w = 2/3, c = 7/3, K = c w^2 = 28/27
    k = gain_for_damping(ct.ss(THIRD), 0.5)
    assert k == pytest.approx(28 / 27, rel=1e-9)
    dom = dominant_poles(closed_loop_poles(THIRD, k))
    assert dom.size == 2 and damping_ratio(dom[0]) == pytest.approx(0.5, abs=1e-9)


def test_gain_for_damping_picks_smallest_or_largest_of_two_crossings():
    # On the circle of WITH_ZERO the damping falls to 1/sqrt2 and rises back to 1:
    # zeta = (1 + K) / (2 sqrt(2 K)), so zeta = 0.8 at K^2 - 3.12 K + 1 = 0.
    lo, hi = np.sort(np.roots([1, -3.12, 1]))
    assert gain_for_damping(WITH_ZERO, 0.8) == pytest.approx(lo, rel=1e-9)
    assert gain_for_damping(WITH_ZERO, 0.8, which="largest") == pytest.approx(hi, rel=1e-9)


def test_gain_for_damping_raises_when_damping_is_unreachable():
    with pytest.raises(ValueError, match="damping"):
        gain_for_damping(WITH_ZERO, 0.6)  # the circle never gets below 1/sqrt2
    with pytest.raises(ValueError, match="damping"):
        gain_for_damping(1 / (S + 1), 0.7)  # one real pole: always 1
    with pytest.raises(ValueError, match="breakaway_gain"):
        gain_for_damping(SECOND, 1.0)


def test_gain_for_damping_within_given_gain_range_only():
    with pytest.raises(ValueError, match="no gain in"):
        gain_for_damping(SECOND, 0.7, gain_range=(0.01, 1.5))  # K = 2.04 is outside
    assert gain_for_damping(SECOND, 0.7, gain_range=(0.01, 3)) == pytest.approx(1 / 0.49)


def test_max_stable_gain_of_third_order_is_routh_six():
    assert max_stable_gain(THIRD) == pytest.approx(6.0, rel=1e-10)
    assert max_stable_gain(ct.ss(THIRD), gain_range=(0.1, 100)) == pytest.approx(6.0, rel=1e-10)


def test_max_stable_gain_of_triple_lag_is_eight():
    assert max_stable_gain(1 / (S + 1) ** 3) == pytest.approx(8.0, rel=1e-10)


def test_max_stable_gain_is_infinite_for_second_order():
    assert max_stable_gain(SECOND) == np.inf


def test_max_stable_gain_raises_when_never_stable():
    with pytest.raises(ValueError, match="unstable at every gain"):
        max_stable_gain(1 / (S - 1) ** 2)


# ---------------------------------------------------------------- root-locus data


def test_root_locus_data_starts_at_open_loop_poles_and_holds_breakaway_gain():
    data = root_locus_data(THIRD)
    assert data.gains[0] == 0.0 and np.all(np.diff(data.gains) > 0)
    assert data.loci.shape == (data.gains.size, 3)
    np.testing.assert_allclose(np.sort_complex(data.loci[0]), [-2, -1, 0], atol=1e-12)
    assert np.any(np.isclose(data.gains, 2 / (3 * np.sqrt(3)), rtol=1e-12))
    assert data.gains[-1] > 6.0  # reaches past the loss of stability


def test_root_locus_branches_are_continuous():
    for L in (THIRD, WITH_ZERO, _rate_loop()):
        data = root_locus_data(L)
        scale = np.abs(data.open_loop_poles).max()
        step = np.abs(np.diff(data.loci, axis=0))
        size = np.maximum(np.abs(data.loci[1:]), scale)
        assert np.all(step <= 0.05 * size)


def test_root_locus_data_at_given_gains_matches_control_root_locus_map():
    gains = np.linspace(0.0, 10.0, 41)
    ours = root_locus_data(THIRD, gains=gains)
    theirs = ct.root_locus_map(THIRD, gains=gains)
    for a, b in zip(ours.loci, theirs.loci, strict=True):
        np.testing.assert_allclose(np.sort_complex(a), np.sort_complex(b), atol=1e-7)
    np.testing.assert_allclose(ours.gains, gains)


# ---------------------------------------------------------------- docs and plots


@pytest.mark.parametrize("module", [rl, prl])
def test_docstring_examples_run(module):
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


def test_root_locus_plot_draws_png_with_marked_gain_labels(tmp_path):
    data = root_locus_data(_rate_loop())
    fig = root_locus_plot(
        data,
        marked_gains=[0.5],
        gain_label="TG",
        gain_format=".2f",
        title="rate loop",
        zeta_lines=(0.7, 0.8),
    )
    path = tmp_path / "rate_locus.png"
    fig.savefig(path, dpi=60)
    assert path.stat().st_size > 1000
    ax = fig.axes[0]
    assert "TG = 0.50" in [t.get_text() for t in ax.get_legend().get_texts()]
    assert ax.get_xlabel() == "Real part (rad/s)"
    assert ax.get_ylabel() == "Imaginary part (rad/s)"


def test_pole_zero_plot_draws_png(tmp_path):
    fig = pole_zero_plot([-1 + 2j, -1 - 2j, -5], zeros=[-3], zeta_lines=0.7, title="poles")
    fig.savefig(tmp_path / "pz.png", dpi=60)
    assert (tmp_path / "pz.png").stat().st_size > 1000
