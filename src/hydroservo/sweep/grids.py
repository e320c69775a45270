"""A sweep's grid: the cases, every combination of the axes, and the ``--grid`` arguments
that give them (``key=start:stop:num`` or ``key=v1,v2,...``).
"""

from __future__ import annotations

import itertools
import math
import numbers
import re
from collections.abc import Mapping, Sequence

import numpy as np

from ..errors import LimitError, SettingError
from ..units import parse_number

__all__ = ["MAX_CASES", "grid", "is_whole_number", "parse_grid_arg", "parse_grid_args"]

_INT_TEXT = re.compile(r"^[+-]?[0-9]+$")
#: The most cases a sweep may have: refused before any work beyond it.
MAX_CASES = 1_000_000


def is_whole_number(x) -> bool:
    """Whether ``x`` is an integer (Python or numpy), not a bool.

    Parameters
    ----------
    x : object

    Returns
    -------
    bool

    Examples
    --------
    >>> is_whole_number(3), is_whole_number(3.0), is_whole_number(True)
    (True, False, False)
    """
    return isinstance(x, numbers.Integral) and not isinstance(x, bool)


def _axis(key: str, spec) -> list:
    """The values of one grid axis: ``(start, stop, num)`` or a list of values."""
    if isinstance(spec, tuple):
        if len(spec) != 3:
            raise SettingError(f"grid {key!r}: a range is (start, stop, num), got {spec!r}")
        start, stop, num = spec
        if not is_whole_number(num) or num < 1:
            raise SettingError(f"grid {key!r}: num = {num!r} must be a whole number >= 1")
        if num > MAX_CASES:
            raise LimitError(f"grid {key!r}: {num:,} points; a sweep holds at most "
                             f"{MAX_CASES:,} cases")
        for name, v in (("start", start), ("stop", stop)):
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
                raise SettingError(f"grid {key!r}: {name} = {v!r} must be a finite number")
        values = np.linspace(float(start), float(stop), num)
        if is_whole_number(start) and is_whole_number(stop) and np.all(values == np.round(values)):
            return [int(v) for v in np.round(values)]
        return [float(v) for v in values]
    if isinstance(spec, str | bytes) or not isinstance(spec, Sequence | np.ndarray):
        raise SettingError(f"grid {key!r}: expected (start, stop, num) or a list of values, "
                           f"got {spec!r}")
    values = [v.item() if isinstance(v, np.generic) else v for v in spec]
    if not values:
        raise SettingError(f"grid {key!r}: the list of values is empty")
    return values


def grid(spec: Mapping[str, tuple | Sequence]) -> list[dict]:
    """Every combination of the axes, as a list of case dicts.

    Parameters
    ----------
    spec : mapping of str to tuple or sequence
        Per key, a tuple ``(start, stop, num)`` (``num`` evenly spaced values, both ends
        included; integers when ``start`` and ``stop`` are integers and every value is
        whole) or a list of values.

    Returns
    -------
    list of dict
        The Cartesian product, the last key varying fastest.

    Raises
    ------
    SettingError
        On a malformed axis (the message names the key).

    Examples
    --------
    >>> grid({"a": (0.0, 1.0, 3), "b": [1, 2]})
    [{'a': 0.0, 'b': 1}, {'a': 0.0, 'b': 2}, {'a': 0.5, 'b': 1}, {'a': 0.5, 'b': 2}, \
{'a': 1.0, 'b': 1}, {'a': 1.0, 'b': 2}]
    """
    keys = list(spec)
    sizes = [spec[k][2] if isinstance(spec[k], tuple) and len(spec[k]) == 3
             and is_whole_number(spec[k][2])
             else len(spec[k]) if isinstance(spec[k], Sequence) else 1 for k in keys]
    count = math.prod(max(size, 1) for size in sizes)
    if count > MAX_CASES:
        raise LimitError(f"the grid has {count:,} cases ({' x '.join(map(str, sizes))}); a "
                         f"sweep holds at most {MAX_CASES:,}: fewer points per axis")
    axes = [_axis(k, spec[k]) for k in keys]
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*axes)]


def _number(text: str, what: str, arg: str):
    """A grid's bare number, read by the one value parser (:func:`parse_number`)."""
    text = text.strip()
    if _INT_TEXT.match(text) and abs(int(text[:30])) < 2**53:
        return int(text)
    value = parse_number(text)
    if value is None and text.lower().lstrip("+-") in ("inf", "infinity", "nan"):
        value = math.inf
    if value is None:
        raise SettingError(f"--grid {arg!r}: {what} {text!r} is not a number")
    if not math.isfinite(value):
        raise SettingError(f"--grid {arg!r}: {what} {text!r} must be finite")
    return value


def parse_grid_arg(arg: str) -> tuple[str, tuple | list]:
    """Parse one ``--grid`` argument.

    Parameters
    ----------
    arg : str
        ``key=start:stop:num`` (``num`` values from ``start`` to ``stop``, both included)
        or ``key=v1,v2,...`` (a list; numbers where they parse, else strings, which the
        experiment's settings then parse, e.g. with units).

    Returns
    -------
    key : str
    spec : tuple or list
        ``(start, stop, num)`` or the list of values, for :func:`grid`.

    Raises
    ------
    SettingError
        Naming the argument and what is wrong with it.

    Examples
    --------
    >>> parse_grid_arg("FG=0.001:0.003:3")
    ('FG', (0.001, 0.003, 3))
    >>> parse_grid_arg("adc_bits=10,12")
    ('adc_bits', [10, 12])
    """
    if not isinstance(arg, str) or "=" not in arg:
        raise SettingError(f"--grid {arg!r}: expected key=start:stop:num or key=v1,v2,...")
    key, _, body = arg.partition("=")
    key, body = key.strip(), body.strip()
    if not key or any(c.isspace() for c in key):
        raise SettingError(f"--grid {arg!r}: the key before '=' must be a name without spaces")
    if not body:
        raise SettingError(f"--grid {arg!r}: no values after '='")
    if ":" in body:
        parts = body.split(":")
        if len(parts) != 3:
            raise SettingError(f"--grid {arg!r}: a range is start:stop:num (three fields, "
                               f"got {len(parts)})")
        start = _number(parts[0], "start", arg)
        stop = _number(parts[1], "stop", arg)
        num = _number(parts[2], "num", arg)
        if not is_whole_number(num) or num < 1:
            raise SettingError(f"--grid {arg!r}: num = {parts[2].strip()!r} must be a whole "
                               "number >= 1")
        return key, (start, stop, num)
    items = [item.strip() for item in body.split(",")]
    if any(not item for item in items):
        raise SettingError(f"--grid {arg!r}: empty value in the list")
    values = []
    for item in items:
        try:
            values.append(_number(item, "value", arg))
        except SettingError:
            values.append(item)
    return key, values


def parse_grid_args(args: Sequence[str]) -> dict[str, tuple | list]:
    """Parse several ``--grid`` arguments into a :func:`grid` spec.

    Raises
    ------
    SettingError
        On a malformed argument or a key given twice.
    """
    spec: dict[str, tuple | list] = {}
    for arg in args:
        key, axis = parse_grid_arg(arg)
        if key in spec:
            raise SettingError(f"--grid {arg!r}: {key!r} is already swept by another --grid")
        spec[key] = axis
    return spec
