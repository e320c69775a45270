"""Whitney's quasi-static peg-in-hole conditions: clearance, two-point depth, wedging, jamming.

A rigid round peg (diameter ``d``, radius ``r = d/2``) in a round hole (diameter ``D``),
Coulomb friction ``mu`` at the contacts, insertion depth ``l``, tilt ``theta``; the
analysis of D. E. Whitney, "Quasi-static assembly of compliantly supported rigid parts"
(1982), written out here in the plane of the tilt with small angles (spec:
``popeye.md``). Every function takes numpy arrays (or scalars) and returns arrays.

Sign conventions (the derivation is in ``docs/popeye-fine-motion.md``): ``x`` lateral,
``z`` along the hole's axis, positive into the hole; the force ``(F_x, F_z)`` and moment
``M`` the support applies to the peg are referred to the centre of the peg's tip, ``M``
positive from ``+z`` towards ``+x`` (``tau = x F_z - z F_x``). Two-point contact with the
tip's corner on the ``-x`` wall and the hole's ``+x`` edge on the peg's side, ``l`` above
the tip; the mirror case by ``x -> -x``, ``M -> -M``.

Quasi-static balance with both contacts sliding (friction ``mu N`` against insertion):

    F_x = N_B - N_A,   F_z = mu (N_A + N_B),   M = -mu r N_A + (mu r + l) N_B

so ``M/(r F_z) = lam + mu (1 + lam) F_x/F_z`` with ``lam = l / (mu d)``, for
``|F_x/F_z| <= 1/mu`` (both ``N >= 0``). Wrenches beyond that line (larger moment for this
tilt) are held by the contacts inside their friction cones: jammed. In one-point contact
the peg slides while the lateral force lies inside the contact's friction cone,
``|F_x/F_z| < 1/mu``. The region where the peg slides in whatever the tilt's sign is the
parallelogram between the two two-point lines and the two one-point lines; its corners
are the single-contact sliding balances ``(-+1/mu, -+1)`` (the tip's corner alone) and
``(+-1/mu, +-(1 + 2 lam))`` (the hole's edge alone).
"""

from __future__ import annotations

import numpy as np

__all__ = ["clearance_ratio", "two_point_depth", "wedging_angle", "wedging_predicted",
           "jamming_lambda", "two_point_lines", "one_point_lines", "jamming_parallelogram",
           "inside_parallelogram", "two_point_contact_forces", "support_wrench_at_tip",
           "jamming_predicted", "jams_in_two_point", "damper_support_wrench",
           "jamming_predicted_damper", "damper_two_point_speed_ratio"]


def clearance_ratio(peg_diameter, hole_diameter):
    """``c = (D - d) / D``.

    Raises
    ------
    ValueError
        If a diameter is not positive or the peg is larger than the hole.
    """
    d = np.asarray(peg_diameter, dtype=float)
    D = np.asarray(hole_diameter, dtype=float)
    if np.any(~(d > 0)) or np.any(~(D > 0)):
        raise ValueError("the peg's and the hole's diameters must be positive")
    if np.any(d >= D):
        raise ValueError("the peg must be smaller than the hole (no clearance otherwise)")
    return (D - d) / D


def two_point_depth(clearance, hole_diameter, theta):
    """The depth of first two-point contact, small angles: ``l2 = c D / theta``.

    ``theta = 0`` gives ``inf`` (a peg square to the hole never touches both sides).
    """
    c = np.asarray(clearance, dtype=float)
    th = np.abs(np.asarray(theta, dtype=float))
    with np.errstate(divide="ignore"):
        return np.where(th > 0, c * np.asarray(hole_diameter, dtype=float)
                        / np.where(th > 0, th, 1.0), np.inf)


def wedging_angle(clearance, friction):
    """The tilt above which two-point contact wedges: ``theta_w = c / mu``.

    From the wedging condition ``l2 / d < mu`` with ``l2 = c D / theta`` and ``d ~ D``.
    Zero friction: ``inf`` (no wedging).
    """
    c = np.asarray(clearance, dtype=float)
    mu = np.asarray(friction, dtype=float)
    if np.any(c < 0) or np.any(mu < 0):
        raise ValueError("clearance and friction must not be negative")
    with np.errstate(divide="ignore"):
        return np.where(mu > 0, c / np.where(mu > 0, mu, 1.0), np.inf)


def wedging_predicted(clearance, friction, theta, peg_diameter=None, hole_diameter=None):
    """Whether two-point contact at tilt ``theta`` wedges.

    With the diameters: the exact form of the small-angle condition,
    ``l2 / d < mu`` with ``l2 = c D / theta``. Without: ``|theta| > c / mu``.
    """
    th = np.abs(np.asarray(theta, dtype=float))
    mu = np.asarray(friction, dtype=float)
    if peg_diameter is None or hole_diameter is None:
        return th > wedging_angle(clearance, friction)
    l2 = two_point_depth(clearance, hole_diameter, th)
    return l2 / np.asarray(peg_diameter, dtype=float) < mu


def jamming_lambda(depth, friction, peg_diameter):
    """``lam = l / (mu d)``, the shape of the jamming parallelogram."""
    mu = np.asarray(friction, dtype=float)
    if np.any(~(mu > 0)):
        raise ValueError("the jamming diagram needs a positive friction coefficient "
                         "(without friction nothing jams)")
    return np.asarray(depth, dtype=float) / (mu * np.asarray(peg_diameter, dtype=float))


def two_point_lines(fx_over_fz, lam, friction):
    """The two two-point lines at ``F_x/F_z``: ``(lower, upper)`` of ``M/(r F_z)``,
    ``+-lam + mu (1 + lam) F_x/F_z``."""
    fx = np.asarray(fx_over_fz, dtype=float)
    mu = np.asarray(friction, dtype=float)
    slope = mu * (1.0 + np.asarray(lam, dtype=float))
    return -lam + slope * fx, lam + slope * fx


def one_point_lines(friction):
    """The one-point lines: ``F_x/F_z = -1/mu`` and ``+1/mu``."""
    mu = np.asarray(friction, dtype=float)
    return -1.0 / mu, 1.0 / mu


def jamming_parallelogram(lam, friction):
    """The four corners ``(F_x/F_z, M/(r F_z))``, counter-clockwise from the lower left,
    shape ``(..., 4, 2)``."""
    lam = np.asarray(lam, dtype=float)
    mu = np.asarray(friction, dtype=float)
    lam, mu = np.broadcast_arrays(lam, mu)
    out = np.empty(lam.shape + (4, 2))
    out[..., 0, :] = np.stack([-1 / mu, -1 - 2 * lam], -1)
    out[..., 1, :] = np.stack([1 / mu, np.ones_like(lam)], -1)
    out[..., 2, :] = np.stack([1 / mu, 1 + 2 * lam], -1)
    out[..., 3, :] = np.stack([-1 / mu, -np.ones_like(lam)], -1)
    return out


def inside_parallelogram(fx_over_fz, m_over_rfz, lam, friction):
    """Whether the normalised wrench lies inside the parallelogram (the peg slides in)."""
    fx = np.asarray(fx_over_fz, dtype=float)
    m = np.asarray(m_over_rfz, dtype=float)
    low, high = two_point_lines(fx, lam, friction)
    left, right = one_point_lines(friction)
    return (fx > left) & (fx < right) & (m > low) & (m < high)


def two_point_contact_forces(fx, fz, depth, radius, friction):
    """The two contacts' normal forces ``(N_A, N_B)`` in sliding two-point contact.

    From the force balance: ``N_A = (F_z/mu - F_x)/2``, ``N_B = (F_z/mu + F_x)/2``; the
    moment they balance is ``-mu r N_A + (mu r + l) N_B``.
    """
    mu = np.asarray(friction, dtype=float)
    fz = np.asarray(fz, dtype=float)
    fx = np.asarray(fx, dtype=float)
    return (fz / mu - fx) / 2.0, (fz / mu + fx) / 2.0


def support_wrench_at_tip(lateral_error, lateral_stiffness, compliance_centre_height,
                          insertion_force):
    """The wrench a compliant support applies at the tip once the chamfer has taken up a
    lateral error ``e`` (the peg's tilt still the support's): ``F_x = K_x e`` (back
    towards the support's axis), ``M = L_c F_x`` (the force acts ``L_c`` above the tip),
    ``F_z`` the insertion force. Returns ``(F_x/F_z, M/(r F_z) * r)``, i.e.
    ``(F_x/F_z, M/F_z)``: divide the second by ``r``.
    """
    fx = np.asarray(lateral_stiffness, dtype=float) * np.asarray(lateral_error, dtype=float)
    fz = np.asarray(insertion_force, dtype=float)
    return fx / fz, np.asarray(compliance_centre_height, dtype=float) * fx / fz


def jamming_predicted(lateral_error, lateral_stiffness, compliance_centre_height,
                      insertion_force, peg_diameter, depth, friction):
    """Whether the support's wrench at two-point contact (depth ``l``) lies outside the
    parallelogram: Whitney's jamming verdict for the case."""
    fx, m_abs = support_wrench_at_tip(lateral_error, lateral_stiffness,
                                      compliance_centre_height, insertion_force)
    r = np.asarray(peg_diameter, dtype=float) / 2.0
    lam = jamming_lambda(depth, friction, peg_diameter)
    return ~inside_parallelogram(fx, m_abs / r, lam, friction)


def jams_in_two_point(fx_over_fz, m_over_rfz, lam, friction):
    """Whether the contacts hold the peg in two-point contact, for the tilt of the module's
    convention (tip's corner on the ``-x`` wall): the wrench at or beyond the upper
    two-point line, or the lateral force beyond a one-point line. (The parallelogram is
    this region and its mirror left out: the envelope for either tilt.)"""
    fx = np.asarray(fx_over_fz, dtype=float)
    _, high = two_point_lines(fx, lam, friction)
    left, right = one_point_lines(friction)
    return (np.asarray(m_over_rfz, dtype=float) >= high) | (fx <= left) | (fx >= right)


def damper_support_wrench(theta0, clearance, hole_diameter, peg_diameter, speed,
                          gains, compliance_centre_height):
    """The wrench FEEL's damper law applies at the tip at first two-point contact, in the
    module's convention (the tilt whose tip's corner is on the ``-x`` wall).

    A damper support (hand rate = commanded rate + ``G`` x the contacts' wrench) holds no
    static force: what it applies is what it takes to move the hand as the contacts move
    the peg. Pushing at ``speed``, the axial force is ``F_z = speed / G_z``. In two-point
    contact the tilt follows the geometry, ``theta = c D / l``, so at ``l2`` the peg
    straightens at ``omega = theta0 speed / l2`` and the hand's origin, ``L_c`` above the
    tip, moves towards ``-x`` at ``L_c omega``. The support resists both: a moment
    ``-omega / G_theta`` (against the straightening, negative in this convention) and a
    force ``F_x = +L_c omega / G_x``, whose moment at the tip is ``+L_c F_x``. The angular
    part keeps the wrench off the jamming side; the lateral part, acting ``L_c`` above the
    tip, pushes it there (a centre at the tip has none).

    Parameters
    ----------
    gains : (G_x, G_z, G_theta)
        in/s per lbf, in/s per lbf, rad/s per lbf in.

    Returns
    -------
    (F_x/F_z, M/(r F_z), l2)
    """
    gx, gz, gth = gains
    th = np.abs(np.asarray(theta0, dtype=float))
    l2 = two_point_depth(clearance, hole_diameter, th)
    fz = np.asarray(speed, dtype=float) / gz
    finite = np.isfinite(l2)
    omega = np.where(finite, th * speed / np.where(finite, l2, 1.0), 0.0)
    lc = np.asarray(compliance_centre_height, dtype=float)
    fx = lc * omega / gx
    # G_theta = 0: the hand cannot turn; the moment is what the contacts need (unbounded).
    with np.errstate(divide="ignore", invalid="ignore"):
        resist = np.where(omega > 0, -omega / gth, 0.0) if gth == 0 else -omega / gth
    m = resist + lc * fx
    r = np.asarray(peg_diameter, dtype=float) / 2
    return fx / fz, m / (r * fz), l2


def jamming_predicted_damper(theta0, clearance, hole_diameter, peg_diameter, friction,
                             speed, gains, compliance_centre_height):
    """Whitney's jamming verdict for a damper support: its wrench at first two-point
    contact (:func:`damper_support_wrench`) where the contacts hold it
    (:func:`jams_in_two_point`, at ``l2``). No tilt, no two-point contact; no friction,
    nothing holds: no jamming predicted."""
    fx, m, l2 = damper_support_wrench(theta0, clearance, hole_diameter, peg_diameter, speed,
                                      gains, compliance_centre_height)
    mu = np.asarray(friction, dtype=float)
    if np.any(mu < 0):
        raise ValueError("friction must not be negative")
    finite = np.isfinite(l2) & (mu > 0)
    mu_safe = np.where(mu > 0, mu, 1.0)
    lam = jamming_lambda(np.where(finite, l2, 1.0), mu_safe, peg_diameter)
    return finite & jams_in_two_point(fx, m, lam, mu_safe)


def damper_two_point_speed_ratio(theta0, clearance, hole_diameter, friction, gains,
                                 compliance_centre_height):
    """The insertion's speed in two-point contact over the commanded speed, for a damper
    support (FEEL's law), quasi-static, at first two-point contact. Ours, not Whitney's.

    In two-point contact the tilt follows the depth, ``theta = c D / l``, so advancing at
    ``v'`` the peg turns at ``omega = theta v' / l``. The damper turns the hand only under
    a moment, ``omega / G_theta``, and its origin, ``L_c`` above the tip, moves sideways at
    ``L_c omega`` only under ``F_x = L_c omega / G_x``, whose moment at the tip is
    ``L_c F_x``: together ``M = omega / G_eff``, ``1 / G_eff = 1 / G_theta + L_c**2 / G_x``.
    The contacts' couple ``N l = M`` carries it. The push pays for the damper's power and
    the two sliding contacts', ``F_z v' = M omega + 2 mu N v'``, so ``F_z = N (theta +
    2 mu)``, which the damper's axial axis balances by slowing, ``v' = v - G_z F_z``:

        v' / v = 1 / (1 + (2 mu + theta) theta G_z / (l**2 G_eff)),  l = c D / theta.

    The ``theta`` term is there without friction (turning the damper costs push); the
    ``2 mu`` term is friction's. It is what a damper support adds to Whitney's jamming:
    the faster the peg must turn (large tilt, small clearance), the larger the couple the
    contacts must carry, and their friction grows with it. No tilt: 1.

    Parameters
    ----------
    gains : (G_x, G_z, G_theta)
        in/s per lbf, in/s per lbf, rad/s per lbf in. ``G_theta = 0`` (a hand that does
        not turn): 0 where there is two-point contact (the couple is unbounded).
    """
    gx, gz, gth = gains
    th = np.abs(np.asarray(theta0, dtype=float))
    mu = np.asarray(friction, dtype=float)
    l2 = two_point_depth(clearance, hole_diameter, th)
    lc = np.asarray(compliance_centre_height, dtype=float)
    finite = np.isfinite(l2) & (th > 0)
    if gth <= 0:
        return np.where(finite, 0.0, 1.0)
    inv_geff = 1.0 / gth + (lc ** 2 / gx if gx > 0 else np.inf)
    l_safe = np.where(finite, l2, 1.0)
    return np.where(finite, 1.0 / (1.0 + (2.0 * mu + th) * th * gz * inv_geff
                                   / l_safe ** 2), 1.0)
