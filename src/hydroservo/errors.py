"""Exceptions that carry what a user needs to fix the input.

Every error raised on bad input, an unstable design or a diverging simulation is a
:class:`HydroservoError`; the CLI turns it into a one-paragraph message and exit code 2,
never a traceback.
"""

from __future__ import annotations

import difflib

__all__ = ["HydroservoError", "ParameterError", "SettingError", "InterfaceError",
           "UnstableDesignError", "DesignError", "SimulationDivergedError", "ResultError",
           "PhysicalRangeError", "LimitError", "VacuousResultError", "did_you_mean"]


class HydroservoError(ValueError):
    """Base class of the errors the CLI reports as a plain message (exit code 2)."""


class ParameterError(HydroservoError):
    """A parameter value is missing, of the wrong unit, out of range or inconsistent.

    Parameters
    ----------
    key : str
        The parameter's name (as in the parameter set or the TOML file).
    value : object
        The offending value, as given.
    rule : str
        The rule it breaks, in words (a range, a unit, an identity).
    source : str, optional
        Where the value came from: ``"file.toml:12"``, ``"--set"``, a built-in set name.
    """

    def __init__(self, key: str, value: object, rule: str, source: str | None = None):
        self.key = key
        self.value = value
        self.rule = rule
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}parameter {key!r} = {value!r}: {rule}")


class SettingError(HydroservoError):
    """An experiment setting (``--set rate=...``) is unknown or out of range."""


class InterfaceError(ParameterError, SettingError):
    """A field of the computer's interface (A/D, D/A, shifts, update rate) is out of range.

    Both a parameter error (the interface is part of the parameter set) and a setting error
    (the digital experiments' knobs it replaced raised that).
    """


class UnstableDesignError(HydroservoError):
    """A closed loop built from the parameters is unstable where stability is required."""


class DesignError(HydroservoError):
    """A gain rule has no answer for these parameters (say which rule and why)."""


class SimulationDivergedError(HydroservoError):
    """A simulation left the physically meaningful range (state blew up or became NaN)."""


class ResultError(HydroservoError):
    """A run ended without the result it promises (a non-finite metric, a null where a
    number is promised, no contact in the window): reported as failed, never as numbers."""


class PhysicalRangeError(ResultError):
    """A run of the nonlinear plant left its physical range (the vane overran a stop; a
    chamber cavitating or passing the supply is physics the plant integrates through and
    measures): reported with what and when, never as numbers."""


class LimitError(HydroservoError):
    """A run or sweep would exceed a stated limit (grid points, trace memory)."""


class VacuousResultError(ResultError, SettingError):
    """A run whose result would answer nothing (a collision that never touches the
    barrier): refused with the fix; a sweep records it as the case's error."""


def did_you_mean(name: str, known) -> str:
    """``"; did you mean 'x'?"`` for the known names closest to a misspelt one, else "".

    Parameters
    ----------
    name : str
    known : iterable of str

    Returns
    -------
    str
    """
    close = difflib.get_close_matches(name, list(known), n=3, cutoff=0.6)
    if not close:
        lowered = {k.lower(): k for k in known}
        close = [lowered[name.lower()]] if name.lower() in lowered else []
    return f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
