"""Third-party modules imported when first used: a stand-in module that imports the real
one at its first attribute read.

Written here because the standard library's ``importlib.util.LazyLoader`` is not safe on
Python 3.11 when two threads (a dask worker's) first touch the module at once, and leaves a
half-run module in ``sys.modules`` when its first load fails (CPython gh-114763, fixed in
3.12.3). More in ``docs/sweeps.md`` ("Start-up of a sweep").
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
import types

from .errors import SettingError

__all__ = ["DeferredModule", "MissingModule", "lazy_import", "optional_import"]


class DeferredModule(types.ModuleType):
    """A stand-in for the module of its name: every attribute read imports that module
    (once; ``importlib.import_module``, under the import system's own per-module lock, so
    other threads wait for the whole load) and reads the attribute there.

    Nothing is put in ``sys.modules`` until the real import runs, so a failed import
    raises again at the next use instead of leaving a broken module behind.
    """

    def __getattr__(self, attr: str):
        if attr.startswith("__") and attr.endswith("__"):
            raise AttributeError(attr)  # copy, pickle and inspect probe these; no import
        return getattr(importlib.import_module(self.__name__), attr)

    def __repr__(self) -> str:
        return f"<deferred module {self.__name__!r}>"


def lazy_import(name: str) -> types.ModuleType:
    """The module ``name``, imported only when one of its attributes is first read.

    For a module a file uses only inside its functions (``ct.ss(...)``), so that importing
    the file costs nothing. Attribute reads go through the real module every time, so a
    stand-in sees what the module holds (a test's monkeypatch included); none of its uses
    is in a hot loop.

    Parameters
    ----------
    name : str
        A top-level module (``"control"``); a module imported already is returned as is.

    Returns
    -------
    types.ModuleType
        The module itself when it is imported, else a :class:`DeferredModule`.

    Raises
    ------
    ValueError
        For a dotted name (a submodule would not be set on its package).
    ModuleNotFoundError
        When no such module is installed (at once, not at first use).
    """
    if "." in name:
        raise ValueError(f"lazy_import takes a top-level module, not {name!r}")
    module = sys.modules.get(name)
    if module is not None:
        return module
    if importlib.util.find_spec(name) is None:
        raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    return DeferredModule(name)


class MissingModule(types.ModuleType):
    """A stand-in for an optional module that is not installed: importing the file that
    names it works; the first use says which extra installs it (exit 2 at the command
    line), instead of a plain install failing at import."""

    def __init__(self, name: str, extra: str):
        super().__init__(name)
        self._extra = extra

    def __getattr__(self, attr: str):
        if attr.startswith("__") and attr.endswith("__"):
            raise AttributeError(attr)
        raise SettingError(f"{self.__name__} is not installed: it comes with the "
                           f"'{self._extra}' extra (pip install -e '.[{self._extra}]')")

    def __repr__(self) -> str:
        return f"<missing module {self.__name__!r}>"


def optional_import(name: str, extra: str) -> types.ModuleType:
    """:func:`lazy_import` of a module of a pyproject extra, or a :class:`MissingModule`
    when it is not installed.

    Parameters
    ----------
    name : str
        A top-level module (``"pinocchio"``).
    extra : str
        The extra that installs it (``"arm"``).

    Returns
    -------
    types.ModuleType
    """
    try:
        return lazy_import(name)
    except ModuleNotFoundError:
        return MissingModule(name, extra)
