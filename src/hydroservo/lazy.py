"""Third-party modules imported when first used: the standard library's lazy loader.

More in ``docs/sweeps.md`` ("Start-up of a sweep").
"""

from __future__ import annotations

import importlib.util
import sys
import types

__all__ = ["lazy_import"]


def lazy_import(name: str) -> types.ModuleType:
    """The module ``name``, executed only when one of its attributes is first read.

    ``importlib.util.LazyLoader`` (as scipy and the scientific-python ``lazy_loader`` use
    it): ``sys.modules[name]`` holds the module at once, unexecuted; the first attribute
    read (``ct.ss``) runs it, and it is then the ordinary module. For a module a file only
    uses inside its functions, so that importing the file costs nothing.

    Parameters
    ----------
    name : str
        A top-level module (``"control"``); a module imported already is returned as is.

    Returns
    -------
    types.ModuleType

    Raises
    ------
    ModuleNotFoundError
        When no such module is installed (at once, not at first use).
    """
    module = sys.modules.get(name)
    if module is not None:
        return module
    spec = importlib.util.find_spec(name)
    if spec is None or spec.loader is None:
        raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    loader = importlib.util.LazyLoader(spec.loader)
    spec.loader = loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    loader.exec_module(module)
    return module
