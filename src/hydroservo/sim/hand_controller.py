"""The hand-coordinate accommodation as a controller of the engine (``CONTROLLER_HAND``):
the wrist sensor's A/D, FEEL's damper law per hand axis in PDP-9 words
(:func:`hydroservo.computer.accommodation.hand_accommodation_update`), RMRC to joint
commands, one D/A per joint, at the computer's update rate.

The contact force is one scalar the engine already computes, the mode's A/D row of the
coupling (the rig's sensor force in its barrier mode: ``KC (th - thB)``), and the surface's
normal in the hand frame spreads it over the six sensor axes (``wrench = n F``): one rigid
surface at a time, as a collision has. With ``n`` a unit axis, the gain on that axis
``2**(gain_shift - force_shift)`` and the inverse Jacobian ``2**jinv_shift``, every word is
FEEL's and the run is the rig's bit for bit (``tests/sim/test_hand_controller.py``).

The joint's command goes out one of two ways (``command_word``): the rig's D/A
(FEEL's channel 2: SCALCM, the 10-bit converter, ``rad_per_count`` a count), or POPEYE's
own command word, UPCOM itself at ``rad_per_count`` an LSB (the joint servos close on
resolvers, Table 2-1: the command is a word compared with the resolver's, so its
resolution is the resolver's LSB, 0.0035 in at the 36 in reach for 16 bits a turn).

RMRC closed through the arm (``resolver``): at every update the computer reads each
joint's angle as its resolver's word (``round(th / lsb)``, the angle the engine's arm has
now, not the computer's command) and takes the Jacobian there (the engine's own compiled
kinematics, :func:`hydroservo.model.arm_dynamics.hand_jacobian`), inverts it by damped
least squares (:func:`dls_inverse_words`, the rule of
:mod:`hydroservo.design.arm_rmrc`) into the inverse Jacobian's words before the update.
Without it the words in memory are the computer's fixed inverse (a collision at a pose).
The operator's hand rate can be a table, one COMRAT word per hand axis per update
(``profile``: a line's displacement per update); after the table the rate is zero.

The sensor's second source (``wrench``): the six axes' readings written from outside
before each update (``reals``' wrench slots, lbf and lbf in as the hand pushes on its
surroundings), each converted by the same A/D at its own units per count: the computer of
a co-simulation whose contact is elsewhere (the peg in MuJoCo,
:mod:`hydroservo.sim.peg_arm`). With the wrench ``n F`` of a unit axis ``n`` and that
axis's units ``lb_per_count`` the counts are the scalar path's, bit for bit (a test).

Arrays (:class:`~hydroservo.sim.blocks.Controller`): ``ints = [thc_0, n_joints,
read_shift, shftp, adc_bits, delay, gain_shift, jinv_shift, ones_complement_gsm,
command_word, resolver, profile_updates, wrench, thc_1 .. thc_{n-1}, th_0 ..
th_{n-1}]`` (the ``th`` indices with ``resolver`` only) (``ints[0]`` the state the first
D/A writes, as the protocol asks);
``reals = [lb_per_count, rad_per_count, adc_offset_counts, n_0 .. n_5, offset_0 ..
offset_{n-1}, pending_0 .. pending_{n-1}]`` then with ``wrench`` ``[w_0 .. w_5,
units_0 .. units_5]`` (the readings and each axis's units per count), then with
``resolver`` ``[lsb, length_in, eps, l_max, scale_0 .. scale_5, arm ...]`` (each joint's
command is its pose's angle plus the D/A's value; the pending D/A values of the
computation delay after them);
``mem`` the words of :func:`hand_memory`, then with a profile ``[counter, profile]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from ..computer.accommodation import HAND_AXES, hand_accommodation_update
from ..computer.interface import adc_count
from ..computer.pdp9 import SIGN_BIT, da_field_to_count, da_word, scalcm, to_signed
from ..computer.rig_interface import RigInterface
from ..model.arm_dynamics import hand_jacobian, hand_pose

__all__ = ["HAND_INT_HEAD", "HAND_REAL_HEAD", "HandController", "dls_inverse_words",
           "hand_engine_update", "hand_memory", "hand_rows", "wrench_slots"]

#: Entries of ``ints`` before the other joints' D/A states, of ``reals`` before the
#: pending D/A values.
HAND_INT_HEAD = 13
HAND_REAL_HEAD = 3 + HAND_AXES


def wrench_slots(n_joints: int) -> int:
    """Where the wrench source's six readings start in ``reals`` (their units per count
    follow them): after the offsets and the pending D/A values."""
    return HAND_REAL_HEAD + 2 * n_joints


def hand_memory(comrat, gain_words, jinv_words, bias, fedbnd, limitf, dedbnd, limitr,
                limitc, profile=None) -> np.ndarray:
    """The controller's words, packed: COMRAT (6), the gain matrix (36), the inverse
    Jacobian (n x 6), BIAS, FEDBND, LIMITF, DEDBND, LIMITR (6 each), CLIMIT (n), then the
    state: EITEEN (n, zero), UPCOM (n), UPRATE (6); with ``profile`` (K, 6), the
    operator's hand-rate words per update, a counter (zero) and the table."""
    n = np.asarray(jinv_words).shape[0]
    parts = [comrat, np.asarray(gain_words).ravel(), np.asarray(jinv_words).ravel(), bias,
             fedbnd, limitf, dedbnd, limitr, limitc, np.zeros(3 * n + HAND_AXES)]
    if profile is not None:
        parts += [np.zeros(1), np.asarray(profile).ravel()]
    return np.concatenate([np.asarray(p, dtype=np.int64).ravel() for p in parts])


def hand_rows(thc_indices, read_shift: int, shftp: int, adc_bits: int, delay: int,
              gain_shift: int, jinv_shift: int, lb_per_count: float, rad_per_count: float,
              adc_offset_counts: float, normal, offsets=None, ones_complement_gsm: bool = True,
              command_word: bool = False, resolver=None, profile_updates: int = 0,
              wrench_units=None):
    """``(ints, reals)`` of the controller (the module docstring's layout); ``offsets``
    each joint's angle the D/A's value is added to (default zeros); ``command_word``
    the joint's command as UPCOM at ``rad_per_count`` an LSB, not the rig's D/A;
    ``resolver`` the closed RMRC's ``(th_indices, lsb, length_in, eps, l_max, scale,
    arm)`` (``scale`` per hand axis: a hand word in joint words; ``arm`` packed);
    ``profile_updates`` the length of the hand-rate table in memory; ``wrench_units``
    (6,) each axis's units per count of the wrench source (None: the scalar force)."""
    thc = [int(i) for i in thc_indices]
    th = [] if resolver is None else [int(i) for i in resolver[0]]
    ints = np.array([thc[0], len(thc), read_shift, shftp, adc_bits, int(delay), gain_shift,
                     jinv_shift, int(ones_complement_gsm), int(command_word),
                     int(resolver is not None), int(profile_updates),
                     int(wrench_units is not None), *thc[1:], *th], dtype=np.int64)
    tail = [] if resolver is None else [np.asarray(resolver[1:5], float),
                                        np.asarray(resolver[5], float),
                                        np.asarray(resolver[6], float)]
    source = [] if wrench_units is None else [np.zeros(HAND_AXES),
                                              np.asarray(wrench_units, dtype=float)]
    reals = np.concatenate([[lb_per_count, rad_per_count, adc_offset_counts],
                            np.asarray(normal, dtype=float),
                            np.zeros(len(thc)) if offsets is None else offsets,
                            np.zeros(len(thc)), *source, *tail])
    return ints, reals


@numba.njit(cache=True)
def dls_inverse_words(a, q, length_in, eps, l_max, scale, shift, out):
    """The damped least-squares inverse of the hand Jacobian at ``q`` (hand frame) as
    words at ``shift`` into ``out`` (n, 6), each column times ``scale`` (a hand word in
    joint words), saturating to 18 bits; returns the damping used.

    The rule of :func:`hydroservo.design.arm_rmrc.dls_inverse`: ``J_s = S J`` (translation
    rows over ``length_in``), no damping while its smallest singular value is >= ``eps``,
    else ``l_max^2 (1 - (s/eps)^2)``; ``J^# = J_s^T (J_s J_s^T + l^2 I)^-1 S``."""
    R, _ = hand_pose(a, q)
    J = hand_jacobian(a, q)
    n = q.shape[0]
    Js = np.empty((HAND_AXES, n))
    for r in range(3):
        for k in range(n):
            v = 0.0
            w = 0.0
            for c in range(3):
                v += R[c, r] * J[c, k]
                w += R[c, r] * J[3 + c, k]
            Js[r, k] = v / length_in
            Js[3 + r, k] = w
    sv = np.linalg.svd(Js)[1]
    s = sv[sv.shape[0] - 1]
    lam2 = 0.0 if s >= eps else l_max * l_max * (1.0 - (s / eps) ** 2)
    A = Js @ Js.T
    for r in range(HAND_AXES):
        A[r, r] += lam2
    inv = Js.T @ np.linalg.inv(A)
    top = float(SIGN_BIT - 1)
    for k in range(n):
        for c in range(HAND_AXES):
            x = inv[k, c] * (1.0 / length_in if c < 3 else 1.0) * scale[c] * 2.0 ** shift
            x = np.rint(x)
            out[k, c] = int(min(top, max(-top, x)))
    return math.sqrt(lam2)


@numba.njit(cache=True)
def hand_engine_update(ints, reals, mem, noise_lb, force_lb, z):
    """One update: A/D of ``n F`` per axis, the accommodation in words, each joint's D/A
    written into ``z`` (one update late with the computation delay). Returns whether a
    state other than ``ints[0]`` was written (the other joints' commands)."""
    n = int(ints[1])
    read_shift, shftp, bits, delay = ints[2], ints[3], ints[4], ints[5]
    gain_shift, jinv_shift, gsm = ints[6], ints[7], ints[8] != 0
    force = force_lb + noise_lb  # as feel_update adds the noise (no hum on the hand)
    counts = np.empty(HAND_AXES, dtype=np.int64)
    source = HAND_REAL_HEAD + 2 * n
    if ints[12] != 0:  # the wrench written from outside, each axis at its own units
        for a in range(HAND_AXES):
            counts[a] = adc_count(reals[source + a] + reals[3 + a] * noise_lb,
                                  reals[source + HAND_AXES + a], reals[2], bits)
    else:
        for a in range(HAND_AXES):
            counts[a] = adc_count(reals[3 + a] * force, reals[0], reals[2], bits)
    o = 0
    comrat = mem[o:o + HAND_AXES]
    o += HAND_AXES
    gain = mem[o:o + HAND_AXES * HAND_AXES].reshape((HAND_AXES, HAND_AXES))
    o += HAND_AXES * HAND_AXES
    jinv = mem[o:o + n * HAND_AXES].reshape((n, HAND_AXES))
    o += n * HAND_AXES
    bias = mem[o:o + HAND_AXES]
    fedbnd = mem[o + HAND_AXES:o + 2 * HAND_AXES]
    limitf = mem[o + 2 * HAND_AXES:o + 3 * HAND_AXES]
    dedbnd = mem[o + 3 * HAND_AXES:o + 4 * HAND_AXES]
    limitr = mem[o + 4 * HAND_AXES:o + 5 * HAND_AXES]
    o += 5 * HAND_AXES
    limitc = mem[o:o + n]
    eiteen = mem[o + n:o + 2 * n]
    upcom = mem[o + 2 * n:o + 3 * n]
    uprate = mem[o + 3 * n:o + 3 * n + HAND_AXES]
    if ints[10] != 0:  # RMRC closed through the arm: J at the resolvers' angles
        head = source + (2 * HAND_AXES if ints[12] != 0 else 0)
        lsb = reals[head]
        q = np.empty(n)
        for i in range(n):
            q[i] = np.rint(z[ints[HAND_INT_HEAD + n - 1 + i]] / lsb) * lsb
        dls_inverse_words(reals[head + 10:], q, reals[head + 1], reals[head + 2],
                          reals[head + 3], reals[head + 4:head + 10], jinv_shift, jinv)
    K = ints[11]
    if K > 0:  # the operator's hand rate, one row a update, then zero
        c0 = mem.shape[0] - 1 - K * HAND_AXES  # the table ends the memory
        k = mem[c0]
        for ax in range(HAND_AXES):
            comrat[ax] = mem[c0 + 1 + k * HAND_AXES + ax] if k < K else 0
        mem[c0] = k + 1
    hand_accommodation_update(counts, comrat, gain, gain_shift, jinv, jinv_shift, bias,
                              fedbnd, limitf, dedbnd, limitr, eiteen, read_shift, shftp,
                              limitc, upcom, uprate, gsm)
    for i in range(n):
        if ints[9] != 0:  # POPEYE's command word, UPCOM at the resolver's LSB
            value = to_signed(upcom[i]) * reals[1]
        else:  # the D/A as FEEL's channel 2: SCALCM, the channel's field, its signed count
            value = da_field_to_count(da_word(2, scalcm(upcom[i]))) * reals[1]
        target = ints[0] if i == 0 else ints[HAND_INT_HEAD + i - 1]
        offset = reals[HAND_REAL_HEAD + i]
        if offset != 0.0:  # (left out at zero: the rig's command, bit for bit)
            value = offset + value
        if delay > 0:
            written = reals[HAND_REAL_HEAD + n + i]
            reals[HAND_REAL_HEAD + n + i] = value
        else:
            written = value
        z[target] = written
    return n > 1


@dataclass(frozen=True)
class HandController:
    """The hand-coordinate accommodation for :func:`~hydroservo.sim.simulate.simulate`.

    Parameters
    ----------
    interface : RigInterface
        The converters, READ shift, SHFTP, delay and update rate (the rig's computer).
    memory : np.ndarray
        :func:`hand_memory`.
    gain_shift, jinv_shift : int
        The binary points of the gain matrix and the inverse Jacobian.
    normal : sequence of 6 float
        The surface's normal in the hand frame, per A/D count: axis ``a`` counts
        ``normal[a] F / lb_per_count``.
    da_inputs : sequence of str
        Each joint's position-command input, in the inverse Jacobian's row order.
    seed : int
        The sensor noise's seed (``interface.noise_lb``).
    offsets : sequence of float, optional
        Each joint's angle at the pose, rad (the D/A's value is added to it).
    command_word : bool
        The joint's command is UPCOM at ``interface.rad_per_count`` an LSB (POPEYE's
        resolver word), not the rig's 10-bit D/A.
    resolver : tuple, optional
        RMRC closed through the arm: ``(th_inputs, lsb, length_in, eps, l_max, scale,
        arm)``, each joint's angle state (names), the resolver's LSB, the damping rule,
        a hand word in joint words per axis, the packed arm.
    profile_updates : int
        Rows of the hand-rate table ``memory`` ends with (:func:`hand_memory`).
    wrench_units : tuple of 6 float, optional
        The sensor's second source: each axis's units per A/D count (lbf, lbf in) of a
        wrench written into ``reals`` from outside before each update (at
        :func:`wrench_slots`); ``normal`` is then the noise's direction. None: the
        model's scalar force along ``normal``.
    """

    interface: RigInterface
    memory: np.ndarray
    gain_shift: int
    jinv_shift: int
    normal: tuple
    da_inputs: tuple
    seed: int = 0
    offsets: tuple | None = None
    command_word: bool = False
    resolver: tuple | None = None
    profile_updates: int = 0
    wrench_units: tuple | None = None

    @property
    def period_s(self) -> float:
        """The update period, s."""
        return self.interface.period_s

    @property
    def da_input(self) -> str:
        """The first joint's command input (the one ``ints[0]`` names)."""
        return self.da_inputs[0]

    def engine_arrays(self, model, n_steps: int) -> tuple[np.ndarray, ...]:
        """``ctrl_int, ctrl_real, mem, io, noise`` for :func:`run_steps` (one case)."""
        i = self.interface
        ints, reals = hand_rows([model.index(n) for n in self.da_inputs], i.read_shift,
                                i.shftp, i.adc_bits, int(i.delay), self.gain_shift,
                                self.jinv_shift, i.lb_per_count, i.rad_per_count,
                                i.adc_offset_counts, self.normal,
                                None if self.offsets is None else np.asarray(self.offsets),
                                command_word=self.command_word,
                                resolver=None if self.resolver is None else
                                (tuple(model.index(n) for n in self.resolver[0]),
                                 *self.resolver[1:]),
                                profile_updates=self.profile_updates,
                                wrench_units=self.wrench_units)
        sigma = i.noise_lb
        noise = (np.random.default_rng(self.seed).normal(0.0, sigma, n_steps + 1)
                 if sigma > 0 else np.zeros(n_steps + 1))
        return ints, reals, np.array(self.memory, dtype=np.int64), np.zeros(1, np.int64), noise
