"""The figures of every experiment, looked up by name; each reads only metrics and traces,
so a saved result can be drawn again."""

from __future__ import annotations

from matplotlib.figure import Figure

from ..experiments.registry import ExperimentResult
from . import digital, fine, gross

__all__ = ["FIGURES", "figures_for"]

#: Experiment name -> function of an ExperimentResult returning a list of figures.
FIGURES = {**gross.FIGURES, **fine.FIGURES, **digital.FIGURES}


def figures_for(result: ExperimentResult) -> list[Figure]:
    """The figures of a result (none for an experiment that draws none).

    Parameters
    ----------
    result : ExperimentResult
        A run's result, or one read back from its JSON (metrics and traces).

    Returns
    -------
    list of matplotlib.figure.Figure
    """
    draw = FIGURES.get(result.experiment)
    return [] if draw is None else list(draw(result))
