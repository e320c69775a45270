"""A measured time record read for identification: its columns checked (time first, evenly
spaced; a signal and its unit in each name) and its inputs and outputs in internal units,
with the engine's loop its inputs drive.

More in ``docs/identification.md``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import LimitError, ParameterError, did_you_mean
from ..files import read_trace
from ..units import parse_quantity

__all__ = ["INPUT_SIGNALS", "MAX_RECORD_SAMPLES", "Record", "SIGNAL_ALIASES", "SIGNAL_UNITS",
           "column_error", "column_signal", "read_record", "record_from_columns", "unit_factor"]

#: The internal unit of every signal a record column may hold.
SIGNAL_UNITS = {
    "th": "rad", "th_dot": "rad/s", "dP": "psi", "F": "lbf", "i": "mA", "xs": "mA",
    "xs_dot": "mA/s", "iv": "mA", "iL": "rad/s", "thc": "rad", "F_load": "lbf",
}
#: The longest record a fit reads, samples: every trial point of the fit simulates all of
#: it (a million samples of three outputs is 24 MB a case, and a fit runs hundreds).
MAX_RECORD_SAMPLES = 1_000_000
#: Other names a column may use for a signal (the project's own trace columns).
SIGNAL_ALIASES = {"force": "F", "thdot": "th_dot", "tach": "iL", "pressure": "dP"}
#: Where an input enters, by the signal its column names: (loop, model input).
#: A position command drives the gross loops closed with the set's gains, a valve current
#: the open plant, a force loads the sensor (in whichever loop the other inputs ask for).
INPUT_SIGNALS = {"thc": ("servo", "thc"), "i": ("valve", "i_da"), "F": (None, "F_load"),
                 "F_load": (None, "F_load")}


@dataclass(frozen=True)
class Record:
    """A time record read for identification, in internal units.

    Attributes
    ----------
    t : np.ndarray
        Time from the first sample, s (uniform steps of ``dt``).
    dt : float
    inputs : dict of str to np.ndarray
        Model input (``thc``, ``i_da``, ``F_load``) -> held values.
    outputs : dict of str to np.ndarray
        Signal -> measured values.
    columns : dict of str to str
        Signal or input -> the record's column name.
    factors : dict of str to float
        Signal or input -> internal units per column unit.
    loop : str
        The engine's loop the inputs drive (``"servo"`` or ``"valve"``).
    source : str
        Where the record came from, for messages.
    """

    t: np.ndarray
    dt: float
    inputs: dict[str, np.ndarray]
    outputs: dict[str, np.ndarray]
    columns: dict[str, str]
    factors: dict[str, float]
    loop: str
    source: str = "record"

    @property
    def n_samples(self) -> int:
        return len(self.t)


def column_error(column: str, value: object, rule: str, source: str) -> ParameterError:
    """A :class:`~hydroservo.errors.ParameterError` whose message names a record's column."""
    exc = ParameterError(column, value, rule, source)
    exc.args = (f"{source}: column {column!r}: {rule}",)
    return exc


def column_signal(column: str, source: str = "record") -> tuple[str, float]:
    """The signal a column holds and the factor from its unit to the internal one.

    The name is the signal (or an alias: ``force``, ``tach``), ``_``, then the unit:
    ``th_rad``, ``dP_psi``, ``F_lb``, ``tach_rad_s`` (``_s`` last: per second, as the
    project's columns write it), ``dP_MPa``, ``th_deg``.

    Raises
    ------
    ParameterError
        Naming the column: no known signal, no unit, or a unit that does not convert.
    """
    names = sorted([*SIGNAL_UNITS, *SIGNAL_ALIASES], key=len, reverse=True)
    for name in names:
        if column.startswith(name + "_") or column == name:
            signal = SIGNAL_ALIASES.get(name, name)
            unit_text = column[len(name) + 1:]
            break
    else:
        raise column_error(column, column, "a record column names a signal ("
                             f"{', '.join([*SIGNAL_UNITS, *SIGNAL_ALIASES])}) and its unit, "
                             "e.g. th_rad, dP_psi", source)
    if not unit_text:
        raise column_error(column, column, f"the column has no unit in its name (e.g. "
                             f"{name}_{SIGNAL_UNITS[signal].replace('/', '_')})", source)
    return signal, unit_factor(column, signal, unit_text, source)


def unit_factor(column: str, signal: str, unit_text: str, source: str) -> float:
    """Internal units of ``signal`` per unit of ``unit_text`` (``rad_s``, ``lb``, ``MPa``)."""
    tokens = unit_text.split("_")
    unit = ""
    divide = False
    for k, token in enumerate(tokens):
        token = {"lb": "lbf", "in": "inch"}.get(token, token)
        if token == "per":
            divide = True
            continue
        if k and token == "s" and not divide:
            divide = True  # rad_s: radian per second, as the project writes rates
        unit = token if not unit else f"{unit}{'/' if divide else '*'}{token}"
        divide = False
    try:
        return parse_quantity(f"1 {unit}", SIGNAL_UNITS[signal], column, source)
    except ParameterError as exc:
        raise column_error(column, unit_text, f"the unit in the column's name does not "
                             f"convert to {SIGNAL_UNITS[signal]} ({exc.rule})", source
                             ) from None


def record_from_columns(columns: Mapping[str, Sequence[float]], inputs: Sequence[str],
                        outputs: Sequence[str], source: str = "record") -> Record:
    """Check a record's columns and read the inputs and outputs named.

    Parameters
    ----------
    columns : mapping of str to array_like
        Column name -> values; the first is time ``t_s``.
    inputs : sequence of str
        Input column names (``thc_rad``, ``i_mA``, ``F_lb``).
    outputs : sequence of str
        Measured output column names (``th_rad``, ``dP_psi``).
    source : str
        The record's name, for messages.

    Returns
    -------
    Record

    Raises
    ------
    LimitError
        A record longer than :data:`MAX_RECORD_SAMPLES`.
    ParameterError
        Naming the column (and the row): no ``t_s`` first, missing, non-finite, unsorted
        or unevenly spaced times, a column not in the record, a unit that does not
        convert, an input that enters nowhere, a non-finite value.
    """
    names = list(columns)
    if not names or names[0] != "t_s":
        raise column_error("t_s", names[0] if names else None,
                             "the record's first column must be the time t_s", source)
    if len(columns["t_s"]) > MAX_RECORD_SAMPLES:
        raise LimitError(f"{source}: {len(columns['t_s']):,} samples; a record holds at most "
                         f"{MAX_RECORD_SAMPLES:,} (every trial of the fit simulates all of "
                         "it): resample it, or cut it to the part that moves")
    t = np.asarray(columns["t_s"], dtype=float)
    if t.size < 2:
        raise column_error("t_s", t.size, "a record needs at least two samples", source)
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise column_error("t_s", t[bad[0]], f"time is missing or not finite at row "
                             f"{bad[0] + 1}", source)
    steps = np.diff(t)
    if np.any(steps <= 0):
        row = int(np.flatnonzero(steps <= 0)[0]) + 2
        raise column_error("t_s", t[row - 1], f"times must increase strictly: row {row} "
                             f"does not come after row {row - 1}", source)
    dt = float((t[-1] - t[0]) / (t.size - 1))
    if np.max(np.abs(steps - dt)) > 1e-6 * dt:
        row = int(np.argmax(np.abs(steps - dt))) + 2
        raise column_error("t_s", t[row - 1], f"the samples must be evenly spaced "
                             f"(dt = {dt:.6g} s): row {row} is off the grid", source)
    if not inputs:
        raise column_error("input", "", "name at least one input column", source)
    if not outputs:
        raise column_error("output", "", "name at least one output column", source)

    def values(column):
        if column not in columns:
            raise column_error(column, None, f"no such column in the record"
                                 f"{did_you_mean(column, names)} (columns: "
                                 f"{', '.join(names)})", source)
        v = np.asarray(columns[column], dtype=float)
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            raise column_error(column, v[bad[0]], f"missing or not finite at row "
                                 f"{bad[0] + 1}", source)
        return v

    loops, ins, outs, cols, factors = set(), {}, {}, {}, {}
    for column in inputs:
        signal, factor = column_signal(column, source)
        if signal not in INPUT_SIGNALS:
            raise column_error(column, column, "not an input: a record's input is a "
                                 "position command (thc_...), a valve current (i_...) or a "
                                 "force on the sensor (F_...)", source)
        loop, name = INPUT_SIGNALS[signal]
        if name in ins:
            raise column_error(column, column, f"a second column for input {name}", source)
        loops.discard(None)
        if loop is not None:
            loops.add(loop)
        ins[name], cols[name], factors[name] = values(column) * factor, column, factor
    if len(loops) > 1:
        raise column_error(",".join(inputs), "", "a position command drives the closed "
                             "loops and a valve current the open plant: give one of them",
                             source)
    loop = loops.pop() if loops else "servo"
    for column in outputs:
        signal, factor = column_signal(column, source)
        if signal in ins or signal == "F_load" or (signal == "thc" and loop == "valve"):
            raise column_error(column, column, "an input of this record cannot be one of "
                                 "its outputs", source)
        if signal in outs:
            raise column_error(column, column, f"a second column for output {signal}",
                                 source)
        outs[signal], cols[signal], factors[signal] = values(column) * factor, column, factor
    return Record(t - t[0], dt, ins, outs, cols, factors, loop, source)


def read_record(path, inputs: Sequence[str], outputs: Sequence[str]) -> Record:
    """:func:`record_from_columns` of a CSV or Parquet trace file."""
    return record_from_columns(read_trace(path), inputs, outputs, source=str(path))
