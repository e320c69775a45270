"""The peg's contact in MuJoCo: Coulomb friction at sliding, and why the hand is not a mocap
body (docs/popeye-fine-motion.md, "Friction")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hydroservo.sim.peg_contact import (
    M_PER_IN,
    PegAccommodation,
    PegCase,
    contact_force_split,
    peg_model,
)

mujoco = pytest.importorskip("mujoco")

# Coulomb's law at sliding, |f_t| = mu f_n: MuJoCo's elliptic cone bounds the friction
# force exactly by mu f_n, so what is left is the solver's convergence.
COULOMB_TOLERANCE = 0.01


def _block(carried_by_mocap: bool, mu: float) -> tuple[float, float]:
    """A 0.2 kg block pressed on a plane by a 1000 N spring, dragged sideways at 1 in/s
    by a spring (the peg's sensor stiffness). Returns (friction, normal) at 0.4 s."""
    k = 2.8e5
    c = 2 * 0.2 * math.sqrt(k * 0.2)
    spring = f'stiffness="{k}" damping="{c}"'
    if carried_by_mocap:
        body = (f'<body name="hand" mocap="true" pos="0 0 0.01"><body>'
                f'<joint type="slide" axis="1 0 0" {spring}/>'
                f'<joint type="slide" axis="0 0 1" {spring}/>'
                '<geom type="box" size="0.01 0.01 0.01" mass="0.2"/></body></body>')
        actuators = ""
    else:
        body = ('<body><joint name="x" type="slide" axis="1 0 0"/>'
                '<joint name="z" type="slide" axis="0 0 1"/>'
                '<geom type="box" size="0.01 0.01 0.01" mass="0.2" pos="0 0 0.01"/></body>')
        actuators = "<actuator>" + "".join(
            f'<general joint="{j}" gainprm="{k}" biastype="affine" biasprm="0 {-k} {-c}"/>'
            for j in ("x", "z")) + "</actuator>"
    case = PegCase()  # the peg's contact parameters and step
    model = mujoco.MjModel.from_xml_string(
        f'<mujoco><option timestep="{case.timestep_s}" gravity="0 0 0" cone="{case.cone}" '
        f'impratio="{case.impratio}"/><default><geom condim="3" friction="{mu} 0.005 0.0001" '
        f'solref="{case.solref_timeconst_s} 1" solimp="{case.solimp_dmin} '
        f'{case.solimp_dmax} {case.solimp_width_in * M_PER_IN}"/></default>'
        f'<worldbody><geom type="plane" size="1 1 0.1"/>{body}</worldbody>{actuators}'
        '</mujoco>')
    data = mujoco.MjData(model)
    press = 1000.0 / k
    f6 = np.zeros(6)
    for i in range(round(0.4 / case.timestep_s)):
        x = 0.0254 * max(0.0, i * case.timestep_s - 0.1)
        if carried_by_mocap:
            data.mocap_pos[0] = [x, 0.0, 0.01 - press]
        else:
            data.ctrl[:] = [x, -press]
        mujoco.mj_step(model, data)
    normal = friction = 0.0
    for j in range(data.ncon):
        mujoco.mj_contactForce(model, data, j, f6)
        normal += f6[0]
        friction += math.hypot(f6[1], f6[2])
    return friction, normal


@pytest.mark.parametrize("mu", [0.1, 0.5])
def test_a_block_dragged_on_its_joints_slides_at_mu_n_carried_by_mocap_it_feels_none(mu):
    friction, normal = _block(False, mu)
    assert normal == pytest.approx(1000.0, rel=0.02)
    assert friction == pytest.approx(mu * normal, rel=COULOMB_TOLERANCE)
    # MuJoCo gives a mocap body no velocity: the block it carries slides with no sliding
    # velocity at the contact, so friction (a constraint on that velocity) does nothing.
    friction, normal = _block(True, mu)
    assert normal == pytest.approx(1000.0, rel=0.02)
    assert friction < 1e-6 * normal


def _acc():
    return PegAccommodation(sensor_k_lin_lb_in=1605.5, sensor_k_rot_lb_in_rad=3.205e5,
                            units_per_count=(0.07, 0.07, 0.5), adc_bits=12,
                            gains=(0.2, 0.2, 1e-3), update_hz=200.0, hand_count_in=0.0035,
                            hand_count_rad=0.0035 / 36)


@pytest.mark.parametrize("mu", [0.1, 0.6])
def test_the_peg_pressed_on_the_bore_and_pushed_in_slides_at_mu_n(mu):
    # The peg's own model (geometry, solref/solimp, cone, step): square to the hole, 0.3 in
    # in, the hand pressing it on the -x wall through the sensor's spring and moving in at
    # 1 in/s. Sliding, the wall's friction must be Coulomb's: mu times the normal force.
    case = PegCase(friction=mu, lateral_error_in=0.0, angle_error_rad=0.0,
                   start_height_in=-0.3)
    model, data, start = peg_model(case, _acc())
    s = M_PER_IN
    press = (case.hole_diameter_in - case.peg_diameter_in) / 2 * s + 0.01 * s
    steps = round(1 / (200 * case.timestep_s))
    ratios, depths = [], []
    for n in range(30):
        command = start + np.array([-press, -s * 1.0 * n / 200, 0.0])
        data.ctrl[:] = np.repeat(command, 2)
        mujoco.mj_step(model, data, steps)
        if n >= 10:
            # The flat side rocks a little on the wall between its two ends (soft
            # contacts, the sensor's light damping): an update may end in the air.
            normal, friction = contact_force_split(model, data)
            if normal.sum() > 1.0:
                ratios.append(friction.sum() / normal.sum())
            depths.append(-data.qpos[1] / s)
    assert len(ratios) >= 15
    assert np.allclose(ratios, mu, rtol=COULOMB_TOLERANCE)
    # It slides at the hand's speed (1 in/s, 200 updates a second), not creeping or stuck.
    speed = (depths[-1] - depths[0]) / ((len(depths) - 1) / 200)
    assert speed == pytest.approx(1.0, rel=0.05)


def test_a_step_too_long_for_the_peg_is_reported_diverged_not_as_numbers():
    from hydroservo.errors import SimulationDivergedError
    from hydroservo.sim.peg_contact import run_peg

    # 200 us against the peg's 2.3 kHz mode on a held tip: unstable (the default is 50).
    case = PegCase(timestep_s=2e-4, angle_error_rad=0.03, lateral_error_in=0.0,
                   friction=0.6)
    with pytest.raises(SimulationDivergedError, match="unstable"):
        run_peg(case, _acc())
