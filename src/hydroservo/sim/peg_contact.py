"""A round peg into a chamfered hole: MuJoCo's contact with friction, FEEL's accommodation.

The choice (issue 26, deliverable 4): MuJoCo in the loop, stepped through its C API
(``mujoco.mj_step``), coupled to the computer at the computer's update rate. We write no
contact model of our own: MuJoCo is made for this, and a compiled contact model that
agrees with it is work not done here (``docs/popeye-fine-motion.md`` says what it
would take). Each update: the wrist sensor's A/D counts (the rig's converter), the hand
accommodation in PDP-9 words (:func:`hydroservo.computer.accommodation.
hand_accommodation_update`), its position commands through the joint servos; in
between, MuJoCo steps the peg.

The model, in the plane of the errors (``x`` lateral, ``z`` up; the hole's top at
``z = 0``):

* The hole: a block whose bore is a ring of ``segments`` boxes with flat inner faces at
  the hole's radius (MuJoCo collides convex shapes only: a round bore is a polygon whose
  faces touch the circle), a 45 deg chamfer ring of width ``chamfer_in`` above it.
* The peg: a rigid cylinder held by the hand through the wrist sensor, a spring of the
  sensor's stiffness in ``x``, ``z`` and about ``y`` (three joints at the hand frame's
  origin, ``compliance_centre_in`` above the tip), lightly damped (``sensor_damping``,
  a fraction of critical, assumed: a strain-gauge flexure's structural damping).
* The hand (a MuJoCo mocap body): the arm's joints are not simulated here (they need the
  arm in the engine); the hand follows the computer's commands through a first-order lag
  of ``servo_lag_s``, standing for the joint servos at the fine-motion bandwidth.
* Gravity off: the sensor is tared with the peg held (FEEL's BIAS does this on the rig).

Units: settings in inch, lbf, s, rad; MuJoCo in SI (converted here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..computer.accommodation import fixed_point_matrix, hand_accommodation_update
from ..computer.interface import adc_count
from ..computer.pdp9 import to_signed
from ..lazy import optional_import

__all__ = ["M_PER_IN", "N_PER_LB", "PHASE_NAMES", "PegCase", "PegAccommodation",
           "peg_mjcf", "run_peg", "STALL_WINDOW_S", "STALL_FRACTION", "peg_outcome"]

M_PER_IN = 0.0254
N_PER_LB = 4.4482216152605
#: Contact phase codes in the traces.
PHASE_NAMES = ("none", "one-point", "two-point")
# The hand axes of the planar case within the sensor's six: Fx, Fz, My.
_AXES = (0, 2, 4)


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
    timestep_s: float = 1e-4
    sensor_damping: float = 0.2
    servo_lag_s: float = 1.0 / (2 * math.pi * 10.0)
    impratio: float = 1.0
    noslip_iterations: int = 0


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


def peg_mjcf(case: PegCase, acc: PegAccommodation) -> str:
    """The MJCF of the case (MuJoCo's XML, SI units)."""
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
    # The peg's inertia about the hand's origin (cylinder about its centre, then shifted).
    i_axis = 0.5 * mass * r * r
    i_cross = mass * (3 * r * r + (2 * half_len) ** 2) / 12 + mass * (Lc - half_len) ** 2
    c_lin = 2 * case.sensor_damping * math.sqrt(k_lin * mass)
    c_rot = 2 * case.sensor_damping * math.sqrt(k_rot * i_cross)
    mu = case.friction
    geoms = []
    for k in _segments_near_the_plane(n, case.plane_segments):
        a = 2 * math.pi * k / n
        ca, sa = math.cos(a), math.sin(a)
        # Bore wall: inner face at R, from the chamfer's foot down to the bottom.
        zc = -(ch + depth) / 2
        rc = R + wall / 2
        q = f"{math.cos(a / 2)} 0 0 {math.sin(a / 2)}"
        geoms.append(f'<geom type="box" size="{wall / 2} {half_t} {(depth - ch) / 2}" '
                     f'pos="{rc * ca} {rc * sa} {zc}" quat="{q}" class="hole"/>')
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
    return f"""<mujoco model="peg_in_hole">
  <option timestep="{case.timestep_s}" gravity="0 0 0" integrator="implicitfast"
          cone="elliptic" impratio="{case.impratio}" noslip_iterations="{case.noslip_iterations}"/>
  <default>
    <geom solref="0.0004 1" solimp="0.95 0.99 0.0001" condim="3"
          friction="{mu} 0.005 0.0001"/>
    <default class="hole"><geom rgba="0.6 0.6 0.65 1"/></default>
  </default>
  <worldbody>
    <body name="hand" mocap="true" pos="0 0 {Lc + 0.1}">
      <body name="peg">
        <joint name="sx" type="slide" axis="1 0 0" stiffness="{k_lin}" damping="{c_lin}"/>
        <joint name="sz" type="slide" axis="0 0 1" stiffness="{k_lin}" damping="{c_lin}"/>
        <joint name="hy" type="hinge" axis="0 1 0" stiffness="{k_rot}" damping="{c_rot}"/>
        <inertial pos="0 0 {-(Lc - half_len)}" mass="{mass}"
                  diaginertia="{i_cross} {i_cross} {i_axis}"/>
        <geom name="peg" type="cylinder" size="{r} {half_len}" pos="0 0 {-(Lc - half_len)}"
              rgba="0.8 0.5 0.2 1" mass="0"/>
      </body>
    </body>
    {chr(10).join(geoms)}
  </worldbody>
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


def run_peg(case: PegCase, acc: PegAccommodation, frames_at=None) -> dict:
    """Simulate one case. Returns traces (per update) and the outcome.

    Returns
    -------
    dict
        ``t``, ``depth_in`` (tip below the hole's top), ``tip_x_in``, ``tilt_rad``,
        ``force_lb`` (sensor's x, z in lbf and y moment in lbf in, as the contacts load the
        peg), ``phase`` (0, 1, 2: :data:`PHASE_NAMES`), ``steps``, ``updates``,
        ``mujoco_s`` and ``computer_s`` (wall time in each), ``frames`` (model, data
        snapshots' qpos and mocap pose at the times in ``frames_at``).
    """
    import time

    # Without the 'contact' extra a stand-in whose first use names it (exit 2 at the
    # command line, as pinocchio's does), not a traceback from inside the run.
    mujoco = optional_import("mujoco", "contact")
    model = mujoco.MjModel.from_xml_string(peg_mjcf(case, acc))
    data = mujoco.MjData(model)
    s = M_PER_IN
    Lc = case.compliance_centre_in * s
    th0 = case.angle_error_rad
    x0 = case.lateral_error_in * s + Lc * math.sin(th0)
    z0 = case.start_height_in * s + Lc * math.cos(th0)
    peg_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "peg")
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

    steps_per_update = max(1, round(1.0 / (acc.update_hz * case.timestep_s)))
    n_updates = int(case.duration_s * acc.update_hz)
    dt = case.timestep_s
    lag = math.exp(-dt / case.servo_lag_s)
    hand = np.array([x0, z0, th0])
    command = hand.copy()
    data.mocap_pos[0] = [x0, 0.0, z0]
    data.mocap_quat[0] = [math.cos(th0 / 2), 0.0, math.sin(th0 / 2), 0.0]
    mujoco.mj_forward(model, data)

    out = {k: np.zeros(n_updates) for k in ("t", "depth_in", "tip_x_in", "tilt_rad", "fx_lb",
                                            "fz_lb", "my_lb_in")}
    out["phase"] = np.zeros(n_updates, dtype=np.int8)
    frames = []
    frames_at = sorted(frames_at or [])
    t_mj = t_cpu = 0.0
    n_done = n_updates
    for n in range(n_updates):
        c0 = time.perf_counter()
        # The sensor carries the contacts' load: the spring's force on the hand, k q, in the
        # hand's frame; the computer reads the hand's push on the surroundings, -k q.
        q = data.qpos
        wrench = (k_lin * q[0] / N_PER_LB, k_lin * q[1] / N_PER_LB,
                  k_rot * q[2] / (N_PER_LB * s))
        for i, ax in enumerate(_AXES):
            counts[ax] = adc_count(-wrench[i], per[i], 0.0, acc.adc_bits)
        hand_accommodation_update(counts, comrat, gain_words, acc.gain_shift, jinv,
                                  jinv_shift, zeros6, ones, ones * acc.limitf, ones,
                                  ones * acc.limitr, eiteen, acc.read_shift, acc.shftp,
                                  limitc, upcom, uprate, True)
        cmd = np.array([to_signed(int(w)) for w in upcom], dtype=float)
        # The D/A counts are hand position counts in the hand's own axes (reach along the
        # tilted peg): rotate the translation by the hand's start tilt.
        dxl, dzl = cmd[0] * acc.hand_count_in * s, cmd[1] * acc.hand_count_in * s
        command[0] = x0 + dxl * math.cos(th0) + dzl * math.sin(th0)
        command[1] = z0 - dxl * math.sin(th0) + dzl * math.cos(th0)
        command[2] = th0 + cmd[2] * acc.hand_count_rad
        c1 = time.perf_counter()
        for _ in range(steps_per_update):
            hand = command + (hand - command) * lag
            data.mocap_pos[0, 0] = hand[0]
            data.mocap_pos[0, 2] = hand[1]
            data.mocap_quat[0] = [math.cos(hand[2] / 2), 0.0, math.sin(hand[2] / 2), 0.0]
            mujoco.mj_step(model, data)
        c2 = time.perf_counter()
        t_cpu += c1 - c0
        t_mj += c2 - c1
        # The peg's tip and tilt in the world.
        tilt = hand[2] + data.qpos[2]
        cx, cz = data.mocap_pos[0, 0], data.mocap_pos[0, 2]
        px = cx + data.qpos[0] * math.cos(hand[2]) + data.qpos[1] * math.sin(hand[2])
        pz = cz - data.qpos[0] * math.sin(hand[2]) + data.qpos[1] * math.cos(hand[2])
        tip_x = px - Lc * math.sin(tilt)
        tip_z = pz - Lc * math.cos(tilt)
        sides = set()
        for c in data.contact[:data.ncon]:
            if peg_id not in (c.geom1, c.geom2):
                continue
            # Which side of the peg's axis the contact lies on, at its height.
            h = (c.pos[2] - tip_z)
            axis_x = tip_x + h * math.tan(tilt)
            off = c.pos[0] - axis_x
            if abs(off) > 0.3 * r:
                sides.add(1 if off > 0 else -1)
        t = (n + 1) / acc.update_hz
        out["t"][n] = t
        out["depth_in"][n] = -tip_z / s
        out["tip_x_in"][n] = tip_x / s
        out["tilt_rad"][n] = tilt
        out["fx_lb"][n], out["fz_lb"][n], out["my_lb_in"][n] = wrench
        out["phase"][n] = len(sides)
        while frames_at and t >= frames_at[0]:
            frames.append({"t": t, "qpos": data.qpos.copy(), "hand": hand.copy()})
            frames_at.pop(0)
        if -tip_z / s >= case.target_depth_in:
            n_done = n + 1
            break
    for k in out:
        out[k] = out[k][:n_done]
    out.update(steps=n_done * steps_per_update, updates=n_done, mujoco_s=t_mj,
               computer_s=t_cpu, frames=frames, model_xml=peg_mjcf(case, acc))
    return out


#: A stall: over this window the tip advanced less than STALL_FRACTION of the commanded
#: travel (the damper law's steady push has balanced the contacts).
STALL_WINDOW_S = 0.3
STALL_FRACTION = 0.05


def peg_outcome(trace: dict, case: PegCase) -> dict:
    """Inserted or not, insertion time, peak force, contact phases, jammed, wedged.

    ``jammed``: stalled in the hole (below the chamfer) and not wedged; ``wedged``:
    stalled in two-point contact at a depth ``l`` with ``l / d < mu`` (Whitney's geometric
    condition, here read off the simulation); ``missed``: stalled on the chamfer or the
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
    wedged = bool(stalled and in_hole and two[-1]
                  and depth[-1] / case.peg_diameter_in < case.friction)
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
