"""The built-in parameter sets, and loading a set by name or from a TOML file.

``nominal``
    The bench rig of thesis Table 3-1.
``worn-as-read``
    The fine-motion gains after the vane seal wore, as read from the garbled figure legends
    (zH 0.9, PG 30.1, TG 2.5, FG 0.0024, KC 30000, 2000 updates/s); unstable in contact.
``worn``
    ``worn-as-read`` made consistent by the rule of :func:`hydroservo.design.worn_seal`.
``worn-calibrated``
    ``worn-as-read`` with the zH that the rig's calibration table gives by maximum
    likelihood (:func:`hydroservo.analysis.calibration.calibrate`; ``docs/calibration.md``):
    the rig as its data say it was. The default of the digital experiments.
"""

from __future__ import annotations

import functools
import json
import re
import tomllib
from collections.abc import Callable
from pathlib import Path

from .computer.interface import INTERFACE_KEYS
from .design.rules import worn_seal
from .errors import ParameterError, did_you_mean
from .params import NOMINAL, WORN_AS_READ, ParameterSet, apply_values, parameter_fields

__all__ = ["BUILTIN_SETS", "NOMINAL", "WORN_AS_READ", "WORN_CALIBRATED_ZH", "load_parameters",
           "parameters_toml"]


@functools.cache
def _worn() -> ParameterSet:
    """The worn-seal set by the rule (computed once: it takes a root search)."""
    return worn_seal(WORN_AS_READ).params


#: zH of ``worn-calibrated``: the fixed result of the rule, ``calibrate(worn,
#: calibration_table())`` with its default scan (zH 1.0 to 2.5 in steps of 0.05, 16 barrier
#: placements per run); it takes about ten seconds of simulation, so the value is kept here
#: and ``tests/analysis/test_calibration.py`` recomputes it. The estimate sits at the
#: smallest zH of the scan at which the contact loop is stable (``docs/calibration.md``).
WORN_CALIBRATED_ZH = 1.25


@functools.cache
def _worn_calibrated() -> ParameterSet:
    """``worn-as-read`` with the calibrated zH (RL follows)."""
    return apply_values(WORN_AS_READ, {"zH": WORN_CALIBRATED_ZH}, "worn-calibrated",
                        name="worn-calibrated")


BUILTIN_SETS: dict[str, Callable[[], ParameterSet]] = {
    "nominal": lambda: NOMINAL,
    "worn-as-read": lambda: WORN_AS_READ,
    "worn": _worn,
    "worn-calibrated": _worn_calibrated,
}


def parameters_toml(p: ParameterSet, comment: str = "") -> str:
    """A TOML file that :func:`load_parameters` reads back as ``p`` (internal units).

    Every field is written (``[parameters]`` and ``[interface]``), floats by ``repr`` so the
    round trip is exact; an unset optional limit is ``"none"``.
    """
    def value(v):
        if v is None:
            return '"none"'
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v)  # a TOML basic string
        return repr(v) if isinstance(v, float) else str(v)

    lines = [f"# {line}" for line in comment.splitlines()]
    lines += ['base = "nominal"', "", "[parameters]"]
    lines += [f"{f.name} = {value(getattr(p, f.name))}" for f in parameter_fields()]
    lines += ["", "[interface]"]
    lines += [f"{key} = {value(getattr(p.interface, key))}" for key in INTERFACE_KEYS]
    return "\n".join(lines) + "\n"



def load_parameters(spec: str | Path | ParameterSet | None = None) -> ParameterSet:
    """A parameter set by built-in name or from a TOML file.

    Parameters
    ----------
    spec : str, Path or ParameterSet, optional
        A built-in name (``"nominal"``, ``"worn"``, ``"worn-as-read"``,
        ``"worn-calibrated"``), a path to a TOML
        file, or a set (returned as is). Default ``"nominal"``.

    Returns
    -------
    ParameterSet

    Notes
    -----
    The TOML file holds ``key = value`` pairs, at the top level or in a ``[parameters]``
    table. ``base = "worn"`` starts from a built-in set (default ``nominal``). Values are
    numbers in the internal unit or strings with a unit, e.g. ``C = "8.02e-5 in**3/psi"``.

    Examples
    --------
    >>> p = load_parameters("nominal")
    >>> round(p.wH, 2), round(p.zH, 3)
    (39.29, 0.5)
    """
    if isinstance(spec, ParameterSet):
        return spec
    if spec is None:
        spec = "nominal"
    if isinstance(spec, str) and spec in BUILTIN_SETS:
        return BUILTIN_SETS[spec]()
    path = Path(spec)
    if not path.is_file():
        raise ParameterError("params", str(spec),
                             f"neither a built-in set ({', '.join(BUILTIN_SETS)}) nor a file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError("params", str(path), f"cannot read it as UTF-8 text ({exc})"
                             ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        # tomllib says "(at line L, column C)": the message keeps it.
        raise ParameterError("params", str(path), f"not valid TOML: {exc}", str(path)) from None
    base_name = data.pop("base", "nominal")
    values: dict[str, object] = {}
    lines: dict[str, int] = {}
    tables = [(name, data.pop(name)) for name in ("parameters", "interface") if name in data]
    if data and tables:
        extra = ", ".join(sorted(data))
        raise ParameterError(extra, "", "keys outside [parameters] and [interface] are not "
                             "read: put them inside a table (only 'base' may stand above)",
                             f"{path}:{_line_of(text, sorted(data)[0])}")
    if not tables:
        tables = [("", data)]
    for name, table in tables:
        section = _section_start(text, name) if name else 0
        if not isinstance(table, dict):
            raise ParameterError(name, table, f"must be a table ([{name}])",
                                 f"{path}:{_line_of(text, name)}")
        for key, value in table.items():
            line = _line_of(text, key, section)
            if isinstance(value, dict):
                header = _section_start(text, f"{name}.{key}" if name else key)
                hint = "" if name else did_you_mean(key, ("parameters", "interface"))
                raise ParameterError(key, "table", "not a table hydroservo reads (tables: "
                                     f"[parameters], [interface]){hint}",
                                     f"{path}:{line or header}")
            if name == "interface" and key not in INTERFACE_KEYS:
                raise ParameterError(key, value, "not a field of the interface (fields: "
                                     f"{', '.join(INTERFACE_KEYS)})", f"{path}:{line}")
            if key in values:
                raise ParameterError(key, value, "given twice (in [parameters] and "
                                     "[interface])", f"{path}:{line}")
            values[key] = value
            if line:
                lines[key] = line
    if not isinstance(base_name, str) or base_name not in BUILTIN_SETS:
        raise ParameterError("base", base_name, f"must be one of {', '.join(BUILTIN_SETS)}",
                             f"{path}:{_line_of(text, 'base')}")
    return apply_values(BUILTIN_SETS[base_name](), values, str(path), lines, name=path.stem)


def _section_start(text: str, name: str) -> int:
    """Line number of a ``[name]`` header (0 if none)."""
    pattern = re.compile(rf"^\s*\[{re.escape(name)}\]\s*(#.*)?$")
    for number, line in enumerate(text.splitlines(), start=1):
        if pattern.match(line):
            return number
    return 0


def _line_of(text: str, key: str, after: int = 0) -> int:
    """Line number of ``key = ...`` after line ``after`` (0 if not found)."""
    pattern = re.compile(rf"^\s*{re.escape(key)}\s*=")
    for number, line in enumerate(text.splitlines(), start=1):
        if number > after and pattern.match(line):
            return number
    return 0
