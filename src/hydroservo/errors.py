"""Exceptions that carry what a user needs to fix the input.

Every error raised on bad input, an unstable design or a diverging simulation is a
:class:`HydroservoError`; the CLI turns it into a one-paragraph message and exit code 2,
never a traceback.
"""

from __future__ import annotations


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


class UnstableDesignError(HydroservoError):
    """A closed loop built from the parameters is unstable where stability is required."""


class DesignError(HydroservoError):
    """A gain rule has no answer for these parameters (say which rule and why)."""


class SimulationDivergedError(HydroservoError):
    """A simulation left the physically meaningful range (state blew up or became NaN)."""


class ResultError(HydroservoError):
    """A run ended without the result it promises (a non-finite metric, a null where a
    number is promised, no contact in the window): reported as failed, never as numbers."""


class LimitError(HydroservoError):
    """A run or sweep would exceed a stated limit (grid points, trace memory)."""
