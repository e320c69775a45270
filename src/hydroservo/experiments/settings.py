"""Knobs shared by several experiments, and their parsing into typed arguments.

The layer below takes typed arguments only: here a settings dict becomes a force law, a
barrier angle, a scenario.
"""

from __future__ import annotations

import numpy as np

from ..design import rules
from ..errors import SettingError
from ..model.control_laws import FORCE_LAWS, ForceLaw
from ..params import ParameterSet
from ..sim import scenarios
from ..sim.simulate import Scenario, Simulation
from ..units import parse_number
from .registry import OVERRIDDEN_PARAMETERS, Setting

__all__ = ["FINE_TRACE", "MAX_LIST_VALUES", "STEP_AMPLITUDE", "UPDATE_RATES", "ZETA",
           "fine_trace", "approach_scenario", "check_barrier", "check_list",
           "collision_barrier", "designed", "fine_settings", "force_law_from", "name_list",
           "number_list", "pairs", "step_amplitude"]

#: The most values a list setting takes (``update_rates``, ``wF_values_rad_s``, ``runs``):
#: each value is a run, a design or a scan of its own, so the list is the work. Counted
#: before any value is read; a range (``low..high``) has its own count setting.
MAX_LIST_VALUES = 64

#: The PG rule's target damping, a setting of every gross-motion experiment.
ZETA = Setting("zeta", rules.PG_TARGET_ZETA, "", "target dominant damping ratio of the PG "
               "rule", low=rules.PG_ZETA_RANGE[0], high=rules.PG_ZETA_RANGE[1])
#: The position command step of the gross-motion step responses (a step of either sign).
STEP_AMPLITUDE = Setting("amplitude_rad", 1.047, "rad", "position command step", low=-3.2,
                         high=3.2)


def step_amplitude(settings: dict) -> float:
    """The step of :data:`STEP_AMPLITUDE`, refused at 0 (a step response needs a step: the
    response's metrics have nothing to measure, and a zero step once escaped as a
    ``ValueError`` of the metrics)."""
    amp = settings["amplitude_rad"]
    if amp == 0:
        raise SettingError("amplitude_rad = 0: a step response needs a non-zero step")
    return amp


#: The update rates both update-rate scans run over (FEEL's FG, the software loops' gains).
UPDATE_RATES = Setting("update_rates", "100,200,500,1000,2000,5000", "", "update rates, Hz, "
                       "comma-separated", kind="str")


def designed(p: ParameterSet, settings: dict) -> rules.GrossDesign:
    """The rules' TG and PG, or the user's where given with ``--set``."""
    given = set(settings.get(OVERRIDDEN_PARAMETERS, ()))
    return rules.gross_design(p, zeta=settings.get("zeta", rules.PG_TARGET_ZETA),
                              TG=p.TG if "TG" in given else None,
                              PG=p.PG if "PG" in given else None)


def pairs(poles) -> list[list[float]]:
    """Poles as ``[re, im]`` pairs, sorted by real then imaginary part (for JSON)."""
    poles = np.asarray(poles, dtype=complex)
    order = np.lexsort((poles.imag, poles.real))
    return [[float(p.real), float(p.imag)] for p in poles[order]]


def fine_settings(rate=0.25, barrier=0.05, duration=0.5, load=0.0, load_on=0.0,
                  load_off=None, setpoint=0.0, law="linear", dt=1e-4):
    """The settings every fine-motion scenario shares, with per-scenario defaults."""
    return (
        Setting("rate", rate, "rad/s", "commanded rate (thc_rate)", low=-10, high=10),
        Setting("barrier_rad", barrier, "rad", "barrier angle ('none': no barrier)",
                kind="optional_float"),
        Setting("breakaway_lb", None, "lbf", "breakaway load of the barrier ('none': rigid)",
                kind="optional_float", low=0.0),
        Setting("start_in_contact", False, "", "allow a barrier at or behind the sensor at t=0",
                kind="bool"),
        Setting("load_lb", load, "lbf", "external load on the sensor", low=-1e4, high=1e4),
        Setting("load_on_s", load_on, "s", "load applied at", low=0.0),
        Setting("load_off_s", load_off, "s", "load removed at ('none': never)",
                kind="optional_float", low=0.0),
        Setting("force_setpoint_lb", setpoint, "lbf", "force setpoint F_set", low=-1e4,
                high=1e4),
        Setting("force_law", law, "", "force-feedback law", kind="str",
                choices=FORCE_LAWS + (("all",) if law == "all" else ())),
        Setting("force_ref_lb", None, "lbf", "normalising force of the square/sqrt laws "
                "('none': the setpoint, or 10 lbf)", kind="optional_float", low=0.0),
        Setting("force_deadband_lb", 0.0, "lbf", "soft deadband of the force law", low=0.0),
        Setting("force_limit_lb", None, "lbf", "limit of the force law ('none')",
                kind="optional_float", low=0.0),
        Setting("duration_s", duration, "s", "simulated time", low=1e-3, high=100.0),
        Setting("dt_s", dt, "s", "output step (the engine is exact between steps)",
                low=1e-6, high=0.01),
    )


def force_law_from(settings: dict, kind: str | None = None) -> ForceLaw:
    """The force law the settings describe (``kind`` overrides ``force_law``)."""
    ref = settings.get("force_ref_lb")
    if ref is None and settings["force_setpoint_lb"] > 0:
        ref = settings["force_setpoint_lb"]  # normalise the laws at the commanded force
    extra = {} if ref is None else {"ref_lb": ref}  # else ForceLaw's own default
    return ForceLaw(kind or settings["force_law"], deadband_lb=settings["force_deadband_lb"],
                    limit_lb=settings["force_limit_lb"], **extra)


def check_barrier(settings: dict) -> float | None:
    """The barrier angle (None: no barrier); one at or behind the sensor must be asked for."""
    barrier = settings["barrier_rad"]
    if barrier is None:
        return None
    if barrier <= 0 and not settings["start_in_contact"]:
        raise SettingError(
            f"barrier_rad = {barrier}: the barrier is at or inside the sensor at t = 0 "
            "(the arm starts at 0 rad); give a positive angle, or --set start_in_contact=true "
            "to start pressed against it")
    return barrier


def collision_barrier(settings: dict, experiment: str) -> float:
    """The barrier angle of a collision study, rad: there must be a barrier to collide with.

    Raises
    ------
    SettingError
        With ``barrier_rad = none`` (no barrier), and as :func:`check_barrier`.
    """
    if settings["barrier_rad"] is None:
        raise SettingError(f"setting 'barrier_rad' = none: {experiment} studies a collision "
                           "and needs a barrier to collide with; give its angle in rad "
                           "(> 0, e.g. --set barrier_rad=0.05)")
    return check_barrier(settings)


def approach_scenario(p: ParameterSet, settings: dict, law: ForceLaw | None = None
                      ) -> Scenario:
    """:func:`hydroservo.sim.scenarios.approach` with the fine-motion settings."""
    return scenarios.approach(
        p, settings["rate"], check_barrier(settings), settings["duration_s"], settings["dt_s"],
        breakaway_lb=settings["breakaway_lb"], load_lb=settings["load_lb"],
        load_on_s=settings["load_on_s"], load_off_s=settings["load_off_s"],
        force_setpoint_lb=settings["force_setpoint_lb"],
        force_law=law or force_law_from(settings))


def check_list(setting: str, text: str, items, most: int = MAX_LIST_VALUES) -> None:
    """The one rule of a list setting: at most ``most`` values, each given once.

    Parameters
    ----------
    setting : str
        The setting's name, for the message.
    text : str
        The list as given.
    items : sequence
        Its values as read (numbers compared as numbers: ``1000`` and ``1e3`` are one).
    most : int
        The longest list taken (:data:`MAX_LIST_VALUES`).

    Raises
    ------
    SettingError
        Naming the setting: the count and the limit, or the value given twice.
    """
    if len(items) > most:
        raise SettingError(f"setting {setting!r}: {len(items):,} values; a list takes at most "
                           f"{most} (each value is a run of its own)")
    seen: dict = {}
    for k, value in enumerate(items, start=1):
        if value in seen:
            raise SettingError(f"setting {setting!r} = {text!r}: value {k} ({value!r}) repeats "
                               f"value {seen[value]}: give each value once")
        seen[value] = k


def _list_items(text: str, setting: str, most: int) -> list[str]:
    """The comma (or semicolon) separated items of a list setting, counted before they are
    split (a text of a million commas is refused at once)."""
    if not isinstance(text, str):
        raise SettingError(f"setting {setting!r} = {text!r}: must be a comma-separated list")
    count = text.count(",") + text.count(";") + 1
    if count > most:
        raise SettingError(f"setting {setting!r}: {count:,} values; a list takes at most "
                           f"{most} (each value is a run of its own)")
    return [v.strip() for v in text.replace(";", ",").split(",") if v.strip()]


def name_list(text: str, setting: str, most: int = MAX_LIST_VALUES) -> tuple[str, ...]:
    """The names a list setting gives (``"wV,zH"``), by :func:`check_list`'s rule.

    Returns
    -------
    tuple of str
        The names, stripped, in order (empty items dropped).

    Raises
    ------
    SettingError
        More than ``most`` names, or a name given twice.
    """
    names = _list_items(text, setting, most)
    check_list(setting, text, names, most)
    return tuple(names)


def number_list(text: str, setting: str, what: str, unique: bool = False,
                sort: bool = False, n_range: int | None = None, count_setting: str = "n",
                most: int = MAX_LIST_VALUES) -> np.ndarray:
    """The positive numbers a list setting gives: ``"a,b,c"`` or, with ``n_range``, ``"a..b"``.

    Parameters
    ----------
    text : str
        Comma (or semicolon) separated numbers; ``"low..high"`` for ``n_range`` values
        spaced evenly in log (only where ``n_range`` is given).
    setting : str
        The setting's name, for the message.
    what : str
        What the numbers are, with their unit ("update rates in Hz").
    unique, sort : bool
        Sort (a value given twice is refused, :func:`check_list`); sort only.
    n_range : int, optional
        The number of values of a range.
    count_setting : str
        The setting ``n_range`` comes from, for the message.
    most : int
        The longest list taken (:data:`MAX_LIST_VALUES`); a range's count is its own
        setting's.

    Returns
    -------
    np.ndarray

    Raises
    ------
    SettingError
        Naming the setting, the text and what it must be: a value that is not a positive
        number (read by :func:`hydroservo.units.parse_number`), more than ``most`` values,
        or a value given twice.
    """
    rule = f"a comma-separated list of positive {what}" + (
        ", or 'low..high' (log spaced)" if n_range is not None else "")
    is_range = n_range is not None and isinstance(text, str) and ".." in text
    if is_range:
        parts = text.split("..")
        numbers = [parse_number(v) for v in parts] if len(parts) == 2 else [None]
        if any(v is None for v in numbers):
            raise SettingError(f"setting {setting!r} = {text!r}: must be {rule}")
        lo, hi = numbers
        values = np.array([min(lo, hi), max(lo, hi)])
    else:
        items = _list_items(text, setting, most)
        numbers = [parse_number(v) for v in items]
        if any(v is None for v in numbers):
            raise SettingError(f"setting {setting!r} = {text!r}: must be {rule}")
        values = np.array(numbers, dtype=float)
    if values.size == 0 or not np.all(np.isfinite(values)) or np.any(values <= 0):
        raise SettingError(f"setting {setting!r} = {text!r}: must be {rule}")
    if is_range:
        if n_range < 2:
            raise SettingError(f"{count_setting} = {n_range}: a range of {setting!r} "
                               f"({text!r}) needs at least 2 values")
        values = np.geomspace(values[0], values[1], n_range)
    else:
        check_list(setting, text, [float(v) for v in values], most)
    if unique:
        return np.unique(values)
    return np.sort(values) if sort else values


#: The columns of a fine-motion trace and the signals they hold.
FINE_TRACE = {"th_rad": "th", "thc_rad": "thc", "th_dot_rad_s": "th_dot", "force_lb": "F",
              "dP_psi": "dP", "i_mA": "i", "contact": "contact"}


def fine_trace(sim: Simulation) -> dict[str, np.ndarray]:
    """The time trace a fine-motion experiment stores: position, command, rate, force..."""
    return sim.trace(FINE_TRACE)
