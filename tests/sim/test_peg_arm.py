"""The peg on the engine's arm: the sensor's wrench becomes the joints' torques J^T w
(against pinocchio's frame Jacobian), the controller's wrench source on one axis is its
scalar path bit for bit, the peg rides with the engine's hand in free air, and the
default exchange agrees with a finer one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hydroservo.arm import JOINTS, POPEYE
from hydroservo.catalog import load_parameters
from hydroservo.computer.accommodation import HAND_AXES
from hydroservo.errors import DesignError
from hydroservo.model.arm_dynamics import hand_pose, pack_arm
from hydroservo.sim.arm_model import build_arm_model
from hydroservo.sim.arm_plant import arm_joint_torques
from hydroservo.sim.hand_controller import (
    hand_engine_update,
    hand_memory,
    hand_rows,
    wrench_slots,
)
from hydroservo.sim.peg_arm import joint_loads, planar_frame, planar_jacobian, planar_pose

pin = pytest.importorskip("pinocchio", reason="pinocchio (`pin`, the arm extra)")
from hydroservo.model import arm_pinocchio as ap  # noqa: E402


def test_a_static_wrench_on_the_hand_gives_the_joints_j_transpose_w():
    # Each joint's servo with its own lever R (the load F_load acts there): the arm
    # block's torques from F_load alone must be pinocchio's J^T w.
    p = load_parameters("nominal")
    sets = [p.replace(R=p.R * (1 + 0.3 * k)) for k in range(len(JOINTS))]
    a = pack_arm(POPEYE)
    model = build_arm_model(sets, a, JOINTS)
    pm, data, frame = ap.build_model(POPEYE)
    rng = np.random.default_rng(26)
    loads = np.array([model.index(f"{j}.F_load") for j in JOINTS])
    radius = [s.R for s in sets]
    for _ in range(5):
        q = rng.uniform(-1.0, 1.0, len(JOINTS))
        w = rng.uniform(-50.0, 50.0, 6)  # lbf, lbf in: world-aligned, on the hand
        J = ap.hand_jacobian(pm, data, frame, q)
        z = np.zeros(model.nz)
        z[loads] = joint_loads(J, w, radius)
        tau = arm_joint_torques(z, model.phys_idx, model.phys_par)
        expected = J.T @ w
        np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-12 * np.max(np.abs(expected)))
        # The plane's wrench (f_x, f_z, m_y) through the planar Jacobian is the same load
        # as the world wrench it is.
        R_hand, _ = hand_pose(a, q)
        R_plane = planar_frame(R_hand, 0.01)
        f = np.array([3.0, -7.0, 11.0])
        world = np.concatenate([R_plane @ [f[0], 0.0, f[1]], R_plane @ [0.0, f[2], 0.0]])
        np.testing.assert_allclose(joint_loads(planar_jacobian(R_plane, J), f, radius,
                                               planar=True),
                                   joint_loads(J, world, radius), rtol=1e-12, atol=1e-12)
        # and the hand at the start is at the start tilt, in the plane
        x, zz, tilt, off = planar_pose(R_plane, np.zeros(3), R_hand, np.zeros(3))
        assert tilt == pytest.approx(0.01, abs=1e-14) and off < 1e-14


def test_the_wrench_source_on_one_axis_is_the_scalar_path_bit_for_bit():
    # The same words, the scalar force F along axis 2 against the wrench n F written
    # from outside at that axis's units: every count, word and command equal, update by
    # update, through saturation.
    n_joints, axis, per = 2, 2, 0.0703125
    rng = np.random.default_rng(3)
    G = np.zeros((6, 6), dtype=np.int64)
    G[axis, axis] = 40
    jinv = np.zeros((n_joints, 6), dtype=np.int64)
    jinv[0, axis], jinv[1, axis] = 256, -128
    comrat = np.zeros(6, dtype=np.int64)
    comrat[axis] = 20
    ones = np.ones(6, dtype=np.int64)
    mem0 = hand_memory(comrat, G, jinv, 0 * ones, ones, ones * 0o10000, ones,
                       ones * 0o1000, [0o377777] * n_joints)
    normal = np.eye(6)[axis]
    rows = dict(thc_indices=[0, 1], read_shift=6, shftp=7, adc_bits=12, delay=1,
                gain_shift=12, jinv_shift=8, lb_per_count=per, rad_per_count=1e-4,
                adc_offset_counts=0.0, normal=normal, command_word=True)
    si, sr = hand_rows(**rows)
    wi, wr = hand_rows(**rows, wrench_units=np.full(HAND_AXES, per))
    ms, mw = mem0.copy(), mem0.copy()
    zs, zw = np.zeros(3), np.zeros(3)
    at = wrench_slots(n_joints)
    for force in np.concatenate([rng.uniform(-20, 20, 40), [500.0, -500.0, 0.0]]):
        hand_engine_update(si, sr, ms, 0.0, force, zs)
        wr[at:at + HAND_AXES] = normal * force
        hand_engine_update(wi, wr, mw, 0.0, 0.0, zw)
        np.testing.assert_array_equal(mw, ms)
        np.testing.assert_array_equal(zw, zs)
        np.testing.assert_array_equal(wr[:at], sr[:at])


def _coupled(overrides):
    from hydroservo.experiments import run_experiment

    return run_experiment("popeye-peg", overrides=overrides)


def test_in_free_air_the_peg_rides_with_the_engines_hand():
    # 0.04 s from rest, 0.05 in above the chamfer: the peg hangs on the sensor from the
    # engine's hand as the computer starts it down. The peg's tip must go where the
    # engine's hand puts it, to within the spring's deflection, and the sensor carry
    # only the peg's inertia: m a, plus the ringing of the peg on the spring at each
    # change of the hand's velocity between updates (a velocity step dv on a spring and
    # mass peaks at dv sqrt(k m)).
    from hydroservo.sim.peg_contact import PegCase

    r = _coupled({"duration_s": "0.04"})
    tr = r.traces["insertion"]
    assert np.all(tr["phase"] == 0)
    case = PegCase()
    lc, dt = case.compliance_centre_in, tr["t_s"][1] - tr["t_s"][0]
    hand_tip = -(tr["hand_z_in"] - lc * np.cos(tr["hand_tilt_rad"]))
    assert hand_tip[-1] - hand_tip[0] > 0.3 * 1.0 * (tr["t_s"][-1] - tr["t_s"][0])  # it moved
    k = POPEYE.sensor_force_stiffness_lb_in
    mass = case.peg_mass_lb / 386.088  # lbf s^2/in
    F = np.hypot(tr["fx_lb"], tr["fz_lb"])
    assert np.max(np.abs(tr["depth_in"] - hand_tip)) <= np.max(F) / k + 1e-9
    v = np.diff(hand_tip) / dt
    a = np.diff(v) / dt
    bound = mass * np.max(np.abs(a)) + math.sqrt(k * mass) * np.max(np.abs(np.diff(v)))
    assert 0 < np.max(F) <= bound


@pytest.mark.slow
def test_the_default_exchange_agrees_with_a_finer_one():
    # The default (one exchange an update, the spring in the engine) against twenty an
    # update (the wrist's 590 Hz turn on the sensor then resolved, omega T = 0.9): the
    # same outcome, the insertion time within the stall rule's resolution of the travel
    # (STALL_FRACTION of the command's time over the target depth) and an update, and
    # two-point contact where the finer exchange has it, within the travel of two
    # updates at the commanded speed.
    from hydroservo.sim.peg_contact import STALL_FRACTION

    coarse = _coupled({}).metrics
    fine = _coupled({"exchanges_per_update": "20"}).metrics
    assert coarse["inserted"] and fine["inserted"]
    travel_s = 0.8 / 1.0
    assert abs(coarse["insertion_time_s"] - fine["insertion_time_s"]) \
        <= STALL_FRACTION * travel_s + 1 / 200
    assert math.isclose(coarse["first_two_point_depth_in"], fine["first_two_point_depth_in"],
                        abs_tol=2 * 1.0 / 200)


def test_the_springs_step_tables_and_held_loads_give_the_springs_torques(monkeypatch):
    # The sensor's spring in the arm's step: its state terms at the settled pose in the
    # tables' rows, what the exchange's own Jacobian adds as held loads. At the exchange's
    # start the joints' torques must be the spring's own, -Kq q - Cq qd + Jp^T f, for a
    # Jacobian and a force other than the settle's.
    import hydroservo.experiments.popeye_fine as pf
    from hydroservo.sim.peg_arm import ArmHandStepper

    got = {}

    def capture(case, acc, arm=None, **kw):
        got.update(acc=acc, arm=arm)
        raise SystemExit  # the hand is all this test needs

    monkeypatch.setattr(pf, "run_peg", capture)
    with pytest.raises(SystemExit):
        _coupled({"duration_s": "0.01"})
    acc, hand = got["acc"], got["arm"]
    k = np.array([acc.sensor_k_lin_lb_in] * 2 + [acc.sensor_k_rot_lb_in_rad])
    c = np.array([0.3, 0.3, 0.02])
    stepper = ArmHandStepper(hand, acc.update_hz, 1, (k, c))
    m = hand.model
    rng = np.random.default_rng(5)
    stepper.z[stepper.th] += rng.uniform(-0.05, 0.05, len(stepper.th))
    stepper.z[stepper.w] = rng.uniform(-0.5, 0.5, len(stepper.w))
    R, _ = stepper.pose()
    Jp = planar_jacobian(planar_frame(R, 0.02), stepper.jacobian())
    f = rng.uniform(-20.0, 20.0, 3)
    stepper.couple(Jp, f)
    z = stepper.z
    q, qd = z[stepper.th], z[stepper.w]
    unloaded = z.copy()
    unloaded[stepper.load] = 0.0
    own = arm_joint_torques(unloaded, m.phys_idx, m.phys_par)  # the loops' own rows
    Kq, Cq = Jp.T @ (k[:, None] * Jp), Jp.T @ (c[:, None] * Jp)
    expected = own - Kq @ q - Cq @ qd + Jp.T @ f
    plant = stepper.blocks.plant
    tau = arm_joint_torques(z, plant.idx, plant.par)
    np.testing.assert_allclose(tau, expected, rtol=0,
                               atol=1e-9 * np.max(np.abs(Jp.T @ (k * (Jp @ q)))))


@pytest.mark.parametrize("reading", [None, [3.0, -1.5, 0.0, 0.0, 0.0, 0.4]])
def test_the_compiled_spring_exchange_is_the_numpy_one(reading):
    # One exchange with the sensor's spring in the arm's step, compiled, against the
    # numpy path it replaces (update, planar_jacobian, couple, advance, pose, planar_pose)
    # from the same state: the same loads, state, words and pose but for the products'
    # rounding; with a reading, the computer's update in the same call.
    from hydroservo.sim.peg_arm import ArmHandStepper

    p, hand, k = _still_hand()
    c = np.array([0.5, 0.5, 0.01])
    numpy_path = ArmHandStepper(hand, p.update_hz, 1, (k, c))
    compiled = ArmHandStepper(hand, p.update_hz, 1, (k, c))
    R0, p0 = numpy_path.pose()
    R_plane = planar_frame(R0, 0.02)
    here = np.array([0.0, 0.0, 0.02])
    peg = here + [1e-3, -2e-3, 3e-3]  # the spring stretched, the peg moving
    peg_v = np.array([0.1, -0.3, 0.2])
    if reading is not None:
        numpy_path.update(reading)
    Jp = planar_jacobian(R_plane, numpy_path.jacobian())
    numpy_path.couple(Jp, k * (peg - here + Jp @ numpy_path.q()) + c * peg_v)
    loads = numpy_path.z[numpy_path.load].copy()
    numpy_path.advance()
    expected = planar_pose(R_plane, p0, *numpy_path.pose())
    got = compiled.spring_exchange((R_plane, p0), peg, peg_v, here, reading)
    scale = np.max(np.abs(loads))
    np.testing.assert_allclose(compiled.z[compiled.load], loads, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(compiled.z, numpy_path.z, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(compiled.ctrl.mem, numpy_path.ctrl.mem)
    assert np.max(np.abs(got[:2])) > 0  # the hand moved off the plane's origin


def test_a_hands_spring_tables_are_each_springs_own():
    # The step tables are kept per hand: a second spring on the same hand (another peg's
    # damper) gets its own Kq0 = Jp0^T K Jp0 and Cq0, not the first's.
    from hydroservo.sim.peg_arm import ArmHandStepper

    p, hand, k = _still_hand()
    first = ArmHandStepper(hand, p.update_hz, 1, (k, np.array([0.5, 0.5, 0.01])))
    c = np.array([2.0, 2.0, 0.07])
    second = ArmHandStepper(hand, p.update_hz, 1, (2 * k, c))
    R, _ = second.pose()
    Jp = planar_jacobian(planar_frame(R, 0.0), second.jacobian())
    np.testing.assert_allclose(second.Kq0, Jp.T @ (2 * k[:, None] * Jp), rtol=1e-12)
    np.testing.assert_allclose(second.Cq0, Jp.T @ (c[:, None] * Jp), rtol=1e-12)
    assert not np.allclose(second.Cq0, first.Cq0)
    with pytest.raises(DesignError, match="same along the plane's x and z"):
        ArmHandStepper(hand, p.update_hz, 1, (k * [1.0, 2.0, 1.0], c))


def _still_hand():
    """The nominal set, a peg's hand at the elbow at 90 deg with zero accommodation gains,
    and the sensor's stiffnesses (x, z, about y)."""
    from hydroservo.design import rules
    from hydroservo.design.peg_arm import peg_arm_hand
    from hydroservo.experiments.popeye import STIFFNESS_POSES
    from hydroservo.sim.peg_contact import PegAccommodation

    p = load_parameters("nominal")
    q = [math.radians(x) for x in STIFFNESS_POSES["elbow_90"][0]]
    acc = PegAccommodation(sensor_k_lin_lb_in=POPEYE.sensor_force_stiffness_lb_in,
                           sensor_k_rot_lb_in_rad=POPEYE.sensor_torque_stiffness_lb_in_rad,
                           units_per_count=(0.07, 0.07, 0.1), adc_bits=12,
                           gains=(0.0, 0.0, 0.0), update_hz=p.update_hz,
                           hand_count_in=1e-3, hand_count_rad=1e-4)
    hand = peg_arm_hand(POPEYE, p, q, rules.PG_TARGET_ZETA, "free", np.zeros((6, 6)), 1.0,
                        acc)
    return p, hand, np.array([acc.sensor_k_lin_lb_in] * 2 + [acc.sensor_k_rot_lb_in_rad])
