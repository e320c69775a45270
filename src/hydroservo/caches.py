"""Where hydroservo keeps what it computes once for later runs: the user's cache folder.

The compiled engine (numba, :func:`hydroservo.numba_cache_dir`) and the loops' matrices
(:mod:`hydroservo.model.matrix_cache`) live side by side in it; ``docs/engine.md``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = ["MODEL_CACHE_ENV", "model_cache_dir", "user_cache_dir"]

#: The variable that moves the loops' matrix cache (a folder), or turns it off (``off``).
MODEL_CACHE_ENV = "HYDROSERVO_MODEL_CACHE"


def user_cache_dir() -> Path:
    """The user's cache folder for hydroservo (the platform's own: XDG on Linux).

    Returns
    -------
    Path
        ``$XDG_CACHE_HOME/hydroservo`` (default ``~/.cache/hydroservo``) on Linux,
        ``~/Library/Caches/hydroservo`` on macOS, ``%LOCALAPPDATA%\\hydroservo`` on Windows.
    """
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local")
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "hydroservo"


def model_cache_dir() -> Path | None:
    """The folder of the loops' matrix cache, or None when it is turned off.

    ``HYDROSERVO_MODEL_CACHE`` names another folder, or ``off`` turns the cache off (every
    loop is then built by python-control in each process); default ``models`` in
    :func:`user_cache_dir`, beside the compiled engine.
    """
    given = os.environ.get(MODEL_CACHE_ENV, "").strip()
    if given.lower() in ("off", "0", "no", "false"):
        return None
    return Path(given) if given else user_cache_dir() / "models"
