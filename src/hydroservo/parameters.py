"""Parameter sets of the servo, with units and validation.

A :class:`ParameterSet` is plain data: floats in the internal unit system (inch, lbf,
second, mA, radian, psi; see :mod:`hydroservo.units`). The hydraulic resonance ``wH``,
its damping ``zH`` and the rate gain ``KH`` are *derived* from the physical constants
(C, D, I, RL, KS), never stored, so they cannot disagree with them.

Built-in sets (:data:`BUILTIN_SETS`):

``nominal``
    The bench rig of thesis Table 3-1.
``worn-as-read``
    The fine-motion gains after the vane seal wore, as read from the garbled figure
    legends (zH 0.9, PG 30.1, TG 2.5, FG 0.0024, KC 30000, 2000 updates/s). It is not
    self-consistent: its contact mode is unstable (see :func:`hydroservo.design.worn_seal`).
``worn``
    ``worn-as-read`` made consistent by a stated rule: the smallest zH (more leakage)
    at which the contact-mode closed loop has the damping margin of
    :data:`hydroservo.design.WORN_SEAL_MIN_DAMPING`.

A user's own set comes from a TOML file (:func:`load_parameters`), whose values may carry
units (``KC = "30000 lbf/rad"``, ``pressure_limit_psi = "8.3 MPa"``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from .errors import ParameterError
from .units import to_internal

#: Relative tolerance of the thesis identities (wH^2 = 2 D^2/(I C), ...) when a file
#: gives a derived value as well; the thesis's printed digits agree to about 1e-4.
IDENTITY_RTOL = 2e-3


def _p(unit: str, doc: str, low: float | None = 0.0, high: float | None = None,
       low_open: bool = True, optional: bool = False, group: str = "plant"):
    """Field metadata: internal unit, description, allowed range."""
    return {"unit": unit, "doc": doc, "low": low, "high": high, "low_open": low_open,
            "optional": optional, "group": group}


@dataclass(frozen=True)
class ParameterSet:
    """The constants of one servo: plant, loop gains, computer and interface.

    All values are floats in the internal units given in each field's metadata
    (:func:`describe` lists them). Use :func:`load_parameters` or
    :meth:`with_overrides` to build one from user input with units.
    """

    # --- hydraulics and load (thesis Table 3-1)
    C: float = field(metadata=_p("inch**3/psi", "fluid capacitance of the actuator volume"))
    D: float = field(metadata=_p("inch**3/radian", "vane displacement"))
    I: float = field(metadata=_p("lbf*inch*s**2", "inertia of arm and sensor about the axis"))
    RL: float = field(metadata=_p("psi*s/inch**3", "leakage resistance of the vane seal"))
    KS: float = field(metadata=_p("inch**3/(mA*s)", "servovalve flow gain"))
    # --- servovalve
    wV: float = field(metadata=_p("rad/s", "servovalve resonance"))
    zV: float = field(metadata=_p("", "servovalve damping ratio", high=10.0))
    # --- rate and position loops (analog on the rig)
    wF: float = field(metadata=_p("rad/s", "tachometer lag filter", group="loops"))
    wD: float = field(metadata=_p("rad/s", "lead (zero) of the rate lead/lag", group="loops"))
    wG: float = field(metadata=_p("rad/s", "lag (pole) of the rate lead/lag", group="loops"))
    TG: float = field(metadata=_p("mA*s/rad", "rate feedback gain", low_open=False,
                                  group="loops"))
    PG: float = field(metadata=_p("mA/rad", "position feedback gain", low_open=False,
                                  group="loops"))
    # --- force sensor and force loops
    KC: float = field(metadata=_p("lbf/rad", "force sensor stiffness (tip force per rad)",
                                  group="force"))
    R: float = field(metadata=_p("inch", "radius of the sensor tip", group="force"))
    FG1: float = field(metadata=_p("mA/lbf", "direct force feedback gain to the valve",
                                   low_open=False, group="force"))
    FG: float = field(metadata=_p("rad/(s*lbf)", "force-to-rate gain in the computer",
                                  low_open=False, group="force"))
    update_hz: float = field(metadata=_p("Hz", "computer program update rate",
                                         group="computer"))
    PF: float = field(default=0.0, metadata=_p(
        "mA/psi", "load-pressure feedback gain (0 on the rig; the thesis compared it)",
        low_open=False, group="loops"))
    update_lag_factor: float = field(default=1.0, metadata=_p(
        "", "lag pole wUP = factor * update_hz (rad/s) in the continuous analysis; "
        "the thesis uses 1", group="computer"))
    # --- force sensor rating (thesis: 1000 microstrain at 100 lb, full scale 110 lb, FS 3)
    sensor_full_scale_lb: float = field(default=110.0, metadata=_p(
        "lbf", "force sensor full scale", group="force"))
    sensor_safety_factor: float = field(default=3.0, metadata=_p(
        "", "force sensor factor of safety (its load limit is full scale times this)",
        low=1.0, low_open=False, group="force"))
    # --- physical limits (None: no limit)
    pressure_limit_psi: float | None = field(default=None, metadata=_p(
        "psi", "load pressure limit (hardware maximum)", optional=True, group="limits"))
    current_limit_mA: float | None = field(default=None, metadata=_p(
        "mA", "servovalve current limit (rated current)", optional=True, group="limits"))

    name: str = field(default="custom", compare=False)

    def __post_init__(self):
        validate(self)

    # --- derived quantities: computed, never stored
    @property
    def wH(self) -> float:
        """Hydraulic resonance, rad/s: wH^2 = 2 D^2 / (I C)."""
        return math.sqrt(2.0 * self.D**2 / (self.I * self.C))

    @property
    def zH(self) -> float:
        """Hydraulic damping ratio: 2 zH wH = 2 / (RL C)."""
        return 1.0 / (self.RL * self.C * self.wH)

    @property
    def KH(self) -> float:
        """Actuator rate gain, rad/(s mA): KH = KS / D."""
        return self.KS / self.D

    @property
    def wUP(self) -> float:
        """Update-rate lag pole of the continuous analysis, rad/s."""
        return self.update_lag_factor * self.update_hz

    def replace(self, **values: float | None) -> ParameterSet:
        """A copy with some values replaced (internal units); validated."""
        return dataclasses.replace(self, **values)

    def with_overrides(self, overrides: Mapping[str, object], source: str = "--set"
                       ) -> ParameterSet:
        """A copy with values from user input (numbers or strings with units).

        Accepts every field name and the derived ``zH`` (sets RL) and ``wH`` is rejected
        (it follows from C, D and I). ``"none"`` clears an optional limit.
        """
        return _build(self, overrides, source, {})

    def to_dict(self) -> dict[str, float | None | str]:
        """Plain values (internal units) plus the derived wH, zH, KH, for JSON."""
        out: dict[str, float | None | str] = {"name": self.name}
        for f in parameter_fields():
            out[f.name] = getattr(self, f.name)
        out.update({key: getattr(self, key) for key in DERIVED})
        return out


def parameter_fields() -> tuple[dataclasses.Field, ...]:
    """The fields of :class:`ParameterSet` that are physical values (not ``name``)."""
    return tuple(f for f in dataclasses.fields(ParameterSet) if f.name != "name")


def describe() -> list[dict[str, object]]:
    """One row per parameter: name, internal unit, description, range."""
    return [{"name": f.name, **f.metadata} for f in parameter_fields()]


def validate(params: ParameterSet, source: str | None = None) -> None:
    """Check every value's sign and range and the loop's structural rules.

    Raises
    ------
    ParameterError
        Naming the parameter, its value and the rule it breaks.
    """
    source = source or params.name
    for f in parameter_fields():
        value = getattr(params, f.name)
        meta = f.metadata
        if value is None:
            if not meta["optional"]:
                raise ParameterError(f.name, value, "a value is required", source)
            continue
        if not isinstance(value, int | float) or isinstance(value, bool) \
                or not math.isfinite(value):
            raise ParameterError(f.name, value, f"must be a finite number in {meta['unit']}",
                                 source)
        low, high = meta["low"], meta["high"]
        if low is not None:
            if meta["low_open"] and not value > low:
                raise ParameterError(f.name, value, f"must be > {low} ({meta['doc']})", source)
            if not meta["low_open"] and not value >= low:
                raise ParameterError(f.name, value, f"must be >= {low} ({meta['doc']})", source)
        if high is not None and value > high:
            raise ParameterError(f.name, value, f"must be <= {high} ({meta['doc']})", source)
    if not params.wD < params.wG:
        raise ParameterError("wD", params.wD,
                             f"the lead zero must lie below the lag pole wG = {params.wG} "
                             "rad/s (a lead/lag filter)", source)


# --------------------------------------------------------------------------- building

#: The derived quantities: unit and description (computed from the fields, never stored).
DERIVED = {
    "wH": ("rad/s", "hydraulic resonance, wH^2 = 2 D^2/(I C) (derived)"),
    "zH": ("", "hydraulic damping ratio, 2 zH wH = 2/(RL C) (derived)"),
    "KH": ("rad/(s*mA)", "actuator rate gain, KH = KS/D (derived)"),
    "wUP": ("rad/s", "update-rate lag pole, update_lag_factor * update_hz (derived)"),
}
#: Derived quantities a user may give: zH sets RL; wH and KH are checked against the rest.
DERIVED_INPUTS = ("wH", "zH", "KH")


def _build(base: ParameterSet, values: Mapping[str, object], source: str,
           lines: Mapping[str, int], name: str | None = None) -> ParameterSet:
    """Apply user values (with units) to ``base``; derived inputs are checked or applied."""
    fields = {f.name: f for f in parameter_fields()}

    def where(key):
        return f"{source}:{lines[key]}" if key in lines else source

    new: dict[str, float | None] = {}
    derived: dict[str, float] = {}
    for key, raw in values.items():
        if key in DERIVED_INPUTS:
            derived[key] = to_internal(raw, DERIVED[key][0] or "dimensionless", key,
                                       where(key))
            continue
        if key not in fields:
            known = ", ".join(sorted([*fields, *DERIVED_INPUTS]))
            raise ParameterError(key, raw, f"unknown parameter (known: {known})", where(key))
        meta = fields[key].metadata
        if meta["optional"] and isinstance(raw, str) and raw.strip().lower() in ("none", "off"):
            new[key] = None
            continue
        new[key] = to_internal(raw, meta["unit"] or "dimensionless", key, where(key))
    try:
        params = dataclasses.replace(base, name=name or base.name, **new)
    except ParameterError as exc:
        raise ParameterError(exc.key, exc.value, exc.rule, where(exc.key)) from None
    if "zH" in derived:
        # zH is the seal leakage in disguise: 2 zH wH = 2/(RL C) fixes RL.
        zH = derived.pop("zH")
        if not zH > 0:
            raise ParameterError("zH", zH, "must be > 0", where("zH"))
        if "RL" in new:
            _check_identity("zH", zH, params.zH, "2 zH wH = 2/(RL C)", where("zH"))
        else:
            params = dataclasses.replace(params, RL=1.0 / (zH * params.wH * params.C))
    if "wH" in derived:
        _check_identity("wH", derived["wH"], params.wH, "wH^2 = 2 D^2/(I C)", where("wH"))
    if "KH" in derived:
        _check_identity("KH", derived["KH"], params.KH, "KH = KS/D", where("KH"))
    return params


def _check_identity(key, given, computed, rule, source):
    if not math.isclose(given, computed, rel_tol=IDENTITY_RTOL):
        raise ParameterError(key, given,
                             f"disagrees with the identity {rule}, which gives {computed:.6g} "
                             f"from the other parameters (tolerance {IDENTITY_RTOL:.0e})", source)


# --------------------------------------------------------------------------- built-in sets

#: Thesis Table 3-1, the bench rig as designed.
NOMINAL = ParameterSet(
    C=8.02e-5, D=1.88, I=57.1, RL=634.7, KS=4.324,
    wV=502.0, zV=0.5,
    wF=490.0, wD=29.53, wG=628.3, TG=0.5, PG=14.6,
    KC=48165.37, R=30.0, FG1=0.00167, FG=0.0099,
    update_hz=200.0, pressure_limit_psi=1200.0,
    name="nominal",
)

#: The worn-seal set exactly as read from the figure legends (zH about 0.9).
WORN_AS_READ = _build(
    NOMINAL,
    {"zH": 0.9, "PG": 30.1, "TG": 2.5, "FG1": 0.0, "FG": 0.0024, "KC": 30000.0,
     "update_hz": 2000.0},
    "worn-as-read", {}, name="worn-as-read",
)


@functools.cache
def _worn() -> ParameterSet:
    """The worn-seal set by the rule (computed once: it takes a root search)."""
    from .design import worn_seal  # the consistency rule needs the model

    return worn_seal(WORN_AS_READ).params


BUILTIN_SETS: dict[str, Callable[[], ParameterSet]] = {
    "nominal": lambda: NOMINAL,
    "worn-as-read": lambda: WORN_AS_READ,
    "worn": _worn,
}


def load_parameters(spec: str | Path | ParameterSet | None = None) -> ParameterSet:
    """A parameter set by built-in name or from a TOML file.

    Parameters
    ----------
    spec : str, Path or ParameterSet, optional
        A built-in name (``"nominal"``, ``"worn"``, ``"worn-as-read"``), a path to a TOML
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
    if "parameters" in data:
        table = data.pop("parameters")
        if not isinstance(table, dict):
            raise ParameterError("parameters", table, "must be a table ([parameters])",
                                 f"{path}:{_line_of(text, 'parameters')}")
        if data:
            extra = ", ".join(sorted(data))
            raise ParameterError(extra, "", "keys outside [parameters] are not read: put them "
                                 "inside the table (only 'base' may stand above it)", str(path))
        section = _section_start(text, "parameters")
    else:
        table, section = data, 0
    for key, value in table.items():
        if isinstance(value, dict):
            raise ParameterError(key, "table", "nested tables are not parameters",
                                 f"{path}:{_line_of(text, key, section)}")
    if not isinstance(base_name, str) or base_name not in BUILTIN_SETS:
        raise ParameterError("base", base_name, f"must be one of {', '.join(BUILTIN_SETS)}",
                             f"{path}:{_line_of(text, 'base')}")
    lines = {key: _line_of(text, key, section) for key in table}
    lines = {k: v for k, v in lines.items() if v}
    return _build(BUILTIN_SETS[base_name](), table, str(path), lines, name=path.stem)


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
