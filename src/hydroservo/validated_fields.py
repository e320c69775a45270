"""Validated fields: the one description of a dataclass field's allowed values, and its check.

A field's metadata (:func:`field_spec`) states its unit, what it is, its kind and its range;
:func:`check_fields` checks every such field of a dataclass instance and raises the caller's
error class naming the field, its value and the rule, in one wording for every class that
uses it (the parameter set, the rig interface, FEEL2's interface, the safety layer):
``must be from 0 to 17 (SHFTP, right shift of COMPOS)``, ``must be > 0 Hz (...)``.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping, Sequence

from .errors import ParameterError

__all__ = ["FIELD_KINDS", "check_fields", "check_value", "field_spec", "is_bool",
           "range_text"]

#: What a field's value is: a real number, a whole number, true or false, a string.
FIELD_KINDS = ("float", "int", "bool", "str")


def field_spec(unit: str = "", doc: str = "", low: float | None = None,
               high: float | None = None, *, low_open: bool = False, high_open: bool = False,
               kind: str = "float", optional: bool = False, choices: Sequence | None = None,
               **extra: object) -> dict[str, object]:
    """The metadata of a validated field (``dataclasses.field(metadata=field_spec(...))``).

    Parameters
    ----------
    unit : str
        The internal unit, in pint syntax (``""``: none).
    doc : str
        What the value is, in words (shown in every error about it).
    low, high : float, optional
        The range (None: unbounded on that side); inclusive unless ``low_open`` or
        ``high_open``.
    low_open, high_open : bool
        Exclude the bound itself.
    kind : {"float", "int", "bool", "str"}
        What the value is (:data:`FIELD_KINDS`).
    optional : bool
        None is allowed.
    choices : sequence of str, optional
        The allowed values of a string.
    **extra
        Further keys the owner reads (the parameter set's ``group``).

    Returns
    -------
    dict
    """
    if kind not in FIELD_KINDS:
        raise ValueError(f"kind {kind!r} is not one of {', '.join(FIELD_KINDS)}")
    return {"unit": unit, "doc": doc, "low": low, "high": high, "low_open": low_open,
            "high_open": high_open, "kind": kind, "optional": optional,
            "choices": None if choices is None else tuple(choices), **extra}


def is_bool(value: object) -> bool:
    """A Python or numpy boolean (numpy's recognised by its type, so that numpy is not
    imported: a parameter set is read without the numerics)."""
    kind = type(value)
    return isinstance(value, bool) or (kind.__module__ == "numpy"
                                       and kind.__name__ in ("bool", "bool_"))


def range_text(low: float | None, high: float | None, low_open: bool = False,
               high_open: bool = False, unit: str = "") -> str:
    """A range in words: ``"from 0 to 10 rad/s"``, ``"> 0 and <= 10"``, ``">= 1"``.

    The one wording of a range: the ``--set`` parser (:mod:`hydroservo.units`) and the
    validated fields both use it.

    Parameters
    ----------
    low, high : float, optional
    low_open, high_open : bool
    unit : str

    Returns
    -------
    str
    """
    suffix = f" {unit}" if unit else ""
    lower = f"{'>' if low_open else '>='} {low:g}" if low is not None else ""
    upper = f"{'<' if high_open else '<='} {high:g}" if high is not None else ""
    if lower and upper:
        if not (low_open or high_open):
            return f"from {low:g} to {high:g}{suffix}"
        return f"{lower} and {upper}{suffix}"
    if lower or upper:
        return f"{lower or upper}{suffix}"
    return "a finite number"


def _rule(text: str, doc: str) -> str:
    return f"{text} ({doc})" if doc else text


def check_value(name: str, value: object, spec: Mapping[str, object],
                error: type[ParameterError] = ParameterError, source: str | None = None
                ) -> None:
    """Refuse a value its field's spec does not allow.

    Parameters
    ----------
    name : str
        The field's name (for the message).
    value : object
    spec : mapping
        The field's metadata (:func:`field_spec`).
    error : type
        The error to raise: :class:`~hydroservo.errors.ParameterError` or a subclass
        taking ``(key, value, rule, source)``.
    source : str, optional
        Where the value came from (a set's name, ``"interface"``).

    Raises
    ------
    ParameterError
        Of class ``error``: the value is missing, of the wrong kind, not finite, or out of
        range (``must be <range> (<doc>)``).
    """
    doc, kind = spec["doc"], spec["kind"]
    if value is None:
        if not spec["optional"]:
            raise error(name, value, _rule("a value is required", doc), source)
        return
    if kind == "bool":
        if not is_bool(value):
            raise error(name, value, _rule("must be true or false", doc), source)
        return
    if kind == "str":
        choices = spec["choices"]
        if choices is not None and value not in choices:
            raise error(name, value, _rule(f"must be {'none or ' if spec['optional'] else ''}"
                                           f"one of {', '.join(choices)}", doc), source)
        if choices is None and not isinstance(value, str):
            raise error(name, value, _rule("must be a string", doc), source)
        return
    if kind == "int" and (isinstance(value, bool) or not isinstance(value, numbers.Integral)):
        raise error(name, value, _rule("must be a whole number", doc), source)
    if isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not math.isfinite(value):
        unit = spec["unit"]
        raise error(name, value, _rule(f"must be a finite number{f' in {unit}' if unit else ''}",
                                       doc), source)
    low, high = spec["low"], spec["high"]
    low_open, high_open = spec["low_open"], spec["high_open"]
    if (low is not None and (value <= low if low_open else value < low)) \
            or (high is not None and (value >= high if high_open else value > high)):
        bounds = range_text(low, high, low_open, high_open, spec["unit"])
        raise error(name, value, _rule(f"must be {bounds}", doc), source)


def check_fields(obj: object, error: type[ParameterError] = ParameterError,
                 source: str | None = None) -> None:
    """:func:`check_value` of every field of a dataclass instance that has a spec, in the
    order of the fields (fields without metadata are the owner's to check).

    Parameters
    ----------
    obj : dataclass instance
    error : type
        As :func:`check_value`.
    source : str, optional

    Raises
    ------
    ParameterError
        Of class ``error``, for the first field whose value its spec refuses.
    """
    for f in dataclasses.fields(obj):
        if f.metadata:
            check_value(f.name, getattr(obj, f.name), f.metadata, error, source)
