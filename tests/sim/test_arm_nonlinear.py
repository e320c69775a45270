"""The arm with the rig's nonlinear servo on its joints (``plant="nonlinear"``): one joint of
it is the rig's nonlinear plant to round-off, through the vapour floor; linearized at null
it is the linear arm; its chambers never read below the vapour pressure."""

import numpy as np
import pytest

from hydroservo.arm import JOINTS, POPEYE
from hydroservo.catalog import load_parameters
from hydroservo.model.arm_dynamics import JOINT_STRIDE, pack_arm
from hydroservo.model.arm_servos import size_arm
from hydroservo.params import ATMOSPHERE_PSI, NOMINAL
from hydroservo.sim.arm_model import build_arm_model
from hydroservo.sim.hybrid import build_model
from hydroservo.sim.kernel import plant_rhs
from hydroservo.sim.simulate import plant_block, simulate

STEP_RAD = 1.047  # the thesis's headline step: the bar overruns, a chamber cavitates


def one_link(inertia):
    """One revolute joint about z, its link's inertia ``inertia`` about the axis, its mass
    at the axis (no gravity torque): the packed layout of arm_dynamics."""
    a = np.zeros(1 + JOINT_STRIDE + 6)
    a[0] = 1
    a[1 + 2] = 1.0
    a[1 + 6:1 + 15] = np.eye(3).ravel()
    a[1 + 19:1 + 28] = np.diag([inertia] * 3).ravel()
    return a


def test_one_joint_arm_is_the_rigs_nonlinear_plant():
    # Same physics: the rig's nominal set (no free air, as the arm's joints: its chamber
    # then cavitates in this step; seal friction added so that the seal's torque goes
    # through the arm's torque too), the link's inertia the rig's I, no gravity; both by
    # the engine's RK4 at their own step rules.
    p = load_parameters("nominal").replace(plant="nonlinear", air_fraction=0.0, Tc=20.0,
                                           Ts=30.0)
    rig = build_model(p, "servo")
    arm = build_arm_model([p], one_link(p.I), ["j"])
    assert arm.states == tuple(f"j.{s}" for s in rig.states)
    dt, t_end = 1 / 2000, 0.25  # a chamber cavitates from 0.21 s
    r = simulate(rig, t_end, dt, rig.initial_z(), schedule=[(0.0, "thc", STEP_RAD)])
    g = simulate(arm, t_end, dt, arm.initial_z(), schedule=[(0.0, "j.thc", STEP_RAD)])
    for s in rig.states:
        x = r.state(s)
        np.testing.assert_allclose(g.state(f"j.{s}"), x, rtol=0,
                                   atol=1e-12 * max(1.0, float(np.max(np.abs(x)))))
    # the chambers as recorded (floored): at the vapour pressure, never below it
    floor = p.vapour_pressure_psia - ATMOSPHERE_PSI
    for c in ("P1", "P2"):
        np.testing.assert_allclose(g.output(f"j.{c}"), r.output(c), rtol=0, atol=1e-9)
        assert np.min(g.output(f"j.{c}")) >= floor - 1e-9  # its gauge value, to round-off
    assert min(np.min(r.output("P1")), np.min(r.output("P2"))) < floor + p.vapour_band_psi


@pytest.fixture(scope="module")
def arms():
    # the sized servos with the template's gains (the linearization needs no design)
    sets = [r.params for r in size_arm(POPEYE, NOMINAL)]
    a = pack_arm(POPEYE)
    return (build_arm_model(sets, a, JOINTS),
            build_arm_model([s.replace(plant="nonlinear") for s in sets], a, JOINTS))


def _jacobian(model, z0, names):
    """Central differences of the engine's right-hand side at ``z0``, on ``names``."""
    block = plant_block(model)
    none, law = np.zeros(model.nz), np.array([0, 1.0, 0.0, np.inf, 0.0])

    def f(z):
        out = np.empty(model.nz)
        plant_rhs(model.M[0], z, none, none, law, block, out)
        return out

    cols = [model.index(n) for n in names]
    J = np.empty((len(cols), len(cols)))
    for j, c in enumerate(cols):
        h = 1e-6 * max(1.0, abs(z0[c]))
        up, down = z0.copy(), z0.copy()
        up[c] += h
        down[c] -= h
        J[:, j] = ((f(up) - f(down)) / (2 * h))[cols]
    return J, f(z0)[cols]


def test_linearized_at_null_the_nonlinear_arm_is_the_linear_arm(arms):
    # At null (every valve centred, the chambers at mid-supply, the vanes at mid-travel
    # where the linear model's C holds: the design pose, extended, at rest, with gravity):
    # the same Jacobian and the same rates (gravity's) on the linear arm's states and
    # inputs; the mean pressures are modes that nothing there excites.
    linear, nonlinear = arms
    names = linear.states + linear.inputs
    z_lin, z_nl = linear.initial_z(), nonlinear.initial_z()
    J_lin, f_lin = _jacobian(linear, z_lin, names)
    J_nl, f_nl = _jacobian(nonlinear, z_nl, names)
    scale = np.max(np.abs(J_lin), axis=1, keepdims=True)
    scale[scale == 0.0] = 1.0  # the inputs' rows (and the constant's): zero in both
    assert np.max(np.abs(J_nl - J_lin) / scale) < 1e-6
    np.testing.assert_allclose(f_nl, f_lin, rtol=1e-12, atol=1e-9)
    means = [n for n in nonlinear.states if n.endswith(".P_mean")]
    J_mean, _ = _jacobian(nonlinear, z_nl, names + tuple(means))
    assert np.all(J_mean[:len(names), len(names):] == 0.0)
