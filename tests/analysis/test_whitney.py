"""Whitney's quasi-static conditions: the identities of the force and moment balance."""

import numpy as np
import pytest

from hydroservo.analysis import whitney as w

RNG = np.random.default_rng(26)


def test_clearance_ratio_and_refusals():
    assert w.clearance_ratio(0.99, 1.0) == pytest.approx(0.01)
    with pytest.raises(ValueError, match="smaller than the hole"):
        w.clearance_ratio(1.01, 1.0)
    with pytest.raises(ValueError, match="not be negative"):
        w.wedging_angle(0.01, -0.1)


def test_two_point_depth_is_the_small_angle_geometry():
    # A peg of length l tilted by theta spans l sin(theta) + d cos(theta) across: it meets
    # both walls when that equals D. For small theta, l = (D - d)/theta = c D / theta.
    d, D = 1.0, 1.002
    theta = 1e-4
    l2 = w.two_point_depth(w.clearance_ratio(d, D), D, theta)
    exact = (D - d * np.cos(theta)) / np.sin(theta)
    assert l2 == pytest.approx(exact, rel=1e-3)
    assert np.isinf(w.two_point_depth(0.01, 1.0, 0.0))


def test_wedging_boundary_is_c_over_mu():
    c, mu, D = 0.004, 0.25, 1.0
    th_w = w.wedging_angle(c, mu)
    assert th_w == pytest.approx(c / mu)
    # On either side of the boundary the two forms of the condition agree: l2/d < mu.
    d = D * (1 - c)
    for th, expect in ((th_w * 0.99, False), (th_w * 1.01 / (1 - c), True)):
        assert bool(w.wedging_predicted(c, mu, th)) is bool(th > th_w)
        assert bool(w.wedging_predicted(c, mu, th, d, D)) is expect


def test_corners_are_the_single_contact_balances():
    mu, lam, r = 0.3, 1.7, 0.5
    l = lam * mu * 2 * r
    corners = w.jamming_parallelogram(lam, mu)
    # Tip's corner alone, sliding: N_A = 1, F_x = -1, F_z = mu, M = -mu r.
    np.testing.assert_allclose(corners[3], [-1 / mu, -mu * r / (r * mu)])
    # Hole's edge alone, sliding: N_B = 1, F_x = 1, F_z = mu, M = mu r + l.
    np.testing.assert_allclose(corners[2], [1 / mu, (mu * r + l) / (r * mu)])
    # The mirror corners.
    np.testing.assert_allclose(corners[1], -corners[3])
    np.testing.assert_allclose(corners[0], -corners[2])
    # Each corner lies on one two-point line and one one-point line.
    low, high = w.two_point_lines(corners[:, 0], lam, mu)
    on_two = np.isclose(corners[:, 1], low) | np.isclose(corners[:, 1], high)
    assert on_two.all()
    assert np.allclose(np.abs(corners[:, 0]), 1 / mu)


def test_two_point_line_is_the_balance_of_nonnegative_contact_forces():
    mu, r = 0.2 + 0.6 * RNG.random(50), 0.5
    l = 3 * RNG.random(50)
    fz = 1 + RNG.random(50)
    fx = (2 * RNG.random(50) - 1) * fz / mu  # |F_x/F_z| <= 1/mu: both N >= 0
    NA, NB = w.two_point_contact_forces(fx, fz, l, r, mu)
    assert (NA >= 0).all() and (NB >= 0).all()
    np.testing.assert_allclose(NB - NA, fx)
    np.testing.assert_allclose(mu * (NA + NB), fz)
    M = -mu * r * NA + (mu * r + l) * NB
    lam = w.jamming_lambda(l, mu, 2 * r)
    _, high = w.two_point_lines(fx / fz, lam, mu)
    np.testing.assert_allclose(M / (r * fz), high)


def test_a_compliance_centre_at_the_tip_jams_only_beyond_the_lower_line():
    # With L_c = 0 the support applies no moment at the tip: the wrench lies on m = 0,
    # inside while |F_x/F_z| < lam / (mu (1 + lam)) (where the lower two-point line crosses
    # m = 0), which tends to the one-point line 1/mu as the depth grows (Whitney's point:
    # a centre at the tip keeps the peg square, so two-point contact comes deep).
    mu, d, kx, fz = 0.3, 1.0, 100.0, 10.0
    for l in (0.2, 2.0, 200.0):
        lam = w.jamming_lambda(l, mu, d)
        edge = lam / (mu * (1 + lam)) * fz / kx
        assert not w.jamming_predicted(0.99 * edge, kx, 0.0, fz, d, l, mu)
        assert w.jamming_predicted(1.01 * edge, kx, 0.0, fz, d, l, mu)
    # A centre above the tip turns the same lateral force into a moment beyond the upper
    # line (l = 0.2: lam = 0.67, the moment 20/0.5 times F_x/F_z): jammed.
    lam = w.jamming_lambda(0.2, mu, d)
    edge_02 = lam / (mu * (1 + lam)) * fz / kx
    assert w.jamming_predicted(0.5 * edge_02, kx, 20.0, fz, d, 0.2, mu)
    lam = w.jamming_lambda(200.0, mu, d)
    edge = lam / (mu * (1 + lam)) * fz / kx
    assert edge * kx / fz == pytest.approx(1 / mu, rel=1e-2)


def test_inside_the_parallelogram_never_jams_for_either_tilt():
    mu, lam = 0.25, 1.3
    fx = (2 * RNG.random(400) - 1) / mu
    m = (2 * RNG.random(400) - 1) * 8
    inside = w.inside_parallelogram(fx, m, lam, mu)
    assert inside.any()
    # This tilt and its mirror (x -> -x, M -> -M).
    assert not (inside & w.jams_in_two_point(fx, m, lam, mu)).any()
    assert not (inside & w.jams_in_two_point(-fx, -m, lam, mu)).any()


def test_damper_support_wrench_balances():
    th, c, D, d, v = 0.01, 0.004, 1.0, 0.996, 1.0
    gx, gz, gth = 0.2, 0.25, 1e-3
    fx0, m0, l2 = w.damper_support_wrench(th, c, D, d, v, (gx, gz, gth), 0.0)
    assert l2 == pytest.approx(c * D / th)
    omega = th * v / l2
    # Centre at the tip: no lateral force, the moment only resists the straightening.
    assert fx0 == 0.0
    assert m0 == pytest.approx(-omega / gth / (d / 2 * v / gz))
    assert not w.jamming_predicted_damper(th, c, D, d, 0.3, v, (gx, gz, gth), 0.0)
    # A centre high above the tip with a stiff rotation (large G_theta): the lateral
    # resistance's moment L_c F_x dominates and the wrench crosses the upper line.
    assert w.jamming_predicted_damper(th, c, D, d, 0.3, v, (gx, gz, 10.0), 30.0)
    assert not w.jamming_predicted_damper(0.0, c, D, d, 0.3, v, (gx, gz, 10.0), 30.0)


def test_the_dampers_two_point_speed_balances_its_push_against_turning_and_friction():
    c, D, lc, v = 0.004, 1.004, 4.0, 1.0
    gains = (0.24, 0.25, 8.7e-4)
    theta = np.array([0.005, 0.02, 0.05])
    mu = np.array([0.05, 0.2, 0.8])
    ratio = w.damper_two_point_speed_ratio(theta, c, D, mu, gains, lc)
    # The balance it solves: the peg at v' turns at theta v'/l, the damper's couple for
    # that, N l = M; the push pays the damper's power M omega and both contacts'
    # friction 2 mu N v', and slows the axial axis: v' = v - G_z F_z.
    vp = ratio * v
    l = c * D / theta
    omega = theta * vp / l
    m = omega * (1 / gains[2] + lc ** 2 / gains[0])
    n = m / l
    fz = (m * omega + 2 * mu * n * vp) / vp
    assert np.allclose(vp, v - gains[1] * fz, rtol=1e-12)
    # No tilt: full speed; more friction or more tilt: slower.
    assert w.damper_two_point_speed_ratio(0.0, c, D, 0.5, gains, lc) == 1.0
    assert np.all(np.diff(w.damper_two_point_speed_ratio(0.03, c, D, mu, gains, lc)) < 0)
    assert np.all(np.diff(ratio) < 0)
