"""The peg's hand as the engine's six-joint arm: the joint servos and the arm's dynamics
stepped through the one engine (:func:`~hydroservo.sim.kernel.run_steps`) one exchange
at a time, the state carried, with the wrist sensor's wrench from MuJoCo as each joint's
held load, and the computer the engine's own hand controller (``CONTROLLER_HAND`` with
its wrench source, :mod:`hydroservo.sim.hand_controller`).

The exchange (issue 26, deliverable 4; ``docs/popeye-fine-motion.md``): per update of
the computer, the controller runs once (its commands written into the joints' ``thc``),
then ``exchanges`` times: the engine advances the arm over ``T / exchanges`` and MuJoCo
then drives the spring's hand end along the engine's hand trajectory over the same
interval (its mean velocity; :mod:`~hydroservo.sim.peg_contact`). By default the
sensor's spring and damper are in the engine too, to MuJoCo's peg pose held over the
exchange (:meth:`ArmHandStepper.couple`, one compiled call an exchange:
:meth:`ArmHandStepper.spring_exchange`); else (``coupling="wrench"``) the joints take
the loads ``F_load_i = -tau_i / R_i`` held, ``tau = J(q)^T w`` the wrench the sensor put
on the hand over the previous interval (``J`` at the interval's start, world-aligned
``[v; omega]``).

The planar frame: the peg's model lives in the plane of the tilt (``x`` lateral, ``z``
up, the tilt about ``y``). The hand's axes in the peg's own frame (tilted by ``theta``)
are: reach (the hand's ``x``) into the hole, ``-z``; sweep (``y``) lateral, ``x``; lift
(``z``) out of the plane, ``-y``; so the tilt is minus the turn about lift.
:func:`planar_frame` fixes the plane in the world from the hand's pose at the start (its
tilt there the case's start tilt); :func:`planar_pose` reads the hand there.

Units: the arm's (inch, lbf, rad, s).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numba
import numpy as np

from ..errors import DesignError, SimulationDivergedError
from ..model.arm_dynamics import hand_jacobian, hand_pose
from .arm_plant import ARM_PAR_HEAD, arm_step_tables, arm_steps_itself
from .blocks import (
    CONTROLLER_HAND,
    CONTROLLER_NONE,
    Controller,
    Coupling,
    Guards,
    LinearPart,
    Plant,
    Recorder,
    Schedule,
)
from .hand_controller import HandController, wrench_slots
from .hybrid import HybridModel
from .kernel import run_steps
from .simulate import NO_SCHEDULE, NO_SIGNALS, controller_arrays, kernel_arguments

__all__ = ["HAND_IN_PEG", "ArmHand", "ArmHandStepper", "joint_loads", "planar_frame",
           "planar_jacobian", "planar_pose", "SETTLE_S", "SETTLED_SPEED",
           "SPRING_SUBSTEPS"]

#: The hand's axes (columns: reach, sweep, lift) in the peg's own frame at zero tilt.
HAND_IN_PEG = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])
#: The arm settles under gravity at its held pose for this long before the peg starts.
SETTLE_S = 0.5
#: Settled: the wrist point moves slower than this at the settle's end, in/s.
SETTLED_SPEED = 1e-3
#: The arm's sub-steps an exchange when it carries the sensor's spring: 4 (1.25 ms at one
#: exchange an update) gave the outcomes, insertion times and wedged depths of 10 within
#: 0.01 s and 0.1 mil on six cases, 1 and 2 up to 0.27 s off in a slow two-point slide
#: (docs/popeye-fine-motion.md); the step is a few us of the exchange's cost.
SPRING_SUBSTEPS = 4
#: What a step that leaves the engine's range raises.
_DIVERGED_IN_CONTACT = ("the arm's joints diverged in contact with the peg (the engine's "
                       "state left its range)")


@dataclass(frozen=True, eq=False)
class ArmHand:
    """What the coupled hand needs: the arm's model, the computer and the pose.

    Parameters
    ----------
    model : HybridModel
        :func:`~hydroservo.sim.arm_model.build_arm_model` of the joints' servos.
    controller : HandController
        With ``wrench_units`` (the wrench source); its hand axes the computer's six.
    packed_arm : np.ndarray
    q0 : tuple of float
        The pose the joints are commanded to at the start, rad.
    joints : tuple of str
        The joints' names in the chain's order.
    load_radius_in : tuple of float
        Each joint's ``R``: its ``F_load`` acts there (``T_ext = R F_load``).
    """

    model: HybridModel
    controller: HandController
    packed_arm: np.ndarray
    q0: tuple
    joints: tuple
    load_radius_in: tuple


def joint_loads(jacobian: np.ndarray, wrench: np.ndarray, radius_in,
                planar: bool = False) -> np.ndarray:
    """Each joint's ``F_load`` (lbf at its ``R``) for a wrench on the hand.

    ``tau = J^T w`` (``w = [f; m]`` world-aligned, lbf and lbf in, acting on the hand;
    ``J`` the wrist point's ``[v; omega]``), and the joint's loop takes a load ``T_ext =
    R F_load`` against its motion (``I th'' = D dP - R F_load``): ``F_load = -tau / R``.
    ``planar``: ``jacobian`` is the planar one (3, n) and ``wrench`` its ``(f_x, f_z,
    m_y)`` in the plane (the same rule).
    """
    return -(np.asarray(jacobian, float).T @ np.asarray(wrench, float)) \
        / np.asarray(radius_in, float)


def planar_frame(R_hand: np.ndarray, tilt0: float) -> np.ndarray:
    """The plane's axes in the world (columns ``x, y, z``) from the hand's rotation at the
    start and its tilt there: ``R_hand = R_plane R_y(tilt0) HAND_IN_PEG``."""
    c, s = math.cos(tilt0), math.sin(tilt0)
    Ry = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return R_hand @ HAND_IN_PEG.T @ Ry.T


def planar_jacobian(R_plane: np.ndarray, jacobian: np.ndarray) -> np.ndarray:
    """The hand's planar Jacobian (3, n): the rates of ``x``, ``z`` (in/rad) and the
    tilt (about the plane's ``y``) from the world-aligned ``[v; omega]`` one."""
    J = np.asarray(jacobian, float)
    return np.vstack([R_plane[:, 0] @ J[:3], R_plane[:, 2] @ J[:3], R_plane[:, 1] @ J[3:]])


def planar_pose(R_plane: np.ndarray, origin: np.ndarray, R_hand: np.ndarray,
                p_hand: np.ndarray) -> tuple[float, float, float, float]:
    """The hand in the plane: ``(x, z, tilt, off)`` (in, in, rad), ``origin`` the world
    point that is the plane's ``(0, 0, 0)``; ``off`` the largest of its motion out of the
    plane (``|y|`` in, and its turns about ``x`` and ``z``, rad)."""
    d = R_plane.T @ (np.asarray(p_hand, float) - origin)
    Rp = R_plane.T @ R_hand @ HAND_IN_PEG.T  # R_y(tilt) when in the plane
    tilt = math.atan2(Rp[0, 2], Rp[2, 2])
    off = max(abs(d[1]), abs(Rp[1, 0]), abs(Rp[1, 2]), abs(Rp[0, 1]), abs(Rp[2, 1]))
    return float(d[0]), float(d[2]), tilt, float(off)


# The engine's calls of an exchange, compiled: from Python, numba reads run_steps' seven
# named groups of arrays at about 7 us a call (a namedtuple is typed in Python, a plain
# tuple of arrays in C), twice an update, and the exchange's Jacobians and loads were some
# 40 small numpy calls (about 30 us). Now one call an update (the computer's update and
# the first exchange), the groups as plain tuples (the stepper's ``engine``, ``computer``,
# ``no_computer``); the sums written out in order (numpy's matmul goes through BLAS,
# whose fused multiply-adds round differently in the last bit).


@numba.njit(cache=True)
def _engine_run(z, n_steps, engine, controller):
    """``run_steps`` of the arm from ``z`` over ``n_steps`` with ``controller``; ``engine``
    the step and the plain groups (:meth:`ArmHandStepper.__init__`). Returns the steps
    done."""
    h, linear_part, guards, plant, coupling, schedule, recorder = engine
    done, _, _ = run_steps(z, 0, n_steps, h, LinearPart(*linear_part), Guards(*guards),
                           Plant(*plant), Coupling(*coupling), Schedule(*schedule),
                           Controller(*controller), Recorder(*recorder), False)
    return done


@numba.njit(cache=True)
def _computer_update(z, reading, wrench_at, engine, controller):
    """The computer's update (:meth:`ArmHandStepper.update`)."""
    controller[2][wrench_at:wrench_at + 6] = reading
    _engine_run(z, 0, engine, controller)


@numba.njit(cache=True)
def _spring_exchange(z, update, reading, wrench_at, computer, engine, none, arm, spring,
                     plane, peg, peg_v, hand):
    """One exchange with the sensor's spring in the arm's step
    (:meth:`ArmHandStepper.spring_exchange`), after the computer's update if ``update``:
    the planar Jacobian, the loads :meth:`ArmHandStepper.couple` writes, the engine's step
    and the hand's planar pose after it. Returns ``(done, x, z, tilt, off)``."""
    if update:
        _computer_update(z, reading, wrench_at, engine, computer)
    a, th, w, load, radius = arm
    k, c, Kq0, Cq0 = spring
    R, origin = plane
    n = th.shape[0]
    q = np.empty(n)
    qd = np.empty(n)
    for j in range(n):
        q[j] = z[th[j]]
        qd[j] = z[w[j]]
    J = hand_jacobian(a, q)
    # the planar Jacobian's rows: x and z of the wrist point's velocity, the turn about y
    Jp = np.zeros((3, n))
    for j in range(n):
        for i in range(3):
            Jp[0, j] += R[i, 0] * J[i, j]
            Jp[1, j] += R[i, 2] * J[i, j]
            Jp[2, j] += R[i, 1] * J[3 + i, j]
    # the planar force that does not depend on the arm's state (couple's ``constant``)
    constant = np.empty(3)
    for i in range(3):
        Jq = 0.0
        for j in range(n):
            Jq += Jp[i, j] * q[j]
        constant[i] = k[i] * (peg[i] - hand[i] + Jq) + c[i] * peg_v[i]
    # tau = Jp^T constant - (Kq - Kq0) q - (Cq - Cq0) qd, Kq = Jp^T diag(k) Jp (Cq: c)
    for r in range(n):
        pushed = 0.0
        for i in range(3):
            pushed += Jp[i, r] * constant[i]
        stiff = 0.0
        damp = 0.0
        for j in range(n):
            Kq = 0.0
            Cq = 0.0
            for i in range(3):
                Kq += Jp[i, r] * (k[i] * Jp[i, j])
                Cq += Jp[i, r] * (c[i] * Jp[i, j])
            stiff += (Kq - Kq0[r, j]) * q[j]
            damp += (Cq - Cq0[r, j]) * qd[j]
        tau = pushed - stiff - damp
        z[load[r]] = -tau / radius[r]
    done = _engine_run(z, 1, engine, none)
    for j in range(n):
        q[j] = z[th[j]]
    R_hand, p_hand = hand_pose(a, q)
    # planar_pose's sums: the hand's offset and R^T R_hand HAND_IN_PEG^T in the plane
    d = np.zeros(3)
    turn = np.zeros((3, 3))
    for i in range(3):
        for m in range(3):
            d[i] += R[m, i] * (p_hand[m] - origin[m])
            for j in range(3):
                turn[i, j] += R[m, i] * R_hand[m, j]
    Rp = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            for m in range(3):
                Rp[i, j] += turn[i, m] * HAND_IN_PEG[j, m]
    tilt = math.atan2(Rp[0, 2], Rp[2, 2])
    off = max(abs(d[1]), abs(Rp[1, 0]), abs(Rp[1, 2]), abs(Rp[0, 1]), abs(Rp[2, 1]))
    return done, d[0], d[2], tilt, off


def _signature(*args) -> tuple:
    """numba's types of a compiled call's arguments."""
    return tuple(numba.typeof(x) for x in args)


#: Each hand's settled state by (update rate, exchanges), and its spring's step tables by
#: (update rate, exchanges, the spring's k and c): the hand's own lifetime.
_SETTLED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class ArmHandStepper:
    """The arm in the engine, one update of the computer and one exchange at a time.

    Parameters
    ----------
    hand : ArmHand
    update_hz : float
        The computer's update rate (its controller's period).
    exchanges : int
        Exchanges with the contact per update (the engine's step is the update over it).
    spring : tuple of np.ndarray, optional
        The sensor's ``(k, c)`` in the plane (``x``, ``z``, about ``y``; lbf/in and lbf
        in/rad, lbf s/in and lbf in s/rad), carried in the arm's step
        (:meth:`_spring_tables`); None: the held wrench's exchange.

    Raises
    ------
    DesignError
        If the arm does not hold its pose (diverges or still moves after
        :data:`SETTLE_S` with its commands held), or its step cannot carry the spring
        (the engine's scratch too small for the arm, a spring unequal along ``x`` and
        ``z``).
    """

    def __init__(self, hand: ArmHand, update_hz: float, exchanges: int, spring=None):
        self.hand = hand
        m = hand.model
        self.a = np.asarray(hand.packed_arm, float)
        n = len(hand.joints)
        self.h = 1.0 / update_hz / exchanges
        self.exchanges = exchanges
        self.blocks, _ = kernel_arguments(m, self.h)
        self.spring = None
        self.th = np.array([m.index(f"{j}.th") for j in hand.joints])
        self.w = np.array([m.index(f"{j}.th_dot") for j in hand.joints])
        self.load = np.array([m.index(f"{j}.F_load") for j in hand.joints])
        self.radius = np.asarray(hand.load_radius_in, float)
        self.arm = (self.a, self.th, self.w, self.load, self.radius)
        z = m.initial_z()
        for j, name in enumerate(hand.joints):
            z[m.index(f"{name}.th")] = hand.q0[j]
            z[m.index(f"{name}.thc")] = hand.q0[j]
        self.z = z
        ci, cr, mem, io, noise = controller_arrays(m, hand.controller, 1)
        self.ctrl = Controller(CONTROLLER_HAND, ci, cr, mem, io, noise)
        self.wrench_at = wrench_slots(n)
        ni, nr, nm, nio, nn = controller_arrays(m, None, 1)
        self.none = Controller(CONTROLLER_NONE, ni, nr, nm, nio, nn)
        self.recorder = Recorder(0, np.zeros((0, m.nz)), np.zeros(0, dtype=np.int64),
                                 *NO_SIGNALS)
        # run_steps' groups as plain tuples, for the compiled calls: the settle steps
        # these; with a spring they are made again below, on its step tables
        self.engine = self._engine_groups()
        self.computer = tuple(self.ctrl)
        self.no_reading = np.zeros(6)
        self.no_computer = tuple(self.none)
        # The settle is the same for every case of one hand (a sweep's): once per hand;
        # the spring's step tables, made at the settled pose, once per hand and spring
        # (the damper follows the peg's inertia, a case's settings).
        key = (update_hz, exchanges)
        settled = _SETTLED.setdefault(hand, {})
        if key not in settled:
            self._settle(int(round(SETTLE_S / self.h)))
            settled[key] = (self.z.copy(), self.sag_in)
        z_settled, self.sag_in = settled[key]
        self.z[:] = z_settled
        if spring is not None:
            self.spring = tuple(np.asarray(x, float) for x in spring)
            spring_key = (*key, *(x.tobytes() for x in self.spring))
            if spring_key not in settled:
                settled[spring_key] = self._spring_tables(self.spring)
            self.Kq0, self.Cq0, plant = settled[spring_key]
            self.spring_rows = (*self.spring, self.Kq0, self.Cq0)
            self.blocks = self.blocks._replace(plant=plant)
            self.engine = self._engine_groups()
        # The compiled calls loaded here (from numba's cache, a fifth of a second a
        # process), not in the run's first update: the loop's timings are the loop's.
        # Once a process: typing the signature again costs a millisecond a case.
        if not _computer_update.signatures:
            _computer_update.compile(_signature(self.z, np.zeros(6), self.wrench_at,
                                                self.engine, self.computer))
        if spring is not None and not _spring_exchange.signatures:
            plane = (np.eye(3), np.zeros(3))
            _spring_exchange.compile(_signature(
                self.z, True, self.no_reading, self.wrench_at, self.computer, self.engine,
                self.no_computer, self.arm, self.spring_rows, plane, *(np.zeros(3),) * 3))

    def _engine_groups(self) -> tuple:
        """The step and run_steps' groups (the model's blocks, no schedule, no records)
        as plain tuples."""
        return (self.h, *(tuple(b) for b in self.blocks), tuple(NO_SCHEDULE),
                tuple(self.recorder))

    def _spring_tables(self, spring):
        """The sensor's spring and damper in the engine's arm step, at the settled pose:
        their joint stiffness ``Kq0 = Jp^T K Jp`` and damping ``Cq0`` (``Jp`` the hand's
        planar Jacobian there) in the joints' torque rows of a private copy of the arm
        block's parameters, and the step's tables made from those rows with the exact
        part's ``M`` at that pose: the wrist's 590 Hz turn on the sensor is then inside
        the exact part (an explicit step would need 45 RK4 sub-steps an update for it).
        ``Jp`` in the plane at zero tilt: the spring is the same along the plane's ``x``
        and ``z``, so ``Kq0`` and ``Cq0`` are the same at every tilt of the plane about
        ``y`` (a case's start tilt), and :meth:`couple` takes what they miss of the
        exchange's own ``Jp`` as held loads. Returns ``(Kq0, Cq0, plant)``."""
        m = self.hand.model
        n = len(self.th)
        k, c = (np.asarray(x, float) for x in spring)
        if k[0] != k[1] or c[0] != c[1]:
            raise DesignError(f"the sensor's spring must be the same along the plane's x "
                              f"and z (k = {k[0]:g}, {k[1]:g} lbf/in; c = {c[0]:g}, "
                              f"{c[1]:g} lbf s/in): its step tables hold it for every tilt")
        R, _ = self.pose()
        Jp = planar_jacobian(planar_frame(R, 0.0), self.jacobian())
        Kq0 = Jp.T @ (k[:, None] * Jp)
        Cq0 = Jp.T @ (c[:, None] * Jp)
        par = m.phys_par.copy()
        inertia = par[ARM_PAR_HEAD:ARM_PAR_HEAD + n]
        rows = par[ARM_PAR_HEAD + n:ARM_PAR_HEAD + n + n * m.nz].reshape(n, m.nz)
        rows[:, self.th] -= Kq0 / inertia[:, None]
        rows[:, self.w] -= Cq0 / inertia[:, None]
        idx, par = arm_step_tables(m.M[0], m.phys_idx, par, self.h, SPRING_SUBSTEPS,
                                   pose=self.q())
        if not arm_steps_itself(idx, par, self.h):
            raise DesignError("the arm's step cannot carry the wrist sensor's spring "
                              "(the engine's scratch is too small for this arm)")
        return Kq0, Cq0, Plant(m.plant_kind, idx, par)

    def _settle(self, steps: int) -> None:
        """The arm under gravity at its held pose, until it is still: else refused."""
        R0, p0 = hand_pose(self.a, self.q())
        done, _, _ = run_steps(self.z, 0, steps, self.h, *self.blocks, NO_SCHEDULE,
                               self.none, self.recorder, False)
        R1, p1 = hand_pose(self.a, self.q())
        if done < steps:
            raise DesignError(f"the arm's joint servos do not hold the pose "
                              f"{tuple(round(x, 4) for x in self.hand.q0)} rad: the arm "
                              f"diverged {done * self.h:.3g} s into its settle")
        _, p2 = self.advance_free()
        speed = float(np.linalg.norm(p2 - p1)) / self.h
        if not speed < SETTLED_SPEED:
            raise DesignError(f"the arm's joint servos do not hold the pose "
                              f"{tuple(round(x, 4) for x in self.hand.q0)} rad: the hand "
                              f"still moves at {speed:.3g} in/s {SETTLE_S:g} s after the "
                              "start, its commands held (it cannot hold the peg there)")
        self.sag_in = float(np.linalg.norm(p1 - p0))

    def q(self) -> np.ndarray:
        """The joints' angles now, rad."""
        return self.z[self.th].copy()

    def pose(self):
        """The hand's world pose now, ``(R, p)``."""
        return hand_pose(self.a, self.q())

    def jacobian(self) -> np.ndarray:
        """The wrist point's Jacobian now (6, n), world-aligned ``[v; omega]``."""
        return hand_jacobian(self.a, self.q())

    def update(self, reading) -> None:
        """The computer's update: the sensor's six readings (the hand's push on its
        surroundings, hand axes, lbf and lbf in) written to its source, then its words and
        the joints' commands (through the engine's controller, no step)."""
        _computer_update(self.z, np.asarray(reading, float), self.wrench_at, self.engine,
                         self.computer)

    def advance(self, loads=None) -> None:
        """One exchange: the joints' held loads ``F_load`` (:func:`joint_loads`; None:
        those :meth:`couple` wrote), then the engine's step of the arm."""
        if loads is not None:
            self.z[self.load] = loads
        if _engine_run(self.z, 1, self.engine, self.no_computer) < 1:
            raise SimulationDivergedError(_DIVERGED_IN_CONTACT)

    def couple(self, Jp: np.ndarray, constant: np.ndarray) -> None:
        """Before an exchange: the spring's joint torques ``tau = -Jp^T K Jp q - Jp^T C
        Jp qd + Jp^T constant`` (``Jp`` (3, n) the hand's planar Jacobian at the
        exchange's start, ``constant`` the planar force that does not depend on the
        arm's state) as the step's tables carry them: their state terms at the settled
        pose's ``Kq0``, ``Cq0`` (:meth:`_spring_tables`), and the rest as the joints'
        held loads, ``Jp^T constant - (Kq - Kq0) q0 - (Cq - Cq0) qd0`` at the exchange's
        start ``q0``, ``qd0``. What that leaves out over an exchange is ``(Kq - Kq0) (q -
        q0) + (Cq - Cq0) (qd - qd0)``: the Jacobian's change since the settle times the
        motion within the exchange."""
        k, c = self.spring
        q0, qd0 = self.z[self.th], self.z[self.w]
        Kq = Jp.T @ (k[:, None] * Jp)
        Cq = Jp.T @ (c[:, None] * Jp)
        tau = Jp.T @ constant - (Kq - self.Kq0) @ q0 - (Cq - self.Cq0) @ qd0
        self.z[self.load] = -tau / self.radius

    def spring_exchange(self, plane, peg, peg_v, hand, reading=None
                        ) -> tuple[float, float, float, float]:
        """One exchange with the sensor's spring in the arm's step, compiled: what
        :meth:`update` (with ``reading``; None: no update), :func:`planar_jacobian`,
        :meth:`couple` (its ``constant`` the spring's and the damper's pull to the peg,
        ``k (peg - hand + Jp q) + c peg_v``), :meth:`advance`, :meth:`pose` and
        :func:`planar_pose` do, the same sums but for their rounding in the last bit
        (numpy's products go through BLAS). One call for the update and its first
        exchange: each call costs numba's reading of run_steps' arrays, 3 us.

        Parameters
        ----------
        plane : tuple of np.ndarray
            ``(R_plane, origin)`` (:func:`planar_frame`, :func:`planar_pose`).
        peg, peg_v : np.ndarray
            The peg's planar pose ``(x, z, tilt)`` (in, in, rad) and its rate, held over
            the exchange.
        hand : np.ndarray
            The hand's planar pose at the exchange's start.

        Returns
        -------
        tuple of float
            The hand's :func:`planar_pose` after the exchange, ``(x, z, tilt, off)``.
        """
        update = reading is not None
        done, x, z, tilt, off = _spring_exchange(
            self.z, update, np.asarray(reading, float) if update else self.no_reading,
            self.wrench_at, self.computer, self.engine, self.no_computer, self.arm,
            self.spring_rows, plane, peg, peg_v, hand)
        if done < 1:
            raise SimulationDivergedError(_DIVERGED_IN_CONTACT)
        return x, z, tilt, off

    def advance_free(self):
        """One step without a load; returns the hand's world pose after it."""
        self.advance(np.zeros(len(self.th)))
        return self.pose()
