"""The API reference: HTML generated from the docstrings by pdoc (numpydoc format)."""

from __future__ import annotations

import importlib
import os
import pkgutil
import warnings
from pathlib import Path

import pdoc
import pdoc.render

from .version import __version__

__all__ = ["write_api_reference"]


def write_api_reference(out_dir: str | os.PathLike) -> Path:
    """Write the package's API reference as static HTML pages, one a module.

    Parameters
    ----------
    out_dir : str or PathLike
        The folder (created if missing).

    Returns
    -------
    Path
        The reference's entry page (``index.html``).
    """
    out = Path(out_dir)
    # A documentation tool asks for the package by name, as pdoc itself does. The catalogue
    # and the CLI import lazily: import every module, and resolve every catalogue name
    # (cached on first use), so that pdoc finds them all.
    package = importlib.import_module("hydroservo")
    modules = ["hydroservo"]
    for info in pkgutil.walk_packages(package.__path__, "hydroservo."):
        importlib.import_module(info.name)
        modules.append(info.name)
    for name in package.__all__:
        getattr(package, name)
    pdoc.render.configure(docformat="numpy", footer_text=f"hydroservo {__version__}",
                          show_source=False)
    with warnings.catch_warnings():
        # pdoc warns of annotations it cannot evaluate (names imported for typing only).
        warnings.simplefilter("ignore", UserWarning)
        pdoc.pdoc(*modules, output_directory=out)
    return out / "index.html"
