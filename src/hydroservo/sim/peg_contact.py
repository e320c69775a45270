"""A round peg into a chamfered hole: MuJoCo's contact with friction, FEEL's accommodation.

The choice (issue 26, deliverable 4): MuJoCo in the loop, stepped through its C API
(``mujoco.mj_step``), coupled to the engine's servos and computer at the computer's
update rate. We write no contact model of our own: MuJoCo is made for this.

The hand (``run_peg``'s ``arm``): the engine's six-joint arm (:mod:`hydroservo.sim.
peg_arm`), its joint servos and dynamics stepped through the one engine, its computer
the engine's hand controller in PDP-9 words with the sensor's wrench as its source, the
sensor's spring in the engine too (linearised at each exchange) and in MuJoCo, MuJoCo's
hand end driven along the engine's hand. Each update: the computer reads the sensor
(MuJoCo's spring), writes its joint commands; then, per exchange, the engine steps the
arm and MuJoCo the peg over the same interval. Without ``arm``, the old stand-in: the
computer's words here (:func:`hydroservo.computer.accommodation.
hand_accommodation_update`) and the hand following them through a first-order lag
(``servo_lag_s``), the arm's joints not simulated (kept for comparison).

The model, in the plane of the errors (``x`` lateral, ``z`` up; the hole's top at
``z = 0``):

* The hole (``geometry``): ``"planar"`` (the default) is the section in the plane of the
  tilt, where a round peg in a round hole touches: a slot of width ``D`` (two walls at
  ``x = +-R``, a 45 deg chamfer of width ``chamfer_in`` above each) and the peg a box of
  width ``d``; box-box is one of MuJoCo's own primitive colliders. ``"round"``: the bore a
  ring of ``segments`` boxes whose flat inner faces touch the circle (MuJoCo collides
  convex shapes only), the peg a cylinder: general convex collision, about 6 times the
  cost, and the polygon's faces off the plane add a groove's wedge to the friction.
* The peg: a rigid body on three world joints at the hand frame's origin
  (``compliance_centre_in`` above the tip): ``x``, ``z`` and a hinge about ``y``.
* The wrist sensor: a spring of the sensor's stiffness in ``x``, ``z`` and about ``y``
  between hand and peg, lightly damped (``sensor_damping``, a fraction of critical,
  assumed: a strain-gauge flexure's structural damping), built from MuJoCo actuators
  (:func:`peg_mjcf` says how) so that MuJoCo knows the peg's velocity. The hand itself is
  the actuators' activation: the engine's hand (``integrator`` actuators, the activation
  reset to the engine's pose at each exchange, ``ctrl`` its mean velocity over it), or,
  on the lag stand-in, the computer's commands through ``servo_lag_s`` (``filterexact``).
* Contact: elliptic friction cones (Coulomb's ``|f_t| <= mu f_n`` exactly; pyramidal cones
  approximate it), ``impratio`` 10 (friction rows ten times stiffer than the normal's: less
  creep under a holding force), a step of 50 us (the peg's rotation about a pinned tip on
  the sensor's torque stiffness is a 2.3 kHz mode; 100 us goes unstable).
* Gravity off: the sensor is tared with the peg held (FEEL's BIAS does this on the rig).

Units: settings in inch, lbf, s, rad; MuJoCo in SI (converted here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..computer.accommodation import fixed_point_matrix, hand_accommodation_update
from ..computer.interface import adc_count
from ..errors import SimulationDivergedError
from ..lazy import optional_import
from .peg_arm import ArmHandStepper, joint_loads, planar_frame, planar_pose

__all__ = ["M_PER_IN", "N_PER_LB", "PHASE_NAMES", "PegCase", "PegAccommodation",
           "peg_mjcf", "peg_model", "contact_force_split", "run_peg", "STALL_WINDOW_S",
           "STALL_FRACTION", "EXCHANGES_PER_UPDATE", "WRENCH_SAMPLES", "COUPLING", "peg_outcome"]

M_PER_IN = 0.0254
N_PER_LB = 4.4482216152605
#: Contact phase codes in the traces.
PHASE_NAMES = ("none", "one-point", "two-point")
# The hand axes of the planar case within the sensor's six: Fx, Fz, My.
_AXES = (0, 2, 4)
#: A stall: over this window the tip advanced less than STALL_FRACTION of the commanded
#: travel (the damper law's steady push has balanced the contacts).
STALL_WINDOW_S = 0.3
STALL_FRACTION = 0.05
#: The coupled hand's exchanges per update, and the wrench's samples over each (the
#: convergence study's choice, docs/popeye-fine-motion.md).
EXCHANGES_PER_UPDATE = 1
WRENCH_SAMPLES = 1
COUPLING = "spring"


@dataclass(frozen=True)
class PegCase:
    """One peg-in-hole case (inch, lbf, s, rad)."""

    peg_diameter_in: float = 1.0
    hole_diameter_in: float = 1.004
    chamfer_in: float = 0.05
    hole_depth_in: float = 1.2
    friction: float = 0.2
    lateral_error_in: float = 0.03
    angle_error_rad: float = 0.01
    peg_length_in: float = 2.0
    compliance_centre_in: float = 4.0
    insertion_speed_in_s: float = 1.0
    target_depth_in: float = 0.8
    start_height_in: float = 0.05
    peg_mass_lb: float = 0.45
    duration_s: float = 3.0
    segments: int = 48
    plane_segments: int = 3
    timestep_s: float = 5e-5
    sensor_damping: float = 0.2
    servo_lag_s: float = 1.0 / (2 * math.pi * 10.0)
    impratio: float = 10.0
    noslip_iterations: int = 0
    cone: str = "elliptic"
    geometry: str = "planar"
    stop_at_stall: bool = True
    solref_timeconst_s: float = 4e-4
    solimp_dmin: float = 0.95
    solimp_dmax: float = 0.99
    solimp_width_in: float = 0.1e-3 / M_PER_IN


@dataclass(frozen=True)
class PegAccommodation:
    """The computer's side: sensor scales, gains, the command's units, in stated units.

    ``gains``: lateral and axial in in/s per lbf, angular in rad/s per lbf in;
    ``units_per_count``: the sensor's lbf (x, z) and lbf in (about y) per A/D count;
    ``hand_count_in`` and ``hand_count_rad``: one D/A count of the hand's position.
    """

    sensor_k_lin_lb_in: float
    sensor_k_rot_lb_in_rad: float
    units_per_count: tuple[float, float, float]
    adc_bits: int
    gains: tuple[float, float, float]
    update_hz: float
    hand_count_in: float
    hand_count_rad: float
    shftp: int = 7
    read_shift: int = 6
    gain_shift: int = 12
    limitr: int = 0o1000
    limitf: int = 0o10000
    limitc: int = 0o377777


def peg_mjcf(case: PegCase, acc: PegAccommodation, servos: str = "lag") -> str:
    """The MJCF of the case (MuJoCo's XML, SI units).

    ``servos="arm"``: the hand's end of the spring and damper is driven along the
    engine's arm (:mod:`hydroservo.sim.peg_arm`): an ``integrator`` actuator per joint
    whose activation is the hand's position (force ``k act - k q - c qdot``) and whose
    ``ctrl`` is the hand's velocity, and a plain one ``c ctrl``. ``"lag"``: the stand-in
    below.

    The peg moves on three world joints at the hand frame's origin (``x``, ``z`` and a
    hinge about ``y``); each joint has two actuators that together are the wrist sensor's
    spring and damper to the hand: a ``filterexact`` actuator whose activation is the
    hand's position (the computer's command through the servos' first-order lag) with
    force ``(k - c/tau) act - k q - c qdot``, and a plain one with force ``(c/tau) ctrl``;
    their sum is ``k (act - q) + c (d act/dt - qdot)``, the spring and damper between hand
    and peg. Why not the peg on springs under a mocap body: MuJoCo gives a mocap body no
    velocity, so a peg carried by a moving mocap hand slides through the hole with zero
    sliding velocity at its contacts, and friction (which acts on contact velocity) never
    resists the insertion (``docs/popeye-fine-motion.md``: the block test).
    """
    s = M_PER_IN
    r = case.peg_diameter_in / 2 * s
    R = case.hole_diameter_in / 2 * s
    ch = case.chamfer_in * s
    depth = case.hole_depth_in * s
    wall = 0.3 * s
    n = case.segments
    half_t = (R + ch + wall) * math.tan(math.pi / n) * 1.05
    mass = case.peg_mass_lb * 0.45359237
    k_lin = acc.sensor_k_lin_lb_in * N_PER_LB / s
    k_rot = acc.sensor_k_rot_lb_in_rad * N_PER_LB * s
    Lc = case.compliance_centre_in * s
    half_len = case.peg_length_in / 2 * s
    # The peg's inertia about its centre of mass (MJCF's diaginertia), and about the
    # hinge at the hand's origin (for the damper's fraction of critical).
    i_axis = 0.5 * mass * r * r
    i_com = mass * (3 * r * r + (2 * half_len) ** 2) / 12
    i_hinge = i_com + mass * (Lc - half_len) ** 2
    c_lin = 2 * case.sensor_damping * math.sqrt(k_lin * mass)
    c_rot = 2 * case.sensor_damping * math.sqrt(k_rot * i_hinge)
    tau = case.servo_lag_s
    mu = case.friction
    geoms = []
    planar = case.geometry == "planar"
    if planar:
        # The section in the plane of the tilt: a slot of width D (walls at x = +-R, the
        # 45 deg chamfer above each), deep enough in y for the peg's section.
        n, half_t = 2, 2 * r
    for k in (range(n) if planar else _segments_near_the_plane(n, case.plane_segments)):
        a = 2 * math.pi * k / n
        ca, sa = math.cos(a), math.sin(a)
        # Bore wall: inner face at R, from the chamfer's foot down to the bottom.
        zc = -(ch + depth) / 2
        rc = R + wall / 2
        q = f"{math.cos(a / 2)} 0 0 {math.sin(a / 2)}"
        geoms.append(f'<geom type="box" size="{wall / 2} {half_t} {(depth - ch) / 2}" '
                     f'pos="{rc * ca} {rc * sa} {zc}" quat="{q}" class="hole"/>')
        if ch <= 0:
            continue  # a sharp edge: no chamfer box
        # Chamfer: a box whose inner face is the 45 deg cone from (R, -ch) to (R + ch, 0).
        th = wall / 2
        cr, cz = R + ch / 2 + th / math.sqrt(2), -ch / 2 - th / math.sqrt(2)
        # Rotate about z by a, then tilt the box's inner face 45 deg about its tangent.
        qz = np.array([math.cos(a / 2), 0, 0, math.sin(a / 2)])
        qt = np.array([math.cos(math.pi / 8), 0, math.sin(math.pi / 8), 0])
        qc = _quat_mul(qz, qt)
        geoms.append(f'<geom type="box" size="{th} {half_t} {ch / math.sqrt(2)}" '
                     f'pos="{cr * ca} {cr * sa} {cz}" quat="{" ".join(map(str, qc))}" '
                     'class="hole"/>')
    peg_geom = (f'<geom name="peg" type="{"box" if planar else "cylinder"}" '
                f'size="{f"{r} {r} {half_len}" if planar else f"{r} {half_len}"}" '
                f'pos="0 0 {-(Lc - half_len)}" rgba="0.8 0.5 0.2 1" mass="0"/>')
    acts = []
    for j, (k, c) in zip(("x", "z", "ry"), ((k_lin, c_lin), (k_lin, c_lin), (k_rot, c_rot)),
                            strict=True):
        if servos == "arm":
            # The hand is the engine's: an integrator whose activation (reset to the
            # engine's pose at each exchange) moves at ctrl, the hand's mean velocity
            # over the exchange; the plain actuator's c ctrl is the damper's hand end.
            acts.append(f'<general name="hand_{j}" joint="{j}" dyntype="integrator" '
                        f'gainprm="{k}" biastype="affine" biasprm="0 {-k} {-c}"/>')
            acts.append(f'<general name="hand_rate_{j}" joint="{j}" gainprm="{c}"/>')
            continue
        acts.append(f'<general name="hand_{j}" joint="{j}" dyntype="filterexact" '
                    f'dynprm="{tau}" gainprm="{k - c / tau}" biastype="affine" '
                    f'biasprm="0 {-k} {-c}"/>')
        acts.append(f'<general name="hand_rate_{j}" joint="{j}" gainprm="{c / tau}"/>')
    return f"""<mujoco model="peg_in_hole">
  <option timestep="{case.timestep_s}" gravity="0 0 0" integrator="implicitfast"
          cone="{case.cone}" impratio="{case.impratio}"
          noslip_iterations="{case.noslip_iterations}"/>
  <default>
    <geom solref="{case.solref_timeconst_s} 1"
          solimp="{case.solimp_dmin} {case.solimp_dmax} {case.solimp_width_in * s}"
          condim="3" friction="{mu} 0.005 0.0001"/>
    <default class="hole"><geom rgba="0.6 0.6 0.65 1"/></default>
  </default>
  <worldbody>
    <body name="peg">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <joint name="ry" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 {-(Lc - half_len)}" mass="{mass}"
                diaginertia="{i_com} {i_com} {i_axis}"/>
      {peg_geom}
    </body>
    {chr(10).join(geoms)}
  </worldbody>
  <actuator>
    {chr(10).join(acts)}
  </actuator>
</mujoco>"""


def _segments_near_the_plane(n: int, each_side: int) -> list[int]:
    # The bore's segments within each_side of the +x and -x faces: a peg that moves in the
    # x-z plane touches only those (the rest would cost MuJoCo a narrow-phase test each
    # step for nothing: the peg's bounding volume covers the whole ring).
    near = set()
    for centre in (0, n // 2):
        for k in range(-each_side, each_side + 1):
            near.add((centre + k) % n)
    return sorted(near)


def _quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def peg_model(case: PegCase, acc: PegAccommodation, servos: str = "lag"):
    """MuJoCo's model and data of the case, at the start: the hand (and the peg, the
    sensor unloaded) above the hole with the case's lateral and angular errors
    (``servos``: :func:`peg_mjcf`).

    Returns ``(model, data, start)``, ``start`` the hand's start pose ``(x, z, theta)``
    (m, m, rad) of the hand frame's origin.
    """
    # Without the 'contact' extra a stand-in whose first use names it (exit 2 at the
    # command line, as pinocchio's does), not a traceback from inside the run.
    mujoco = optional_import("mujoco", "contact")
    model = mujoco.MjModel.from_xml_string(peg_mjcf(case, acc, servos))
    data = mujoco.MjData(model)
    s = M_PER_IN
    Lc = case.compliance_centre_in * s
    th0 = case.angle_error_rad
    start = np.array([case.lateral_error_in * s + Lc * math.sin(th0),
                      case.start_height_in * s + Lc * math.cos(th0), th0])
    data.qpos[:] = start
    data.act[:] = start
    data.ctrl[:] = np.repeat(start, 2) if servos == "lag" else 0.0
    mujoco.mj_forward(model, data)
    return model, data, start


def contact_force_split(model, data, geom: str = "peg"):
    """Each contact of ``geom``: its normal force and the size of its friction force
    (N), from ``mj_contactForce`` (MuJoCo's contact frame: the normal first).

    Returns ``(normal, tangential)`` arrays, one entry per contact.
    """
    mujoco = optional_import("mujoco", "contact")
    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, geom)
    f6 = np.zeros(6)
    normal, tangential = [], []
    for i in range(data.ncon):
        c = data.contact[i]
        if gid not in (c.geom1, c.geom2):
            continue
        mujoco.mj_contactForce(model, data, i, f6)
        normal.append(f6[0])
        tangential.append(math.hypot(f6[1], f6[2]))
    return np.array(normal), np.array(tangential)


def run_peg(case: PegCase, acc: PegAccommodation, frames_at=None, arm=None,
            exchanges: int = EXCHANGES_PER_UPDATE,
            wrench_samples: int = WRENCH_SAMPLES, coupling: str = COUPLING) -> dict:
    """Simulate one case. Returns traces (per update) and the outcome.

    Parameters
    ----------
    case : PegCase
    acc : PegAccommodation
        The computer's scales (with ``arm``: the sensor's stiffness only, the computer is
        the arm's controller).
    frames_at : sequence of float, optional
    arm : ArmHand, optional
        The hand as the engine's arm (:mod:`hydroservo.sim.peg_arm`): its joint servos
        and dynamics in the engine, the computer its hand controller; None: the hand
        follows the computer through the ``servo_lag_s`` stand-in.
    exchanges : int
        With ``arm``: exchanges between the engine and MuJoCo per update (>= 1).
    wrench_samples : int
        With ``arm`` and ``coupling="wrench"``: the wrench the engine takes over an
        exchange is the mean of this many equally spaced samples over the previous one
        (1: its end value).
    coupling : {"spring", "wrench"}
        With ``arm``: ``"spring"``, the sensor's spring and damper are in the engine too
        (linearised at each exchange's start, to the peg's pose from MuJoCo), so the stiff
        wrist-and-sensor modes are stepped inside the engine; ``"wrench"``, the sensor's
        wrench from MuJoCo held over the exchange as the joints' load (unstable at most
        exchange rates: docs/popeye-fine-motion.md).

    Returns
    -------
    dict
        ``t``, ``depth_in`` (tip below the hole's top), ``tip_x_in``, ``tilt_rad``,
        ``force_lb`` (sensor's x, z in lbf and y moment in lbf in, as the contacts load the
        peg), ``phase`` (0, 1, 2: :data:`PHASE_NAMES`), ``steps``, ``updates``,
        ``mujoco_s`` and ``computer_s`` (wall time in each), ``mujoco_cpu_s`` and
        ``loop_cpu_s`` (CPU time in MuJoCo's steps and in the whole loop), ``frames``
        (snapshots of the peg's joints and the hand at the times in ``frames_at``); with
        ``arm`` also ``engine_cpu_s`` (the engine's controller and arm steps, with the
        coupling's numpy around them: the Jacobian, the spring's rows, the hand's pose),
        ``exchange_cpu_s`` (the exchange's Python: frames, loads, the wrench),
        ``out_of_plane`` (the hand's largest motion out of the peg's plane, in or rad),
        ``sag_in`` (the arm's settle under gravity before the start), and the engine's
        hand in the plane per update, ``hand_x_in``, ``hand_z_in``, ``hand_tilt_rad``.
    """
    if arm is not None:
        return _run_peg_arm(case, acc, arm, frames_at, exchanges, wrench_samples, coupling)
    import time

    mujoco = optional_import("mujoco", "contact")
    model, data, start = peg_model(case, acc)
    s = M_PER_IN
    Lc = case.compliance_centre_in * s
    x0, z0, th0 = start
    r = case.peg_diameter_in / 2 * s
    k_lin = acc.sensor_k_lin_lb_in * N_PER_LB / s
    k_rot = acc.sensor_k_rot_lb_in_rad * N_PER_LB * s

    # The computer's words (the planar case's three axes of the six).
    per = np.array(acc.units_per_count)
    rate_unit = np.array([acc.hand_count_in, acc.hand_count_in, acc.hand_count_rad]) \
        / 2 ** acc.shftp * acc.update_hz  # hand rate of one rate word, in/s or rad/s
    G = np.zeros((6, 6))
    for i, ax in enumerate(_AXES):
        G[ax, ax] = acc.gains[i] * per[i] / rate_unit[i]  # rate words per count
    gain_words = fixed_point_matrix(G, acc.gain_shift)
    jinv_shift = 8
    jinv = np.zeros((3, 6), dtype=np.int64)
    for i, ax in enumerate(_AXES):
        jinv[i, ax] = 2 ** jinv_shift
    comrat = np.zeros(6, dtype=np.int64)
    v_word = round(case.insertion_speed_in_s / rate_unit[1])
    comrat[2] = (-v_word) & 0o777777
    ones = np.ones(6, dtype=np.int64)
    zeros6 = np.zeros(6, dtype=np.int64)
    eiteen = np.zeros(3, dtype=np.int64)
    upcom = np.zeros(3, dtype=np.int64)
    uprate = np.zeros(6, dtype=np.int64)
    counts = np.zeros(6, dtype=np.int64)
    limitc = np.full(3, acc.limitc, dtype=np.int64)
    limitf, limitr = ones * acc.limitf, ones * acc.limitr
    sign_bit = 1 << 17

    steps_per_update = max(1, round(1.0 / (acc.update_hz * case.timestep_s)))
    n_updates = int(case.duration_s * acc.update_hz)
    ct0, st0 = math.cos(th0), math.sin(th0)
    n_window = max(1, int(round(STALL_WINDOW_S * acc.update_hz)))
    stall_travel = STALL_FRACTION * case.insertion_speed_in_s * STALL_WINDOW_S
    command = np.repeat(start, 2)  # each joint's two actuators take the same command

    out = {k: np.zeros(n_updates) for k in ("t", "depth_in", "tip_x_in", "tilt_rad", "fx_lb",
                                            "fz_lb", "my_lb_in")}
    out["phase"] = np.zeros(n_updates, dtype=np.int8)
    frames = []
    frames_at = sorted(frames_at or [])
    t_mj = t_cpu = cpu_mj = 0.0
    cpu_loop = time.process_time()
    n_done = n_updates
    qpos, act = data.qpos, data.act
    bad_qacc = int(mujoco.mjtWarning.mjWARN_BADQACC)
    # The tip's centre 0.01 in beyond where the walls let it be (the radial clearance),
    # or the peg 100 times faster than the hand is commanded (or 100 in/s).
    through_x = ((case.hole_diameter_in - case.peg_diameter_in) / 2 + 0.01) * s
    v_wild = 100 * max(1.0, case.insertion_speed_in_s) * s
    for n in range(n_updates):
        c0 = time.perf_counter()
        # The sensor carries the contacts' load: the spring between hand (the actuators'
        # activation) and peg, in the hand's frame; the computer reads the hand's push on
        # the surroundings, -k q.
        dx, dz = qpos[0] - act[0], qpos[1] - act[1]
        ch, sh = math.cos(act[2]), math.sin(act[2])
        fx = k_lin * (dx * ch - dz * sh) / N_PER_LB
        fz = k_lin * (dx * sh + dz * ch) / N_PER_LB
        my = k_rot * (qpos[2] - act[2]) / (N_PER_LB * s)
        counts[0] = adc_count(-fx, per[0], 0.0, acc.adc_bits)
        counts[2] = adc_count(-fz, per[1], 0.0, acc.adc_bits)
        counts[4] = adc_count(-my, per[2], 0.0, acc.adc_bits)
        hand_accommodation_update(counts, comrat, gain_words, acc.gain_shift, jinv,
                                  jinv_shift, zeros6, ones, limitf, ones,
                                  limitr, eiteen, acc.read_shift, acc.shftp,
                                  limitc, upcom, uprate, True)
        # The D/A counts (signed words) are hand position counts in the hand's own axes
        # (reach along the tilted peg): rotate the translation by the hand's start tilt.
        w0, w1, w2 = (int(w) - (int(w) & sign_bit) * 2 for w in upcom)
        dxl, dzl = w0 * acc.hand_count_in * s, w1 * acc.hand_count_in * s
        command[0:2] = x0 + dxl * ct0 + dzl * st0
        command[2:4] = z0 - dxl * st0 + dzl * ct0
        command[4:6] = th0 + w2 * acc.hand_count_rad
        data.ctrl[:] = command
        c1 = time.perf_counter()
        p1 = time.process_time()
        mujoco.mj_step(model, data, steps_per_update)
        cpu_mj += time.process_time() - p1
        tilt, tip_x, tip_z, sides = _peg_after_step(
            data, case, Lc, r, through_x, v_wild, bad_qacc,
            f"{case.timestep_s * 1e6:g} us step is too long for this case")
        c2 = time.perf_counter()
        t_cpu += c1 - c0
        t_mj += c2 - c1
        t = (n + 1) / acc.update_hz
        _record_update(out, n, t, tip_x, tip_z, tilt, (fx, fz, my), sides)
        if _run_ends(out, n, t, case, frames, frames_at, qpos, act, n_window, stall_travel):
            n_done = n + 1
            break
    for k in out:
        out[k] = out[k][:n_done]
    out.update(steps=n_done * steps_per_update, updates=n_done, mujoco_s=t_mj,
               computer_s=t_cpu, mujoco_cpu_s=cpu_mj,
               loop_cpu_s=time.process_time() - cpu_loop, frames=frames,
               model_xml=peg_mjcf(case, acc))
    return out




def _peg_after_step(data, case: PegCase, Lc: float, r: float, through_x: float,
                    v_wild: float, bad_qacc: int, step_words: str):
    """The peg's tilt and tip (m) after MuJoCo's steps of an update, and how many sides
    of its axis carry contacts (0, 1, 2: :data:`PHASE_NAMES`).

    An unstable step shows as a peg through a wall or flying off, long before a NaN (and
    MuJoCo resets a model that reaches one and goes on): raised, never numbers.
    """
    x, z, tilt = data.qpos.tolist()  # Python's floats, faster than numpy's scalars
    vx, vz, _ = data.qvel.tolist()
    tip_x = x - Lc * math.sin(tilt)
    tip_z = z - Lc * math.cos(tilt)
    through = -tip_z / M_PER_IN > case.chamfer_in + 0.01 and abs(tip_x) > through_x
    if (data.warning.number[bad_qacc] or through
            or abs(vx) > v_wild or abs(vz) > v_wild):
        raise SimulationDivergedError(
            f"the peg's MuJoCo model went unstable at t = {data.time:.4g} s ("
            + ("the peg passed through the hole's wall" if through else
               "the peg's speed left any physical range") + f"; the {step_words})")
    sides = 0
    if data.ncon:
        # Which side of the peg's axis each contact lies on, at its height. Every
        # contact is the peg's: the hole's geoms are static, never collided together.
        # (Python's floats over the few contacts: numpy's calls on them cost 8 us.)
        slope, edge = math.tan(tilt), 0.3 * r
        right = left = False
        for cx, _, cz in data.contact.pos.tolist():
            off = cx - (tip_x + (cz - tip_z) * slope)
            right = right or off > edge
            left = left or off < -edge
        sides = int(right) + int(left)
    return tilt, tip_x, tip_z, sides


def _record_update(out: dict, n: int, t: float, tip_x: float, tip_z: float, tilt: float,
                   force, sides: int) -> None:
    """Update ``n``'s row of the traces (the tip in inches, the sensor's ``(fx, fz, my)``
    in lbf and lbf in)."""
    out["t"][n] = t
    out["depth_in"][n] = -tip_z / M_PER_IN
    out["tip_x_in"][n] = tip_x / M_PER_IN
    out["tilt_rad"][n] = tilt
    out["fx_lb"][n], out["fz_lb"][n], out["my_lb_in"][n] = force
    out["phase"][n] = sides


def _run_ends(out: dict, n: int, t: float, case: PegCase, frames: list, frames_at: list,
              qpos, act, n_window: int, stall_travel: float) -> bool:
    """After update ``n``: the frames due by ``t`` kept; whether the run ends there, the
    tip at the target depth or stalled (:func:`peg_outcome`'s rule over the window just
    ended: the damper law's push has balanced the contacts, and nothing in the model
    changes after)."""
    while frames_at and t >= frames_at[0]:
        frames.append({"t": t, "qpos": qpos.copy(), "hand": act.copy()})
        frames_at.pop(0)
    depth = out["depth_in"]
    if depth[n] >= case.target_depth_in:
        return True
    return bool(case.stop_at_stall and n >= n_window
                and depth[n] - depth[n - n_window] < stall_travel)


def _run_peg_arm(case: PegCase, acc: PegAccommodation, arm, frames_at, exchanges: int,
                 wrench_samples: int, coupling: str) -> dict:
    """:func:`run_peg` with the hand the engine's arm (:mod:`hydroservo.sim.peg_arm`)."""
    import time

    if exchanges < 1 or wrench_samples < 1:
        raise ValueError(f"exchanges = {exchanges}, wrench_samples = {wrench_samples}: "
                         "each must be at least 1")
    mujoco = optional_import("mujoco", "contact")
    p_start = time.process_time()
    model, data, start = peg_model(case, acc, "arm")
    s = M_PER_IN
    Lc = case.compliance_centre_in * s
    r = case.peg_diameter_in / 2 * s
    k_lin = acc.sensor_k_lin_lb_in * N_PER_LB / s
    k_rot = acc.sensor_k_rot_lb_in_rad * N_PER_LB * s
    # the damper's coefficients are the actuators' (peg_mjcf's): read back from the model
    c_lin = -float(model.actuator_biasprm[0, 2])
    c_rot = -float(model.actuator_biasprm[4, 2])
    spring = coupling == "spring"
    k_arm = np.array([acc.sensor_k_lin_lb_in, acc.sensor_k_lin_lb_in,
                      acc.sensor_k_rot_lb_in_rad])
    # SI to the arm's units: N s/m to lbf s/in, N m s/rad to lbf in s/rad
    c_arm = np.array([c_lin * s, c_lin * s, c_rot / s]) / N_PER_LB
    stepper = ArmHandStepper(arm, acc.update_hz, exchanges,
                             (k_arm, c_arm) if spring else None)
    R0, p0 = stepper.pose()
    R_plane = planar_frame(R0, start[2])
    # the plane's origin: the settled hand is at the model's start (x0, z0), inch
    origin = p0 - R_plane @ np.array([start[0], 0.0, start[1]]) / s
    steps_total = max(1, round(1.0 / (acc.update_hz * case.timestep_s)))
    if steps_total % exchanges:
        raise ValueError(f"exchanges = {exchanges} does not divide the update's "
                         f"{steps_total} MuJoCo steps")
    per_exchange = steps_total // exchanges
    if per_exchange % wrench_samples:
        raise ValueError(f"wrench_samples = {wrench_samples} does not divide an "
                         f"exchange's {per_exchange} MuJoCo steps")
    chunk = per_exchange // wrench_samples
    h = 1.0 / acc.update_hz / exchanges
    n_updates = int(case.duration_s * acc.update_hz)
    n_window = max(1, int(round(STALL_WINDOW_S * acc.update_hz)))
    stall_travel = STALL_FRACTION * case.insertion_speed_in_s * STALL_WINDOW_S
    out = {k: np.zeros(n_updates) for k in ("t", "depth_in", "tip_x_in", "tilt_rad", "fx_lb",
                                            "fz_lb", "my_lb_in", "hand_x_in", "hand_z_in",
                                            "hand_tilt_rad")}
    out["phase"] = np.zeros(n_updates, dtype=np.int8)
    frames = []
    frames_at = sorted(frames_at or [])
    qpos, qvel, act = data.qpos, data.qvel, data.act
    bad_qacc = int(mujoco.mjtWarning.mjWARN_BADQACC)
    through_x = ((case.hole_diameter_in - case.peg_diameter_in) / 2 + 0.01) * s
    v_wild = 100 * max(1.0, case.insertion_speed_in_s) * s
    to_lb, to_lb_in = 1.0 / N_PER_LB, 1.0 / (N_PER_LB * s)
    # the hand's pose in the plane (m, m, rad), where the engine left it
    hand = tuple(float(x) for x in start)
    wrench = np.zeros(6)  # on the hand, world-aligned, lbf and lbf in
    planar_w = np.zeros(3)
    reading = np.zeros(6)
    # the spring's exchange: the plane, and the peg's and the hand's planar poses in the
    # arm's units (in, in, rad)
    plane = (R_plane, origin)
    to_arm = np.array([s, s, 1.0])
    peg, peg_v, here = np.zeros(3), np.zeros(3), np.zeros(3)
    off_plane = 0.0
    cpu_mj = cpu_engine = 0.0
    cpu_loop = time.process_time()
    n_done = n_updates
    step_words = f"{case.timestep_s * 1e6:g} us step, {exchanges} exchange(s) an update"
    for n in range(n_updates):
        # The computer's A/D samples the sensor now: the spring's deflection, in the
        # hand's frame (the hand's push on the peg), as the lag's path reads it. (Python's
        # floats: the arithmetic on numpy's scalars took three times as long.)
        px, pz, pth = qpos.tolist()
        ax, az, ath = act.tolist()
        dx, dz = px - ax, pz - az
        ch, sh = math.cos(ath), math.sin(ath)
        fx = k_lin * (dx * ch - dz * sh) / N_PER_LB
        fz = k_lin * (dx * sh + dz * ch) / N_PER_LB
        my = k_rot * (pth - ath) / (N_PER_LB * s)
        # hand axes (reach, sweep, lift, twist, tilt, turn): reach is -z of the peg's
        # frame, sweep its x, lift its -y (peg_arm.HAND_IN_PEG)
        reading[0], reading[1], reading[5] = fz, -fx, my
        # (four clock readings an update: each is a system call, 1.6 us)
        p1 = time.process_time()
        if not spring:
            stepper.update(reading)
        for e in range(exchanges):
            if spring:
                # the sensor's spring in the engine, to the peg's pose (MuJoCo's, at the
                # exchange's start, held: carried on at its velocity, the peg's ringing
                # on the spring made 2 to 10 exchanges an update diverge); the first
                # exchange after the computer's update, in the same call
                np.divide(qpos, to_arm, out=peg)
                np.divide(qvel, to_arm, out=peg_v)
                np.divide(hand, to_arm, out=here)
                x1, z1, th1, off = stepper.spring_exchange(plane, peg, peg_v, here,
                                                           reading if e == 0 else None)
                p2 = time.process_time()
            else:
                f_world = R_plane @ np.array([planar_w[0], 0.0, planar_w[1]])
                m_world = R_plane @ np.array([0.0, planar_w[2], 0.0])
                wrench[:3], wrench[3:] = f_world, m_world
                stepper.advance(joint_loads(stepper.jacobian(), wrench, stepper.radius))
                Rh, ph = stepper.pose()
                p2 = time.process_time()
                x1, z1, th1, off = planar_pose(R_plane, origin, Rh, ph)
            cpu_engine += p2 - p1
            off_plane = max(off_plane, off)
            new = (x1 * s, z1 * s, th1)
            vel = ((new[0] - hand[0]) / h, (new[1] - hand[1]) / h, (new[2] - hand[2]) / h)
            act[:] = hand
            data.ctrl[:] = (vel[0], vel[0], vel[1], vel[1], vel[2], vel[2])
            p1 = time.process_time()
            if spring:
                mujoco.mj_step(model, data, per_exchange)
            else:
                planar_w[:] = 0.0
                for _k in range(wrench_samples):
                    mujoco.mj_step(model, data, chunk)
                    # the sensor's force and moment on the hand (spring and damper), lbf
                    planar_w[0] += (k_lin * (qpos[0] - act[0])
                                    + c_lin * (qvel[0] - vel[0])) * to_lb
                    planar_w[1] += (k_lin * (qpos[1] - act[1])
                                    + c_lin * (qvel[1] - vel[1])) * to_lb
                    planar_w[2] += (k_rot * (qpos[2] - act[2])
                                    + c_rot * (qvel[2] - vel[2])) * to_lb_in
                planar_w /= wrench_samples
            p2 = time.process_time()
            cpu_mj += p2 - p1
            p1 = p2  # the next exchange's engine part starts here
            hand = new
        tilt, tip_x, tip_z, sides = _peg_after_step(data, case, Lc, r, through_x, v_wild,
                                                    bad_qacc, step_words)
        t = (n + 1) / acc.update_hz
        _record_update(out, n, t, tip_x, tip_z, tilt, (fx, fz, my), sides)
        out["hand_x_in"][n], out["hand_z_in"][n] = hand[0] / s, hand[1] / s
        out["hand_tilt_rad"][n] = hand[2]
        if _run_ends(out, n, t, case, frames, frames_at, qpos, act, n_window, stall_travel):
            n_done = n + 1
            break
    for k in out:
        out[k] = out[k][:n_done]
    loop = time.process_time() - cpu_loop
    out.update(steps=n_done * steps_total, updates=n_done, mujoco_s=cpu_mj,
               computer_s=cpu_engine, mujoco_cpu_s=cpu_mj, engine_cpu_s=cpu_engine,
               exchange_cpu_s=loop - cpu_mj - cpu_engine, loop_cpu_s=loop,
               setup_cpu_s=cpu_loop - p_start, frames=frames, out_of_plane=off_plane,
               sag_in=stepper.sag_in, exchanges=exchanges, wrench_samples=wrench_samples,
               model_xml=peg_mjcf(case, acc, "arm"))
    return out


def peg_outcome(trace: dict, case: PegCase) -> dict:
    """Inserted or not, insertion time, peak force, contact phases, jammed, wedged.

    ``jammed``: stalled in the hole (below the chamfer) and not wedged; ``wedged``:
    stalled in two-point contact at a depth ``l`` below the hole's edge (the chamfer's
    foot) with ``l / d < mu`` (Whitney's geometric condition, here read off the
    simulation); ``missed``: stalled on the chamfer or the
    top (the lateral error beyond what the chamfer takes). ``insertion_time_s`` and
    ``first_two_point_depth_in`` are None where there is none.
    """
    depth = trace["depth_in"]
    t = trace["t"]
    phase = trace["phase"]
    inserted = bool(depth.size and depth[-1] >= case.target_depth_in)
    force = np.hypot(trace["fx_lb"], trace["fz_lb"])
    dt = t[1] - t[0] if t.size > 1 else 0.0
    n_win = max(1, int(round(STALL_WINDOW_S / dt))) if dt else 1
    stalled = False
    if not inserted and depth.size > n_win:
        stalled = bool(depth[-1] - depth[-n_win - 1]
                       < STALL_FRACTION * case.insertion_speed_in_s * STALL_WINDOW_S)
    in_hole = bool(depth.size and depth[-1] > case.chamfer_in)
    two = phase == 2
    # Whitney's depth l is measured from the hole's edge, the chamfer's foot.
    wedged = bool(stalled and in_hole and two[-1]
                  and (depth[-1] - case.chamfer_in) / case.peg_diameter_in < case.friction)
    jammed = bool(stalled and in_hole and not wedged)
    first_two = float(depth[np.argmax(two)]) if two.any() else None
    return {
        "inserted": inserted,
        "insertion_time_s": float(t[-1]) if inserted else None,
        "peak_force_lb": float(force.max()) if force.size else 0.0,
        "peak_moment_lb_in": float(np.abs(trace["my_lb_in"]).max()) if force.size else 0.0,
        "one_point_time_s": float(np.sum(phase == 1) * dt),
        "two_point_time_s": float(np.sum(two) * dt),
        "first_two_point_depth_in": first_two,
        "final_depth_in": float(depth[-1]) if depth.size else 0.0,
        "stalled": stalled,
        "missed": bool(stalled and not in_hole),
        "jammed": jammed,
        "wedged": wedged,
    }
