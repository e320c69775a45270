"""Safe failure: a hardware watchdog, plausibility checks and a force limit, with stop categories.

Compiled, on the computer's integer words, so that the engine's loop can run it beside FEEL
or FEEL2. The reasoning and the defaults are in ``docs/safety.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from ..errors import ParameterError
from ..validated_fields import check_fields, field_spec
from .interface import DEFAULT_INTERFACE, RigInterface
from .pdp9 import is_negative, lrss, negate, tad, to_signed, to_word

__all__ = ["FAULT_NAMES", "SafetyConfig", "initial_safety_state", "motion_check",
           "safety_update"]

# Faults, in the order the checks run.
FAULT_NONE = 0
FAULT_WATCHDOG = 1
FAULT_NOT_FINITE = 2
FAULT_SATURATED = 3
FAULT_OUT_OF_RANGE = 4
FAULT_STUCK = 5
FAULT_JUMP = 6
FAULT_FORCE_LIMIT = 7
FAULT_FOLLOWING = 8   # the loops in software: position error beyond what contact explains
FAULT_OVERSPEED = 9   # the loops in software: the tachometer beyond the fastest motion
FAULT_NAMES = ("none", "watchdog", "not finite", "saturated", "out of range", "stuck",
               "jump", "force limit", "following error", "overspeed")

#: IEC 60204-1 stop categories.
STOP_0 = 0  # remove power now: null the valve
STOP_1 = 1  # controlled stop (hold the command), then null the valve
STOP_2 = 2  # controlled stop, power kept: hold position

# --- cfg layout (integers) ------------------------------------------------------------------
C_ENABLED = 0
C_WATCHDOG_MISSES = 1
C_LIMIT = 2           # force limit, A/D counts (trips above)
C_RANGE = 3           # sensor range, A/D counts (out of range above)
C_RAIL = 4            # A/D rail magnitude (saturated at or beyond)
C_STUCK_UPDATES = 5
C_STUCK_MOTION = 6    # position-command change (D/A words' UPCOM units) that must move F
C_STUCK_FLOOR = 7     # |F| counts below which an unchanged reading is plausible
C_JUMP = 8            # largest plausible change of F in one update, counts
C_STOP_UPDATES = 9    # category 1: updates of controlled stop before the valve is nulled
C_READ_SHIFT = 10
C_CATEGORY = 11       # one slot per fault code: its category
C_FOLLOW = C_CATEGORY + len(FAULT_NAMES)  # following-error limit, UPCOM units (0: off)
C_SPEED = C_FOLLOW + 1                    # overspeed limit, tach counts (0: off)
CFG_SIZE = C_SPEED + 1

# --- state layout ---------------------------------------------------------------------------
S_FAULT = 0          # first fault (code), 0 while running
S_CATEGORY = 1       # the active stop category (-1 while running)
S_TRIP_UPDATE = 2    # update at which the first fault tripped
S_UPDATE = 3         # updates seen
S_MISSES = 4         # consecutive missed deadlines
S_LAST_WORD = 5      # the D/A word the latch holds (last one written while running)
S_HELD_WORD = 6      # the word held by a stop
S_LAST_FORCE = 7     # last force count read
S_SAME = 8           # updates the force count has been unchanged
S_CMD_AT_SAME = 9    # position word when the force count last changed
S_VALVE_ON = 10      # 1 while the valve is powered
S_STOP_LEFT = 11     # updates of controlled stop left
STATE_SIZE = 12


def initial_safety_state() -> np.ndarray:
    """Running, nothing tripped, the valve powered."""
    s = np.zeros(STATE_SIZE, dtype=np.int64)
    s[S_CATEGORY] = -1
    s[S_TRIP_UPDATE] = -1
    s[S_VALVE_ON] = 1
    s[S_LAST_WORD] = 0o23774  # SCALCM(0) on channel 2: the command at rest
    return s


@numba.njit(cache=True)
def _trip(state, cfg, fault):
    category = cfg[C_CATEGORY + fault]
    if state[S_FAULT] == FAULT_NONE:
        state[S_FAULT] = fault
        state[S_TRIP_UPDATE] = state[S_UPDATE]
        state[S_HELD_WORD] = state[S_LAST_WORD]
    if state[S_CATEGORY] < 0 or category < state[S_CATEGORY]:
        # A more severe category overrides a milder one already acting.
        state[S_CATEGORY] = category
        if category == STOP_1:
            state[S_STOP_LEFT] = cfg[C_STOP_UPDATES]
        elif category == STOP_0:
            state[S_VALVE_ON] = 0


@numba.njit(cache=True)
def _above(mag, limit):
    # mag > limit, as TAD of the negated limit and a sign test (both words non-negative).
    d = tad(mag, negate(limit))
    return d != 0 and not is_negative(d)


@numba.njit(cache=True)
def _mag(w):
    s = to_signed(w)
    return to_word(-s if s < 0 else s)


@numba.njit(cache=True)
def safety_update(state, cfg, ran, adrb, finite, da_word):
    """One update of the safety layer: the watchdog, the checks, the reaction.

    Parameters
    ----------
    state : numpy.ndarray
        :func:`initial_safety_state`, modified in place.
    cfg : numpy.ndarray
        :meth:`SafetyConfig.cfg`.
    ran : bool
        Whether the program met this update's deadline (a stalled or dropped update: False).
    adrb : int
        The force A/D buffer word of this update.
    finite : bool
        Whether the force signal reaching the A/D was a finite number (a broken wire, a
        failed model: False).
    da_word : int
        The position command word the program wrote (ignored when it did not run).

    Returns
    -------
    word : int
        The position command word the servo sees (the D/A latch; held by a stop).
    valve_on : int
        1 while the valve is powered, 0 once nulled.
    """
    state[S_UPDATE] += 1
    if cfg[C_ENABLED] == 0:
        if ran:
            state[S_LAST_WORD] = da_word
        return state[S_LAST_WORD], 1

    # The watchdog: a hardware timer the program restarts at every update it completes.
    if ran:
        state[S_MISSES] = 0
    else:
        state[S_MISSES] += 1
        if state[S_MISSES] >= cfg[C_WATCHDOG_MISSES]:
            _trip(state, cfg, FAULT_WATCHDOG)

    if ran:
        # The program's checks, on the word READ makes of the A/D buffer.
        force = lrss(negate(to_word(adrb)), cfg[C_READ_SHIFT])
        mag = _mag(force)
        fault = FAULT_NONE
        if not finite:
            fault = FAULT_NOT_FINITE
        elif not _above(cfg[C_RAIL], mag):  # at or beyond the rail
            fault = FAULT_SATURATED
        elif _above(mag, cfg[C_RANGE]):
            fault = FAULT_OUT_OF_RANGE
        elif _above(_mag(tad(force, negate(state[S_LAST_FORCE]))), cfg[C_JUMP]) \
                and state[S_UPDATE] > 1:
            fault = FAULT_JUMP
        elif _above(mag, cfg[C_LIMIT]):
            fault = FAULT_FORCE_LIMIT
        if force == state[S_LAST_FORCE]:
            state[S_SAME] += 1
            moved = _mag(tad(da_word & 0o7777, negate(state[S_CMD_AT_SAME] & 0o7777)))
            if (fault == FAULT_NONE and state[S_SAME] >= cfg[C_STUCK_UPDATES]
                    and _above(mag, cfg[C_STUCK_FLOOR]) and not _above(cfg[C_STUCK_MOTION],
                                                                      moved)):
                fault = FAULT_STUCK
        else:
            state[S_SAME] = 0
            state[S_CMD_AT_SAME] = da_word
        state[S_LAST_FORCE] = force
        if fault != FAULT_NONE:
            _trip(state, cfg, fault)
        if state[S_CATEGORY] < 0:
            state[S_LAST_WORD] = da_word

    category = state[S_CATEGORY]
    if category < 0:
        return state[S_LAST_WORD], 1
    if category == STOP_1:
        if state[S_STOP_LEFT] > 0:
            state[S_STOP_LEFT] -= 1
        else:
            state[S_VALVE_ON] = 0
    return state[S_HELD_WORD], state[S_VALVE_ON]


@numba.njit(cache=True)
def motion_check(state, cfg, error, tach):
    """The checks the loops in software make possible, before :func:`safety_update`.

    ``error`` is the position error word ``UPCOM - POS`` and ``tach`` the tachometer word of
    this update (FEEL2's ``ext``). A position error beyond ``cfg[C_FOLLOW]`` means the arm
    is held by more force than the reading shows (a lost reading in contact); a rate beyond
    ``cfg[C_SPEED]`` a motion the program never commands (a valve driven open). Each trips
    its fault; a limit of 0 is off, and so is the whole layer when it is disabled.
    """
    if cfg[C_ENABLED] == 0:
        return
    if cfg[C_FOLLOW] > 0 and _above(_mag(error), cfg[C_FOLLOW]):
        _trip(state, cfg, FAULT_FOLLOWING)
    if cfg[C_SPEED] > 0 and _above(_mag(tach), cfg[C_SPEED]):
        _trip(state, cfg, FAULT_OVERSPEED)


def _f(unit, doc, low=None, high=None, kind="float", **spec):
    """Field metadata (:func:`~hydroservo.validated_fields.field_spec`)."""
    return field_spec(unit, doc, low, high, kind=kind, **spec)


@dataclass(frozen=True)
class SafetyConfig:
    """The protection and its reactions, in physical units.

    Attributes
    ----------
    enabled : bool
        False: everything passes through (the unprotected rig).
    interface : RigInterface
        The A/D (its scale, bits and READ's shift) and the update rate.
    sensor_rating_lb : float
        The force sensor's full scale, lbf (the thesis: 110).
    limit_fraction : float
        The force limit as a share of the rating (below 1: it trips below the rating).
    watchdog_misses : int
        Consecutive missed update deadlines that trip the watchdog.
    stuck_s, stuck_motion_rad, stuck_floor_lb : float
        A reading unchanged for ``stuck_s`` while the command moved ``stuck_motion_rad`` and
        the force is above ``stuck_floor_lb`` is stuck.
    jump_lb : float
        The largest plausible change of the force reading in one update, lbf.
    stop_s : float
        Category 1: controlled stop before the valve is nulled, s.
    following_error_rad : float
        With the loops in software: the largest position error, rad (0: not checked).
    overspeed_rad_s : float
        With the loops in software: the largest rate the tachometer may read, rad/s (0: not
        checked).
    tach_rad_s_per_count : float
        The tachometer A/D's scale, rad/s per count (FEEL2's interface sets it).
    categories : dict
        Fault name to stop category (0, 1 or 2).
    """

    enabled: bool = True
    interface: RigInterface = DEFAULT_INTERFACE
    sensor_rating_lb: float = field(default=110.0, metadata=_f("lbf", "sensor rating", 1e-9))
    limit_fraction: float = field(default=0.8, metadata=_f(
        "", "force limit / rating: the limit trips below the rating", 1e-9, 1.0,
        high_open=True))
    watchdog_misses: int = field(default=3, metadata=_f("", "missed deadlines", 1, 10**6,
                                                        "int"))
    stuck_s: float = field(default=0.05, metadata=_f("s", "stuck reading window", 0.0))
    stuck_motion_rad: float = field(default=0.005, metadata=_f("rad", "command motion", 0.0))
    stuck_floor_lb: float = field(default=2.0, metadata=_f("lbf", "stuck force floor", 0.0))
    jump_lb: float = field(default=2.0, metadata=_f("lbf", "largest step per update", 1e-9))
    stop_s: float = field(default=0.1, metadata=_f("s", "controlled stop", 0.0))
    following_error_rad: float = field(default=0.0, metadata=_f("rad", "following error",
                                                                0.0))
    overspeed_rad_s: float = field(default=0.0, metadata=_f("rad/s", "overspeed", 0.0))
    tach_rad_s_per_count: float = field(default=0.0027, metadata=_f(
        "rad/s", "tach A/D scale", 1e-12))
    categories: dict = field(default_factory=lambda: {
        "watchdog": STOP_0, "not finite": STOP_1, "saturated": STOP_1,
        "out of range": STOP_1, "stuck": STOP_1, "jump": STOP_1, "force limit": STOP_1})

    def __post_init__(self):
        check_fields(self)
        for name, cat in self.categories.items():
            if name not in FAULT_NAMES[1:]:
                raise ParameterError("categories", name,
                                     f"is not a fault; the faults are {', '.join(FAULT_NAMES[1:])}")
            if cat not in (STOP_0, STOP_1, STOP_2):
                raise ParameterError(f"categories[{name!r}]", cat,
                                     "must be a stop category 0, 1 or 2")
        if self.categories.get("watchdog", STOP_0) == STOP_1:
            raise ParameterError("categories['watchdog']", 1,
                                 "a controlled stop needs the computer, which the watchdog "
                                 "found stopped: use 0 (null the valve) or 2 (hold)")

    def counts(self, lb: float) -> int:
        """A force as whole A/D counts (rounded down: a limit trips above it)."""
        return int(math.floor(lb / self.interface.lb_per_count))

    def cfg(self) -> np.ndarray:
        """The integer constants :func:`safety_update` takes."""
        i = self.interface
        rail = 2 ** (i.adc_bits - 1) - 1
        limit = self.counts(self.limit_fraction * self.sensor_rating_lb)
        rng = self.counts(self.sensor_rating_lb)
        cfg = np.zeros(CFG_SIZE, dtype=np.int64)
        cfg[C_ENABLED] = int(self.enabled)
        cfg[C_WATCHDOG_MISSES] = self.watchdog_misses
        cfg[C_LIMIT] = min(limit, rail - 1)
        cfg[C_RANGE] = min(rng, rail - 1)
        cfg[C_RAIL] = rail
        cfg[C_STUCK_UPDATES] = max(1, round(self.stuck_s * i.update_hz))
        cfg[C_STUCK_MOTION] = max(1, round(self.stuck_motion_rad / i.rad_per_upcom))
        cfg[C_STUCK_FLOOR] = self.counts(self.stuck_floor_lb)
        cfg[C_JUMP] = max(1, self.counts(self.jump_lb))
        cfg[C_STOP_UPDATES] = round(self.stop_s * i.update_hz)
        cfg[C_READ_SHIFT] = i.read_shift
        cfg[C_FOLLOW] = (max(1, math.floor(self.following_error_rad / i.rad_per_upcom))
                         if self.following_error_rad > 0 else 0)
        cfg[C_SPEED] = (max(1, math.floor(self.overspeed_rad_s / self.tach_rad_s_per_count))
                        if self.overspeed_rad_s > 0 else 0)
        cats = {n: STOP_1 for n in FAULT_NAMES[1:]}
        cats["watchdog"] = STOP_0
        cats.update(self.categories)
        for code, name in enumerate(FAULT_NAMES):
            if code:
                cfg[C_CATEGORY + code] = cats[name]
        return cfg

    @property
    def limit_lb(self) -> float:
        """The force at which the limit trips (the first count above it), lbf."""
        return (int(self.cfg()[C_LIMIT]) + 1) * self.interface.lb_per_count
