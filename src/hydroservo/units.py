"""Units at the input boundary.

hydroservo computes in the thesis's own unit system (inch, pound-force, second,
milliampere, radian, psi). Values given with units (a TOML file, ``--set PG="30 mA/rad"``)
are converted once, here, with pint; everything inside the package is plain floats in
those internal units.
"""

from __future__ import annotations

import functools
import math

import pint

from .errors import ParameterError


@functools.cache
def registry() -> pint.UnitRegistry:
    """The package's pint registry (built once; pint registries are costly)."""
    ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    # The thesis counts the program cycle in "updates per second".
    ureg.define("update = 1 = upd")
    return ureg


def _hertz_power(units) -> float:
    """Exponent of hertz (cycles per second, with any prefix: kHz, MHz) in a pint unit."""
    ureg = registry()
    return float(sum(power for name, power in units._units.items()
                     if any(root == "hertz" for _, root, _ in ureg.parse_unit_name(name))))


def to_internal(value: object, unit: str, key: str, source: str | None = None) -> float:
    """Convert a value to the internal unit ``unit``.

    Parameters
    ----------
    value : float, int or str
        A bare number (taken to be in the internal unit already) or a string with a unit,
        such as ``"1200 psi"`` or ``"8.3 MPa"``.
    unit : str
        The internal unit, in pint syntax (``"psi"``, ``"inch**3/(mA*s)"``).
    key, source : str
        Used in the error message only.

    Returns
    -------
    float
        The value in the internal unit.

    Raises
    ------
    ParameterError
        If the string does not parse or its dimension differs from ``unit``.
    """
    if isinstance(value, bool):
        raise ParameterError(key, value, f"expected a number in {unit}, got a boolean", source)
    if isinstance(value, int | float):
        return float(value)
    if not isinstance(value, str):
        raise ParameterError(key, value, f"expected a number or a quantity string in {unit}",
                             source)
    ureg = registry()
    try:
        quantity = ureg.Quantity(value.strip())
    except Exception as exc:  # pint raises several unrelated types on bad strings
        raise ParameterError(key, value, f"cannot read it as a quantity ({exc})", source) from None
    try:
        if isinstance(quantity, int | float):
            return float(quantity)
        if quantity.dimensionless and not ureg.Quantity(1, unit).dimensionless:
            # A bare number in a string: take it in the internal unit.
            return float(quantity.magnitude)
        # pint takes the radian as dimensionless, so "80 Hz" would become 80 rad/s: count
        # a hertz as one cycle (2 pi rad) per second wherever the two units meet.
        cycles = _hertz_power(quantity.units) - _hertz_power(ureg.Unit(unit))
        return float(quantity.to(unit).magnitude) * (2.0 * math.pi) ** cycles
    except pint.DimensionalityError:
        raise ParameterError(
            key, value,
            f"unit {quantity.units:~} does not convert to {unit}", source) from None
