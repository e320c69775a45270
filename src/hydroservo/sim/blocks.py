"""The engine's block protocol: the named groups of arrays :func:`~hydroservo.sim.kernel.run_steps`
steps, and the one registration of each plant and controller kind.

The engine advances ``z' = M z + f(z)`` between held-input steps, with guards. What it is
handed is seven named groups (numba takes a ``namedtuple`` of arrays as one argument and
reads its fields by name at no cost: a field is a struct member known when compiling):

* :class:`LinearPart`: the loop's linear part ``M`` per mode and its exact transitions;
* :class:`Guards`: the mode switches (``hybrid.py`` owns them, the engine locates them);
* :class:`Plant`: the non-linear plant block added to ``M z`` (its ``kind``, the indices
  of its states in ``z`` and its parameters);
* :class:`Coupling`: how the loop closes around the plant beyond ``M``: the analog force
  law's non-linear correction and the rows the computer's A/D reads;
* :class:`Controller`: the digital computer (its ``kind`` and arrays);
* :class:`Schedule`: held inputs written at given steps;
* :class:`Recorder`: what is kept of the run.

A new plant is a module of compiled functions (a right-hand side that adds to ``M z``, its
sub-step rule, its range check, its record) and one branch in each of :func:`add_plant_rhs`,
:func:`plant_substeps`, :func:`plant_violation` and :func:`plant_shown` below, under a new
``PLANT_*`` number. A new controller is a compiled update and one branch in
:func:`controller_update` under a new ``CONTROLLER_*`` number (FEEL, the rig's hot path,
is the one kind the loop writes out itself: measured, the call cost it 1.6 times).
numba compiles the branches of every kind into the loop (it has no closures over
compiled functions that its cache keeps); a kind is one integer comparison a step.
``docs/engine.md`` has the reasoning.
"""

from __future__ import annotations

from collections import namedtuple

import numba

from .arm_nonlinear import (
    arm_servo_rhs,
    arm_servo_shown,
    arm_servo_substeps,
    arm_servo_violation,
)
from .arm_plant import arm_advance, arm_rhs, arm_steps_itself, arm_substeps, arm_violation
from .faults import feel2_engine_update
from .hand_controller import hand_engine_update
from .servo import physical_state, servo_rhs, servo_substeps, servo_violation

__all__ = ["CONTROLLER_FEEL", "CONTROLLER_FEEL2", "CONTROLLER_HAND", "CONTROLLER_NONE",
           "PLANT_ARM", "PLANT_ARM_SERVO", "PLANT_LINEAR", "PLANT_SERVO", "WROTE_STATES",
           "WROTE_UNCHECKED",
           "Controller", "Coupling",
           "Guards", "LinearPart", "Plant", "Recorder", "Schedule", "controller_update",
           "add_plant_rhs", "plant_advance", "plant_shown", "plant_steps_itself", "plant_substeps",
           "plant_violation", "row_dot"]

#: The loop's linear part: ``Estep``, ``Esub`` ``(modes, nz, nz)`` the exact transitions
#: over a step and a sub-step, ``n_sub`` sub-steps a step, ``n_rk`` RK4 sub-steps a step,
#: ``M`` the mode matrices, ``Mb`` and ``S`` the balanced ones and their scale, ``ET`` and
#: ``width`` the step's transitions laid out for the loop's matvec
#: (:func:`~hydroservo.sim.kernel.transposed_transitions`).
LinearPart = namedtuple("LinearPart", ["Estep", "Esub", "n_sub", "n_rk", "M", "Mb", "S", "ET",
                                       "width"])
#: The guards: rows ``G`` ``(modes, k, nz)``, their slope rows ``GM = G M``, the count per
#: mode ``n``, each guard's target mode, the state it clamps (-1: none) and the clamped
#: value; ``code, coef`` the rows' non-zero terms (:func:`~hydroservo.sim.kernel.guard_program`).
Guards = namedtuple("Guards", ["G", "GM", "n", "target", "clamp", "value", "code", "coef"])
#: The non-linear plant block: ``kind`` (a ``PLANT_*`` number), ``idx`` the indices of its
#: states in ``z``, ``par`` its parameters (what its module reads). ``PLANT_LINEAR``: none,
#: ``M z`` is the whole right-hand side.
Plant = namedtuple("Plant", ["kind", "idx", "par"])
#: The coupling beyond ``M``: the force law's correction ``FG (e - phi(e))`` along ``nl_b``
#: with ``e = nl_c . z`` (``law``: kind, its three numbers, FG; FG = 0: none), and the rows
#: the computer's A/D reads per mode, dense ``read_rows`` ``(modes, nz)`` and by their
#: non-zero terms ``read_code, read_coef`` (:func:`~hydroservo.sim.kernel.row_terms`).
Coupling = namedtuple("Coupling", ["nl_b", "nl_c", "law", "read_rows", "read_code",
                                   "read_coef"])
#: Held inputs written at given steps: ``z[index[q]] = value[q]`` at step ``step[q]``.
Schedule = namedtuple("Schedule", ["step", "index", "value"])
#: The digital computer: ``kind`` (a ``CONTROLLER_*`` number), its integer and real rows
#: (``ints[0]``: the state its D/A writes), memory, I/O words and the noise of every update.
Controller = namedtuple("Controller", ["kind", "ints", "reals", "mem", "io", "noise"])
#: What a run keeps: every ``every``-th step (0: none) ``z`` in ``z``, the mode in ``mode``,
#: signal ``s`` (``sig_rows[s, mode] . z``, by its terms ``sig_code, sig_coef``) in
#: ``sig_out[s, case]``, each as far as its length goes.
Recorder = namedtuple("Recorder", ["every", "z", "mode", "sig_rows", "sig_code", "sig_coef",
                                   "sig_out", "case"])

#: Plant kinds: the linear plant (``M z`` alone), the rig's nonlinear servo
#: (:mod:`hydroservo.sim.servo`), the arm's dynamics driven by its joint servos
#: (:mod:`hydroservo.sim.arm_plant`), the arm driven by the rig's nonlinear servo on each
#: joint (:mod:`hydroservo.sim.arm_nonlinear`).
PLANT_LINEAR = 0
PLANT_SERVO = 1
PLANT_ARM = 2
PLANT_ARM_SERVO = 3

#: Controller kinds: none (continuous experiments), FEEL, or FEEL2 with the safety layer and
#: a fault (:mod:`hydroservo.sim.faults`).
CONTROLLER_NONE = 0
CONTROLLER_FEEL = 1
CONTROLLER_FEEL2 = 2
#: The hand-coordinate accommodation (:mod:`hydroservo.sim.hand_controller`): FEEL's law per
#: hand axis, RMRC to every joint's D/A.
CONTROLLER_HAND = 3

#: Flags :func:`controller_update` returns: the update wrote a state or input besides the
#: D/A's (a guard may read it: the engine re-reads the guards), or wrote values the engine
#: has not seen to be finite (the records test them).
WROTE_STATES = 1
WROTE_UNCHECKED = 2


@numba.njit(cache=True, inline="always")
def row_dot(code, coef, p, z):
    """The :func:`~hydroservo.sim.kernel.row_terms` row at offset ``p`` dotted with ``z``,
    over its non-zero terms, and the offset of the row after it."""
    one = numba.uint64(1)
    end = p + one + code[p]
    p += one
    acc = 0.0
    while p < end:
        acc += coef[p] * z[code[p]]
        p += one
    return acc, p


# ----------------------------------------------------------------------------- plants
# Inlined: a call taking the Plant block and calling the plant's own function cost the
# nonlinear servo's RK4 update about a quarter more than the direct call it replaced.

@numba.njit(cache=True, inline="always")
def add_plant_rhs(plant, z, out):
    """Add the plant block's right-hand side to ``out`` (which holds ``M z``)."""
    if plant.kind == PLANT_SERVO:
        servo_rhs(z, plant.idx, plant.par, out)
    elif plant.kind == PLANT_ARM:
        arm_rhs(z, plant.idx, plant.par, out)
    elif plant.kind == PLANT_ARM_SERVO:
        arm_servo_rhs(z, plant.idx, plant.par, out)


@numba.njit(cache=True, inline="always")
def plant_substeps(plant, z, h, n_rk):
    """RK4 sub-steps of a held-input step ``h`` from ``z``: the loop's ``n_rk``, or more by
    the plant's own step rule."""
    if plant.kind == PLANT_SERVO:
        return max(n_rk, servo_substeps(z, plant.idx, plant.par, h))
    if plant.kind == PLANT_ARM:
        return max(n_rk, arm_substeps(z, plant.idx, plant.par, h))
    if plant.kind == PLANT_ARM_SERVO:
        return max(n_rk, arm_servo_substeps(z, plant.idx, plant.par, h))
    return n_rk


@numba.njit(cache=True, inline="always")
def plant_steps_itself(plant, h):
    """Whether the plant block integrates its own held-input step ``h``
    (:func:`plant_advance`) instead of the loop's RK4: the arm with its step's tables."""
    if plant.kind == PLANT_ARM:
        return arm_steps_itself(plant.idx, plant.par, h)
    return False


@numba.njit(cache=True)
def plant_advance(plant, z, work):
    """The plant block's own held-input step (:func:`plant_steps_itself`): the arm's
    (:func:`hydroservo.sim.arm_plant.arm_advance`)."""
    if plant.kind == PLANT_ARM:
        arm_advance(z, plant.idx, plant.par, work)


@numba.njit(cache=True, inline="always")
def plant_violation(plant, z):
    """0 while the plant's state is physical, else its code (the run stops there)."""
    if plant.kind == PLANT_SERVO:
        return servo_violation(z, plant.idx, plant.par)
    if plant.kind == PLANT_ARM:
        return arm_violation(z, plant.idx, plant.par)
    if plant.kind == PLANT_ARM_SERVO:
        return arm_servo_violation(z, plant.idx, plant.par)
    return 0


@numba.njit(cache=True, inline="always")
def plant_shown(plant, z, out):
    """Whether a record shows something other than ``z`` (then written to ``out``): the
    servo's chambers at their floored pressures (the rig's, or each joint's of the arm)."""
    if plant.kind == PLANT_SERVO:
        return physical_state(z, plant.idx, plant.par, out)
    if plant.kind == PLANT_ARM_SERVO:
        return arm_servo_shown(z, plant.idx, plant.par, out)
    return False


# ----------------------------------------------------------------------------- controllers

@numba.njit(cache=True)
def controller_update(controller, coupling, z, mode, k, h, carry):
    """One update of the controller at step ``k``: writes its D/A's input (and whatever
    else it drives) in ``z``; returns :data:`WROTE_STATES` | :data:`WROTE_UNCHECKED` flags.
    ``carry`` is the run's scratch for the controller (zeros at the start).

    Every kind but :data:`CONTROLLER_FEEL`, which :func:`~hydroservo.sim.kernel.run_steps`
    writes out in its body (the rig's hot path: through this function it cost 1.6 times
    the update, ``docs/engine.md``)."""
    if controller.kind == CONTROLLER_FEEL2:
        wrote = feel2_engine_update(controller.mem, controller.io, z, mode, k, k * h,
                                    controller.noise[k], coupling.read_rows, controller.ints,
                                    controller.reals)
        return (WROTE_STATES if wrote else 0) | WROTE_UNCHECKED
    if controller.kind == CONTROLLER_HAND:
        force, _ = row_dot(coupling.read_code, coupling.read_coef,
                           coupling.read_code[mode], z)
        wrote = hand_engine_update(controller.ints, controller.reals, controller.mem,
                                   controller.noise[k], force, z)
        return WROTE_STATES if wrote else 0
    return 0
