"""The arm through the one engine: its trajectory is solve_ivp's on the same equations with
pinocchio's dynamics, converging at its step's order (2) and closer to it than RK45 at the
benchmark's tolerance; a batch of arm cases is simulate's, bit for bit."""

import numpy as np
import pytest

pytest.importorskip("pinocchio", reason="pinocchio (`pin`, the arm extra)")

from hydroservo.arm import JOINTS, POPEYE  # noqa: E402
from hydroservo.design.arm_gains import joint_gains  # noqa: E402
from hydroservo.model import arm_pinocchio as ap  # noqa: E402
from hydroservo.model.arm_dynamics import pack_arm  # noqa: E402
from hydroservo.model.arm_servos import size_arm  # noqa: E402
from hydroservo.params import NOMINAL  # noqa: E402
from hydroservo.sim.arm_model import arm_reference, build_arm_model  # noqa: E402
from hydroservo.sim.batch import simulate_batch  # noqa: E402
from hydroservo.sim.simulate import simulate  # noqa: E402

DT = 0.0005
SCHEDULE = [(0.0, "shoulder_elevation.thc", 0.1), (0.0, "elbow.thc", -0.05),
            (0.005, "wrist_pitch.thc", 0.02)]


@pytest.fixture(scope="module")
def arm_model():
    sets = [joint_gains(r.params).params for r in size_arm(POPEYE, NOMINAL)]
    return build_arm_model(sets, pack_arm(POPEYE), JOINTS)


def _error(z, z_ref):
    scale = np.max(np.abs(z_ref), axis=0)
    scale[scale == 0] = 1.0
    return float(np.max(np.abs(z - z_ref) / scale))


def test_engine_is_solve_ivp_with_pinocchio_at_its_order(arm_model):
    """Against DOP853 at rtol 1e-10 restarted at every step with pin.aba: the arm's step
    (exact joint loops, ETD3RK on the rest with its last stage carried to the next step,
    ``arm_plant.arm_advance``; formally second order) at the update h and at h/2: the
    error falls by more than 2^2 * 3/4, and at h it is below the error of the baseline the
    benchmark compares the engine with (RK45 at rtol 1e-3, restarted at every step)."""
    pm, _, _ = ap.build_model(POPEYE)
    z0 = arm_model.initial_z()
    t_end = 0.01
    _, z_ref, _ = arm_reference(arm_model, pm, t_end, DT, z0, SCHEDULE)
    _, z_rk45, _ = arm_reference(arm_model, pm, t_end, DT, z0, SCHEDULE, rtol=1e-3,
                                 atol=1e-6, method="RK45")
    errors = []
    for n in (1, 2):
        sim = simulate(arm_model, t_end, DT, z0, schedule=SCHEDULE, rk4_step_s=DT / n)
        errors.append(_error(sim.z, z_ref))
    default = simulate(arm_model, t_end, DT, z0, schedule=SCHEDULE)
    assert np.array_equal(default.z, simulate(arm_model, t_end, DT, z0, schedule=SCHEDULE,
                                              rk4_step_s=DT).z)
    assert errors[1] < errors[0] / 3.0  # order 2
    assert errors[0] < _error(z_rk45, z_ref)


def test_a_written_state_restarts_the_carried_stage(arm_model):
    """A state written between steps (here the elbow's rate, by the schedule) is where the
    carried stage is not: the step evaluates its first stage afresh, and the run stays as
    close to the reference as the one without the write (with the stale stage the write
    would not be seen for a step)."""
    pm, _, _ = ap.build_model(POPEYE)
    z0 = arm_model.initial_z()
    schedule = SCHEDULE + [(0.006, "elbow.th_dot", 0.5)]
    _, z_ref, _ = arm_reference(arm_model, pm, 0.01, DT, z0, schedule)
    sim = simulate(arm_model, 0.01, DT, z0, schedule=schedule)
    _, z_plain, _ = arm_reference(arm_model, pm, 0.01, DT, z0, SCHEDULE)
    plain = simulate(arm_model, 0.01, DT, z0, schedule=SCHEDULE)
    assert _error(sim.z, z_ref) < 10 * _error(plain.z, z_plain)


def test_arm_batch_is_simulate_bitwise(arm_model):
    z0s = np.stack([arm_model.initial_z() for _ in range(3)])
    z0s[1, arm_model.index("elbow.th")] = 0.01
    z0s[2, arm_model.index("shoulder_azimuth.th_dot")] = -0.2
    got = simulate_batch(arm_model, 0.005, DT, z0s=z0s, record="full", schedule=SCHEDULE)
    for i in range(3):
        sim = simulate(arm_model, 0.005, DT, z0s[i], schedule=SCHEDULE)
        assert np.array_equal(got.z[i], sim.z)
