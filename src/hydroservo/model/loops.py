"""Loops assembled from the named blocks of :mod:`.plant` and :mod:`.control_laws`.

More in ``docs/loops.md``.
"""

from __future__ import annotations

import functools
import warnings

import numpy as np

from ..errors import SettingError
from ..lazy import lazy_import
from ..params import ParameterSet
from .control_laws import computer_model, position_controller, rate_feedback
from .matrix_cache import LoopMatrices, cached_loop
from .plant import actuator, force_sensor, servovalve

__all__ = ["ct", "drop_states", "connect", "servo_loop", "valve_loop", "fine_loop",
           "rate_loop_open", "position_loop_open", "fg1_loop_open", "fg_loop_open",
           "ENGINE_LOOPS", "loop_matrices"]

# python-control runs only inside functions: imported when first used (a sweep
# reads its loops from the matrix cache and never needs it; docs/sweeps.md).
ct = lazy_import("control")

_SERVO_OUTPUTS = ["th", "th_dot", "dP", "F", "i", "xs", "iv"]


def _blocks(p, contact, TG=None, PG=None, FG1=None):
    return [actuator(p), servovalve(p), rate_feedback(p, TG), force_sensor(p, contact),
            position_controller(p, PG, FG1)]


def drop_states(sys: ct.StateSpace, blocks, inputs, outputs, name: str,
                drop: tuple[str, ...] = ()) -> ct.StateSpace:
    """Rebuild an interconnection with the blocks' own state names (no prefixes).

    ``drop`` removes states that no other state or output depends on (the angle ``th``
    in a pure rate loop); python-control's ``minreal`` would need slycot for this.
    """
    states = [label for block in blocks for label in block.state_labels]
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    keep = [k for k, s in enumerate(states) if s not in drop]
    for k, s in enumerate(states):
        if s in drop and (np.any(A[keep, k] != 0) or np.any(C[:, k] != 0)):
            raise ValueError(f"state {s} cannot be dropped: other signals depend on it")
    return ct.ss(A[np.ix_(keep, keep)], B[keep], C[:, keep], D, inputs=list(inputs),
                 outputs=list(outputs), states=[states[k] for k in keep], name=name)


def connect(blocks, inputs, outputs, name, ignore=(), drop=()):
    """One :func:`control.interconnect` of named blocks, with the blocks' own state names.

    Parameters
    ----------
    blocks : list of control.StateSpace
        Named-signal blocks (:mod:`hydroservo.model.plant`, :mod:`~.control_laws`).
    inputs, outputs : sequence of str
        The loop's external inputs and outputs, by signal name.
    name : str
        The system's name.
    ignore : sequence of str
        Block inputs left unconnected (held at zero).
    drop : sequence of str
        States nothing depends on, removed (:func:`drop_states`).

    Returns
    -------
    control.StateSpace
    """
    with warnings.catch_warnings():
        # Unused outputs (the actuator's dP in a rate loop) are expected, not a mistake.
        warnings.filterwarnings("ignore", message="Unused", category=UserWarning)
        sys = ct.interconnect(blocks, inplist=list(inputs), outlist=list(outputs),
                              ignore_inputs=list(ignore) or None, name=name)
    return drop_states(sys, blocks, inputs, outputs, name, drop)


@functools.lru_cache(maxsize=256)  # parameter sets are frozen; sweeps rebuild the same loops
def servo_loop(p: ParameterSet, contact: bool = False) -> ct.StateSpace:
    """The analog servo with rate and position loops closed, and the force sensor.

    Parameters
    ----------
    p : ParameterSet
    contact : bool
        Whether the sensor is against the barrier (adds the spring ``R KC``).

    Returns
    -------
    control.StateSpace
        Inputs ``thc`` (rad), ``thB`` (rad), ``F_load`` (lbf); outputs
        ``th, th_dot, dP, F, i, xs, iv``; states ``th, th_dot, dP, xs, xs_dot, iv, iL``
        (thesis Figure 3-9, with dP in place of th'').
    """
    return connect(_blocks(p, contact), ["thc", "thB", "F_load"], _SERVO_OUTPUTS, "servo")


@functools.lru_cache(maxsize=256)
def valve_loop(p: ParameterSet, contact: bool = False) -> ct.StateSpace:
    """The plant with no analog loops: the valve current ``i_da`` is an input.

    Two uses: the computer closes the position and rate loops and drives the valve through
    a D/A (FEEL2 with its loops in software, ``docs/feel2.md``), and the thesis's impulse
    test drives the open plant with a test current (``docs/identification.md``). The
    tachometer and its lag are there as instruments: their states ``iL``, ``iv`` are read,
    never fed back, so they change neither use's dynamics.

    Returns
    -------
    control.StateSpace
        Inputs ``i_da`` (mA), ``thB`` (rad), ``F_load`` (lbf); outputs
        ``th, th_dot, dP, F, i, xs, iv``; the states of :func:`servo_loop`.
    """
    driver = ct.ss([], [], [], [[1.0]], inputs="i_da", outputs="i", name="valve_driver")
    blocks = [actuator(p), servovalve(p), rate_feedback(p), force_sensor(p, contact), driver]
    return connect(blocks, ["i_da", "thB", "F_load"], _SERVO_OUTPUTS, "valve")


@functools.lru_cache(maxsize=256)
def fine_loop(p: ParameterSet, contact: bool = True) -> ct.StateSpace:
    """The servo with the computer's force-to-rate integrator (continuous analysis).

    Returns
    -------
    control.StateSpace
        Inputs ``thc_rate`` (rad/s), ``thB`` (rad), ``F_load`` (lbf), ``F_set`` (lbf);
        outputs those of :func:`servo_loop` plus ``thc``, ``iF``; 9 states.
    """
    return connect(_blocks(p, contact) + [computer_model(p)],
                    ["thc_rate", "thB", "F_load", "F_set"], _SERVO_OUTPUTS + ["thc", "iF"],
                    "fine")


def rate_loop_open(p: ParameterSet) -> ct.StateSpace:
    """Open rate loop v -> iv with TG = 1 (position loop open): a root locus in TG.

    i = v - PF dP: load-pressure feedback, if the set has any, stays closed inside. Order
    6: hydraulics (2), servovalve (2), tachometer lag, lead/lag pole; one zero at the lead
    -wD. The angle state, not seen by the rate signal, is removed.
    """
    current = ct.ss([], [], [], [[1.0, -p.PF]], inputs=["v", "dP"], outputs="i",
                    name="valve_current")
    return connect([actuator(p), servovalve(p), rate_feedback(p, TG=1.0), current], ["v"],
                    ["iv"], "rate_loop_open", ignore=["T_ext"], drop=("th",))


def position_loop_open(p: ParameterSet, TG: float | None = None) -> ct.StateSpace:
    """Open position loop e -> th with the rate loop closed at TG and PG = 1.

    i = e - iv - PF dP with e = PG (thc - th): the root locus in PG of the gross-motion
    servo (the analog position controller with its command opened at ``e``).
    """
    blocks = [actuator(p), servovalve(p), rate_feedback(p, TG),
              position_controller(p, PG=0.0, FG1=0.0, extra="e")]
    return connect(blocks, ["e"], ["th"], "position_loop_open",
                    ignore=["T_ext", "thc", "F"])


def fg1_loop_open(p: ParameterSet) -> ct.StateSpace:
    """Open direct force loop in contact (7 states, FG1 = 1, thc = thB = 0).

    The valve current is i = PG (thc - th) - iv - PF dP + u, and the loop is u -> F, so
    that negative feedback u = -FG1 F (the root-locus convention) is the direct path.
    """
    blocks = [actuator(p), servovalve(p), rate_feedback(p), force_sensor(p, True),
              position_controller(p, FG1=0.0, extra="u")]
    return connect(blocks, ["u"], ["F"], "fg1_loop_open", ignore=["thc", "thB", "F_load"])


def fg_loop_open(p: ParameterSet) -> ct.StateSpace:
    """Open force-to-rate loop in contact (9 states, FG = 1): v -> iF with thc' = v.

    Negative feedback v = -FG iF (the root-locus convention) is the computer's law.

    Closing it with gain FG gives the thesis's FG root locus (FG1 at ``p.FG1``).
    """
    integrator = ct.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], inputs="v", outputs="thc",
                       states="thc", name="integrator")
    lag = ct.ss([[-p.wUP]], [[p.wUP]], [[1.0]], [[0.0]], inputs="F", outputs="iF",
                states="iF", name="update_lag")
    return connect(_blocks(p, True) + [lag, integrator], ["v"], ["iF"], "fg_loop_open",
                    ignore=["thB", "F_load"])


#: The loops the engine builds its models from, by name (:func:`loop_matrices`).
ENGINE_LOOPS = {"servo": servo_loop, "valve": valve_loop, "fine": fine_loop}


@functools.lru_cache(maxsize=256)
def loop_matrices(p: ParameterSet, loop: str, *, contact: bool) -> LoopMatrices:
    """The matrices and signal names of :func:`servo_loop`, :func:`valve_loop` or
    :func:`fine_loop`, from the cache on disk when an earlier run built them.

    The engine's models and the static stiffness read these, so a run that only simulates
    (a sweep) never imports python-control once the cache holds its loops
    (:mod:`hydroservo.model.matrix_cache`; ``hydroservo warmup`` fills it for the built-in
    sets).

    Parameters
    ----------
    p : ParameterSet
    loop : {"servo", "valve", "fine"}
    contact : bool
        Whether the sensor is against the barrier (keyword, no default: the loop builders'
        own defaults differ, ``fine_loop`` in contact and the others free).

    Returns
    -------
    LoopMatrices
        Bitwise the matrices of the python-control loop.
    """
    if loop not in ENGINE_LOOPS:
        raise SettingError(f"loop must be one of {', '.join(ENGINE_LOOPS)}, not {loop!r}")
    return cached_loop(p, loop, bool(contact), ENGINE_LOOPS[loop])
