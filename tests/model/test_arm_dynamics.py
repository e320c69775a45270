"""The compiled arm dynamics equal pinocchio's to round-off over random poses, and obey
the identities of a rigid-body model (M symmetric positive definite, M qdd + b = tau)."""

from __future__ import annotations

import numpy as np
import pytest

from hydroservo.arm import POPEYE, joint_limits_rad
from hydroservo.model import arm_dynamics as ad

pin_model = pytest.importorskip("pinocchio", reason="pinocchio (`pin`, the arm extra)")
from hydroservo.model import arm_pinocchio as ap  # noqa: E402

#: Round-off: relative to the largest entry (the sums of a 6-joint chain, a few ulps each).
RTOL = 1e-12


def _poses(n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = np.array(joint_limits_rad(POPEYE)).T
    # Beyond the limits too: the dynamics hold at every angle.
    return [(rng.uniform(lo - 1, hi + 1), rng.uniform(-6, 6, 6), rng.uniform(-5e3, 5e3, 6))
            for _ in range(n)]


@pytest.mark.parametrize("load_kg", [0.0, 10.0])
def test_compiled_dynamics_equal_pinocchio(load_kg):
    a = ad.pack_arm(POPEYE, load_kg)
    model, data, frame = ap.build_model(POPEYE, load_kg)
    for q, qd, tau in _poses(40, seed=int(load_kg)):
        pairs = {
            "M": (ad.mass_matrix(a, q), ap.mass_matrix(model, data, q)),
            "b": (ad.bias_torques(a, q, qd), ap.bias_torques(model, data, q, qd)),
            "g": (ad.gravity_torques(a, q), ap.gravity_torques(model, data, q)),
            "J": (ad.hand_jacobian(a, q), ap.hand_jacobian(model, data, frame, q)),
            "R": (ad.hand_pose(a, q)[0], ap.hand_pose(model, data, frame, q)[0]),
            "p": (ad.hand_pose(a, q)[1], ap.hand_pose(model, data, frame, q)[1]),
            "qdd": (ad.forward_dynamics(a, q, qd, tau),
                    ap.forward_dynamics(model, data, q, qd, tau)),
        }
        # the engine's allocation-free dynamics (composite bodies, its own pass)
        M, b, qdd = np.zeros((6, 6)), np.zeros(6), np.zeros(6)
        buf = np.zeros(6 * ad.BODY_SCRATCH)
        ad.dynamics_into(a, q, qd, buf, M, b)
        pairs["M into"] = (M.copy(), pairs["M"][1])
        pairs["b into"] = (b.copy(), pairs["b"][1])
        ad.forward_dynamics_into(a, q, qd, tau, qdd, buf, M, b)
        pairs["qdd into"] = (qdd, pairs["qdd"][1])
        for name, (ours, theirs) in pairs.items():
            scale = max(1.0, float(np.max(np.abs(theirs))))
            assert np.max(np.abs(ours - theirs)) <= RTOL * scale, name


def test_bias_is_coriolis_matrix_times_rate_plus_gravity():
    a = ad.pack_arm(POPEYE)
    model, data, _ = ap.build_model(POPEYE)
    for q, qd, _ in _poses(5, seed=3):
        b = ap.coriolis_matrix(model, data, q, qd) @ qd + ad.gravity_torques(a, q)
        np.testing.assert_allclose(ad.bias_torques(a, q, qd), b, rtol=0, atol=1e-9)


def test_mass_matrix_is_spd_and_dynamics_invert():
    a = ad.pack_arm(POPEYE)
    for q, qd, tau in _poses(10, seed=4):
        M = ad.mass_matrix(a, q)
        assert np.array_equal(M, M.T) and np.all(np.linalg.eigvalsh(M) > 0)
        M_into, b_into = np.zeros((6, 6)), np.zeros(6)
        ad.dynamics_into(a, q, qd, np.zeros(6 * ad.BODY_SCRATCH), M_into, b_into)
        assert np.array_equal(M_into, M_into.T)
        qdd = ad.forward_dynamics(a, q, qd, tau)
        np.testing.assert_allclose(M @ qdd + ad.bias_torques(a, q, qd), tau, rtol=1e-10,
                                   atol=1e-8)


def test_reach_from_the_layout():
    a = ad.pack_arm(POPEYE)
    p = ad.hand_pose(a, np.zeros(6))[1]
    assert np.isclose(np.linalg.norm(p), POPEYE.upper_arm_in + POPEYE.forearm_in)


def _general_arm(n, seed, principal):
    """A packed chain of ``n`` joints with what POPEYE's has not: tilted axes (or, with
    ``principal``, each axis a principal one of either sign, and diagonal inertias),
    fixed rotations, inertias with products (so every branch of the engine's kinematics
    and its Cholesky for a size other than 6 is taken)."""
    rng = np.random.default_rng(seed)
    popeye = ad.pack_arm(POPEYE)
    a = np.concatenate([[n], popeye[1:1 + n * ad.JOINT_STRIDE], popeye[-6:]])
    for k in range(n):
        j = 1 + k * ad.JOINT_STRIDE
        axis = rng.normal(size=3)
        if principal:
            axis = np.eye(3)[k % 3] * rng.choice([-1.0, 1.0])
        a[j:j + 3] = axis / np.linalg.norm(axis)
        a[j + 3:j + 6] += rng.uniform(-3, 3, 3)
        rot, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        a[j + 6:j + 15] = (rot * np.sign(np.linalg.det(rot))).ravel()
        a[j + 15] += rng.uniform(0.01, 0.05)
        root = rng.normal(size=(3, 3))
        inertia = root @ root.T + np.eye(3)
        a[j + 19:j + 28] = (np.diag(np.diag(inertia)) if principal else inertia).ravel() * 0.1
    return a


@pytest.mark.parametrize("n, principal", [(4, False), (6, False), (6, True)])
def test_engine_dynamics_of_a_general_chain(n, principal):
    """The allocation-free dynamics (principal-axis and diagonal-inertia shortcuts, the
    unrolled 6-joint factor) equal the Jacobian-sum model (Rodrigues, general products)
    on a chain that takes none of the shortcuts, to round-off."""
    a = _general_arm(n, seed=n, principal=principal)
    rng = np.random.default_rng(10 + n)
    M, b, qdd = np.zeros((n, n)), np.zeros(n), np.zeros(n)
    buf = np.zeros(n * ad.BODY_SCRATCH)
    for _ in range(10):
        q, qd, tau = rng.uniform(-3, 3, n), rng.uniform(-6, 6, n), rng.uniform(-50, 50, n)
        ad.dynamics_into(a, q, qd, buf, M, b)
        for ours, theirs in ((M, ad.mass_matrix(a, q)), (b, ad.bias_torques(a, q, qd))):
            assert np.max(np.abs(ours - theirs)) <= RTOL * np.max(np.abs(theirs))
        ad.forward_dynamics_into(a, q, qd, tau, qdd, buf, M, b)
        expected = ad.forward_dynamics(a, q, qd, tau)
        assert np.max(np.abs(qdd - expected)) <= 1e-10 * np.max(np.abs(expected))
