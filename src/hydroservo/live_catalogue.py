"""The experiment catalogue made from the live registry, and the catalogue file written
from it (``hydroservo catalogue``; the file is read by :mod:`hydroservo.experiment_catalogue`).

Importing this module imports every experiment (their declarations name their figures;
matplotlib is imported only to draw).
"""

from __future__ import annotations

from pathlib import Path

from .experiment_catalogue import CATALOGUE_FILE
from .experiments import Experiment, Setting, experiments
from .files import atomic_path, dumps_json, to_jsonable

__all__ = ["experiment_info", "live_catalogue", "setting_row", "write_catalogue_file"]


def setting_row(s: Setting) -> dict[str, object]:
    """A setting as the catalogue holds it.

    Parameters
    ----------
    s : hydroservo.experiments.Setting

    Returns
    -------
    dict
        ``name``, ``default``, ``unit``, ``doc``, ``kind``, ``choices``, ``low``, ``high``.
    """
    return {"name": s.name, "default": s.default, "unit": s.unit, "doc": s.doc, "kind": s.kind,
            "choices": list(s.choices) if s.choices is not None else None, "low": s.low,
            "high": s.high}


def experiment_info(exp: Experiment) -> dict[str, object]:
    """An experiment as ``hydroservo list --json`` prints it.

    Parameters
    ----------
    exp : hydroservo.experiments.Experiment

    Returns
    -------
    dict
        ``name``, ``description``, ``group``, ``default_params``, ``in_report``,
        ``has_plot`` (it draws figures) and ``settings`` (:func:`setting_row` of each).
    """
    return {"name": exp.name, "description": exp.description, "group": exp.group,
            "default_params": exp.default_params, "in_report": exp.in_report,
            "has_plot": exp.figures is not None,
            "settings": [setting_row(s) for s in exp.settings]}


def live_catalogue() -> list[dict[str, object]]:
    """The catalogue entries of the registered experiments.

    Returns
    -------
    list of dict
        Per experiment ``info`` (what ``list --json`` prints) and ``table`` (the rows of
        its settings table: name, default, rule and meaning), in JSON types only.
    """
    return [to_jsonable({"info": experiment_info(e),
                         "table": [[s.name, str(s.default), f"{s.rule()}: {s.doc}"]
                                   for s in e.settings]}) for e in experiments()]


def write_catalogue_file(path: Path = CATALOGUE_FILE) -> Path:
    """Write :func:`live_catalogue` as a catalogue file, atomically.

    Parameters
    ----------
    path : Path, optional
        The file (default :data:`hydroservo.experiment_catalogue.CATALOGUE_FILE`, the one
        the command line reads).

    Returns
    -------
    Path
        ``path``.
    """
    with atomic_path(path) as tmp:
        Path(tmp).write_text(dumps_json({"experiments": live_catalogue()}, indent=1) + "\n",
                             encoding="utf-8")
    return path
