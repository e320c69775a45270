"""The options the commands share (typer argument and option types: reuse them in new
commands), and the reading of ``--set key=value`` and of comma-separated names.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated

import typer

from .errors import HydroservoError

__all__ = ["JsonOption", "NameArgument", "ParamsOption", "SetOption", "check_sets",
           "comma_names", "parse_sets"]


def check_sets(values: list[str] | None) -> list[str] | None:
    """The ``--set`` callback: every item is ``key=value`` with a key.

    Parameters
    ----------
    values : list of str or None
        The ``--set`` items as given.

    Returns
    -------
    list of str or None
        ``values``, unchanged.

    Raises
    ------
    typer.BadParameter
        On an item without ``=`` or without a key, naming ``--set``.
    """
    for item in values or ():
        key, sep, _ = item.partition("=")
        if not sep or not key.strip():
            raise typer.BadParameter(
                f"{item!r} is not key=value (e.g. --set PG=20, --set \"pressure_limit_psi=8.3 "
                "MPa\")", param_hint="'--set'")
    return values


def parse_sets(values: Sequence[str] | None) -> dict[str, str]:
    """``--set key=value`` arguments as a dict (values stay strings; the API parses them).

    Parameters
    ----------
    values : sequence of str, optional
        ``"key=value"`` items. Whitespace around the key and value is dropped.

    Returns
    -------
    dict of str to str

    Raises
    ------
    typer.BadParameter
        On an item without ``=`` or a key given twice, naming ``--set``.
    """
    check_sets(list(values or ()))
    out: dict[str, str] = {}
    for item in values or ():
        key, _, value = item.partition("=")
        key = key.strip()
        if key in out:
            raise typer.BadParameter(f"key {key!r} given twice", param_hint="'--set'")
        out[key] = value.strip()
    return out


def comma_names(text: str, flag: str) -> list[str]:
    """Names given as one comma-separated argument (``--free wH,zH``), blanks dropped.

    Parameters
    ----------
    text : str
        The argument.
    flag : str
        Its flag, for the message.

    Returns
    -------
    list of str

    Raises
    ------
    HydroservoError
        If no name is given.

    Examples
    --------
    >>> comma_names(" wH, zH,,", "--free")
    ['wH', 'zH']
    """
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise HydroservoError(f"{flag} {text!r}: give one or more names, comma separated")
    return names


NameArgument = Annotated[str, typer.Argument(
    metavar="NAME", help="Experiment name (see 'hydroservo list').", show_default=False)]
ParamsOption = Annotated[str | None, typer.Option(
    "--params", "-p", metavar="SET|FILE", show_default=False,
    help="Parameter set: a built-in name (nominal, worn, worn-as-read) or a TOML file. "
         "Default: the experiment's own set.")]
SetOption = Annotated[list[str] | None, typer.Option(
    "--set", "-s", metavar="KEY=VALUE", show_default=False, callback=check_sets,
    help="Set an experiment setting or a parameter, repeatable. Numbers are in the internal "
         "unit; strings may carry a unit: --set PG=20 --set \"pressure_limit_psi=8.3 MPa\" "
         "--set duration_s=0.3. 'none' clears an optional limit.")]
JsonOption = Annotated[bool, typer.Option(
    "--json", help="Print one JSON object on stdout instead of tables.")]
