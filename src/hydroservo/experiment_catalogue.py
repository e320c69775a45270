"""The experiment catalogue file: the registered experiments as data.

``hydroservo list``, ``list NAME`` and ``run NAME --help`` print the experiments' names,
descriptions and settings from this file, so that they start without importing the
experiments and their numerics (``docs/cli.md``, "Start-up"). It is written from the
registry by :func:`hydroservo.live_catalogue.write_catalogue_file` (``hydroservo
catalogue``); this module only reads it, and imports nothing heavy.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path

from .errors import SettingError, did_you_mean

__all__ = ["CATALOGUE_FILE", "find_entry", "read_catalogue"]

#: The experiments as data (what `list`, `list --json` and `run NAME --help` print), so
#: that those commands start without importing the experiments' numerics. Written from
#: the registry by `hydroservo catalogue`; tests/test_catalogue_file.py checks it.
CATALOGUE_FILE = Path(__file__).resolve().parent / "data" / "experiments.json"


def read_catalogue(path: Path = CATALOGUE_FILE) -> list[dict[str, object]]:
    """The catalogue entries stored in a catalogue file.

    Parameters
    ----------
    path : Path, optional
        The file (default :data:`CATALOGUE_FILE`).

    Returns
    -------
    list of dict
        Per experiment ``info`` (what ``list --json`` prints) and ``table`` (the rows of
        its settings table: name, default, rule and meaning), in registration order.
    """
    return json.loads(path.read_text(encoding="utf-8"))["experiments"]


def find_entry(entries: Iterable[dict[str, object]], name: str) -> dict[str, object]:
    """The catalogue entry of experiment ``name``.

    Parameters
    ----------
    entries : iterable of dict
        Catalogue entries (:func:`read_catalogue`, or the live ones).
    name : str
        The experiment's name.

    Returns
    -------
    dict
        Its entry.

    Raises
    ------
    SettingError
        If no experiment has that name (the message of
        :func:`hydroservo.experiments.get`).
    """
    by_name = {e["info"]["name"]: e for e in entries}
    if name not in by_name:
        known = ", ".join(by_name) or "none registered"
        raise SettingError(f"unknown experiment {name!r}{did_you_mean(name, by_name)} "
                           f"(known: {known})")
    return by_name[name]
