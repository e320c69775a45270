"""Units at the input boundary: the one parser of a user's value.

hydroservo computes in the thesis's own unit system (inch, pound-force, second,
milliampere, radian, psi). Every value a user gives (``--set``, ``--grid``, a TOML file) is
read here, once, by :func:`parse_value`: a number, or a number and a unit, and nothing
else (no arithmetic, no lists, no names), checked against its dimension and range.
Everything inside the package is plain floats in the internal units. Why the parser is
stricter than pint's: ``docs/units.md``.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Sequence
from typing import TYPE_CHECKING

from .errors import ParameterError
from .validated_fields import range_text

if TYPE_CHECKING:
    import pint

__all__ = ["MAX_TEXT", "parse_number", "parse_quantity", "parse_value", "check_range",
           "registry"]

#: Longest text read as a value (a number and a unit fit in far less).
MAX_TEXT = 100
#: Largest exponent a unit may carry (``inch**3``); pint would evaluate any power.
MAX_UNIT_POWER = 4

_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_UNIT_TOKEN = re.compile(r"\s*(\*\*|\^|\*|/|\(|\)|[A-Za-zµμΩ°%][A-Za-z0-9_]*|[+-]?[0-9]+|\S)")
_NONE = ("none", "off")
_TRUE = ("true", "yes", "on", "1")
_FALSE = ("false", "no", "off", "0")


@functools.cache
def registry() -> pint.UnitRegistry:
    """The package's pint registry (built once; pint registries are costly)."""
    # pint is imported here, when a value first carries a unit: its import costs about as
    # much as a command's whole start-up, and most values are bare numbers.
    import pint

    ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    # The thesis counts the program cycle in "updates per second": an update is one cycle
    # (a turn), so "200 update/s" is 200 Hz, as a cycle per second is.
    ureg.define("update = 1 * turn = upd")
    return ureg


def parse_number(text: str) -> float | None:
    """The number a text is, or None: digits, a point, an exponent; nothing else.

    ``float()`` would also take ``"nan"``, ``"infinity"`` and ``"1_000"``; this does not.

    Parameters
    ----------
    text : str

    Returns
    -------
    float or None
        None if the text is not exactly a decimal number (it may still be infinite when
        the exponent is too large: ``"1e999"``).
    """
    text = text.strip()
    if len(text) > MAX_TEXT or not _NUMBER.fullmatch(text):
        return None
    return float(text)


def _check_unit_text(text: str) -> str | None:
    """Why a unit text is refused before pint reads it (None: it is a plain unit).

    Names, ``*``, ``/``, parentheses and small integer powers (``**3``, ``^-1``) only, so
    that pint's parser never evaluates arithmetic (``m**9**9``) or a number in the unit.
    """
    tokens = _UNIT_TOKEN.findall(text)
    previous = None
    for i, token in enumerate(tokens):
        if previous in ("**", "^"):
            if not re.fullmatch(r"[+-]?[0-9]+", token) or abs(int(token)) > MAX_UNIT_POWER:
                return f"a unit's power must be a whole number up to {MAX_UNIT_POWER}"
        elif re.fullmatch(r"[+-]?[0-9]+", token):
            if not (token == "1" and i + 1 < len(tokens) and tokens[i + 1] == "/"):
                return "a number inside the unit (no arithmetic: give one number and a unit)"
        elif token in ("**", "^") and (previous is None or previous in ("*", "/", "(")):
            return "a power without a unit"
        elif token in ("*", "/") and previous in (None, "*", "/", "**", "^", "("):
            return "an operator without a unit before it (no arithmetic)"
        elif not re.fullmatch(r"\*\*|\^|\*|/|\(|\)|[A-Za-zµμΩ°%][A-Za-z0-9_]*", token):
            return f"{token!r} is not part of a unit"
        previous = token
    if previous in ("*", "/", "**", "^"):
        return "the unit ends with an operator"
    return None


def _root_powers(units) -> tuple[float, float]:
    """(angle power, hertz power) of a pint unit.

    pint takes the radian as dimensionless; here an angle is a dimension of its own: each
    unit whose root is a radian (degree, turn, rpm) counts, and each hertz counts as a
    cycle (one turn) per second.
    """
    ureg = registry()
    angle = hertz = 0.0
    for name, power in units._units.items():
        root = ureg.get_root_units(name)[1]
        angle += power * root._units.get("radian", 0.0)
        if any(r == "hertz" for _, r, _ in ureg.parse_unit_name(name)):
            hertz += power
    return angle + hertz, hertz


def _target(unit: str):
    return _target_cached(unit or "dimensionless")


@functools.cache
def _target_cached(unit: str):
    ureg = registry()
    units = ureg.parse_units(unit)
    return units, _root_powers(units)


def parse_quantity(value: object, unit: str, key: str, source: str | None = None) -> float:
    """A number, or a number with a unit, in the internal unit ``unit``.

    Parameters
    ----------
    value : float, int or str
        A bare number (taken in the internal unit) or a string: a decimal number alone
        (the internal unit) or followed by a unit (``"1200 psi"``, ``"8.3 MPa"``,
        ``"80 Hz"``). No arithmetic, no lists, no names.
    unit : str
        The internal unit, in pint syntax (``"psi"``, ``"inch**3/(mA*s)"``, ``""``).
    key, source : str
        Used in the error message only.

    Returns
    -------
    float
        The value in the internal unit; always finite.

    Raises
    ------
    ParameterError
        If the value is not a number with a unit, not finite, or its dimension (an angle
        counted as a dimension of its own, a hertz as a cycle per second) differs from
        ``unit``'s.

    Examples
    --------
    >>> parse_quantity("0.0002 MHz", "Hz", "update_hz")
    200.0
    >>> round(parse_quantity("80 Hz", "rad/s", "wV"), 3)
    502.655
    """
    target_text = unit or "dimensionless"
    if isinstance(value, bool):
        raise ParameterError(key, value, f"expected a number in {target_text}, got a boolean",
                             source)
    if isinstance(value, int):
        number = float(value) if abs(value) < 2**1023 else math.inf
        return _finite(number, value, key, source)
    if isinstance(value, float):
        return _finite(value, value, key, source)
    if not isinstance(value, str):
        raise ParameterError(key, value, f"expected a number, or a number and a unit, in "
                             f"{target_text}; got a {type(value).__name__}", source)
    text = value.strip()
    if len(text) > MAX_TEXT:
        raise ParameterError(key, value, f"longer than {MAX_TEXT} characters: expected a "
                             f"number, or a number and a unit, in {target_text}", source)
    if any(c.isspace() and c not in " \t" for c in text):
        # A non-breaking or other non-ASCII space, or a line break, would reach pint's parser
        # as a separator it reads its own way: refuse it rather than guess.
        raise ParameterError(key, value, "holds a line break or a non-ASCII space: write the "
                             f"number and its unit ({target_text}) with plain spaces", source)
    match = _NUMBER.match(text)
    if match is None:
        lowered = text.lower()
        what = ("not a finite number" if lowered.lstrip("+-") in ("nan", "inf", "infinity")
                else "not a number")
        raise ParameterError(key, value, f"{what}: expected a number, or a number and a "
                             f"unit, in {target_text} (no arithmetic, lists or names)", source)
    number = _finite(float(match.group()), value, key, source)
    unit_text = text[match.end():].strip()
    if not unit_text:
        return number
    why = _check_unit_text(unit_text)
    if why is not None:
        raise ParameterError(key, value, f"{why}; expected a number, or a number and a unit, "
                             f"in {target_text}", source)
    ureg = registry()
    try:
        given = ureg.parse_units(unit_text)
    except Exception as exc:  # pint raises several unrelated types on bad unit names
        raise ParameterError(key, value, f"unknown unit {unit_text!r} ({exc})", source
                             ) from None
    target, (target_angle, target_hertz) = _target(unit)
    angle, hertz = _root_powers(given)
    if angle != target_angle or given.dimensionality != target.dimensionality:
        hint = ""
        if angle != target_angle:
            hint = (" (an angle is a dimension of its own here: a hertz is a cycle per "
                    "second, a degree an angle)")
        raise ParameterError(key, value, f"unit {given:~} does not convert to "
                             f"{target_text}{hint}", source)
    # pint takes the radian as dimensionless, so 80 Hz would become 80 rad/s: count a hertz
    # as one cycle (2 pi rad) per second wherever the given and the internal units differ
    # in their hertz (never between Hz and kHz, never from Hz to Hz).
    factor = float(ureg.Quantity(1.0, given).to(target).magnitude)
    with_cycles = number * factor * (2.0 * math.pi) ** (hertz - target_hertz)
    return _finite(with_cycles, value, key, source)


def _finite(number: float, raw: object, key: str, source: str | None) -> float:
    if not math.isfinite(number):
        raise ParameterError(key, raw, "not a finite number (NaN and infinities, and "
                             "magnitudes beyond 1.8e308, are refused)", source)
    return number


def check_range(key: str, value: float, low: float | None, high: float | None,
                source: str | None = None, low_open: bool = False, doc: str = "",
                unit: str = "") -> None:
    """Refuse a value outside ``[low, high]`` (``(low, high]`` with ``low_open``).

    Raises
    ------
    ParameterError
        Stating the range, with the unit and ``doc`` (what the value is).
    """
    below = low is not None and (value <= low if low_open else value < low)
    above = high is not None and value > high
    if below or above:
        raise ParameterError(key, value, f"must be {range_text(low, high, low_open, unit=unit)}"
                             + (f" ({doc})" if doc else ""), source)


def parse_value(value: object, unit: str, key: str, source: str | None = None, *,
                kind: str = "float", low: float | None = None, high: float | None = None,
                low_open: bool = False, optional: bool = False,
                choices: Sequence | None = None, doc: str = "") -> object:
    """The one reading of a user's value: ``--set``, ``--grid`` and parameter files.

    Parameters
    ----------
    value : object
        A string from the command line or a file, or a number, bool or None.
    unit : str
        The internal unit (``""`` for none).
    key, source : str
        For the message: the name, and where the value came from.
    kind : {"float", "int", "bool", "str"}
        What the value is. ``"int"`` takes a whole number (``"12"``, ``12.0``), never a
        unit; ``"bool"`` takes true/false, yes/no, on/off, 1/0.
    low, high, low_open : optional
        The physical range (inclusive; ``low_open`` makes the low end exclusive), checked
        before any integer conversion.
    optional : bool
        ``"none"``/``"off"`` (or None) gives None.
    choices : sequence, optional
        The allowed values of a string.
    doc : str
        What the value is, for the message.

    Returns
    -------
    float, int, bool, str or None

    Raises
    ------
    ParameterError
        Naming the key, the value, the rule and the source.
    """
    text = value.strip() if isinstance(value, str) else None
    if optional and (value is None or (text is not None and text.lower() in _NONE)):
        return None
    if kind == "str":
        if text is None:
            raise ParameterError(key, value, "must be a string", source)
        if choices is not None and text not in choices:
            raise ParameterError(key, value, f"must be one of {', '.join(map(str, choices))}",
                                 source)
        return text
    if kind == "bool":
        if isinstance(value, bool) or type(value).__name__ == "bool_":
            return bool(value)
        if text is not None and text.lower() in _TRUE + _FALSE:
            return text.lower() in _TRUE
        raise ParameterError(key, value, "must be true or false (also yes/no, on/off, 1/0)",
                             source)
    if kind == "int":
        if isinstance(value, bool):
            raise ParameterError(key, value, "must be a whole number, not a boolean", source)
        number = (parse_number(text) if text is not None else
                  float(value) if isinstance(value, int) and abs(value) < 2**1023 else
                  value if isinstance(value, float) else None)
        if number is None or not math.isfinite(number) or not float(number).is_integer():
            raise ParameterError(key, value, "must be a whole number"
                                 + (f", {range_text(low, high)}" if low is not None
                                    or high is not None else ""), source)
        check_range(key, number, low, high, source, low_open, doc)
        return int(number)
    number = parse_quantity(value, unit, key, source)
    check_range(key, number, low, high, source, low_open, doc, unit)
    return number
