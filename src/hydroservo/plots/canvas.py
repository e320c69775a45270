"""What every figure function shares: the run it reads (:class:`Result`) and a new
matplotlib figure, with matplotlib imported at the first drawing: declaring an experiment
(which names its figure functions) must not import matplotlib, so that ``hydroservo list``
and a sweep start at once."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["Result", "new_figure"]


class Result(Protocol):
    """What a figure function reads of a run: an experiment's result, or one read back
    from its JSON (metrics, traces as arrays by column, parameters and settings)."""

    experiment: str
    metrics: Mapping[str, Any]
    traces: Mapping[str, Mapping[str, Any]]
    parameters: Mapping[str, Any]
    settings: Mapping[str, Any]


def new_figure(**kwargs: Any) -> Figure:
    """A matplotlib ``Figure`` (no pyplot, so no display and no global state).

    Parameters
    ----------
    **kwargs
        Passed to :class:`matplotlib.figure.Figure` (``figsize``, ``layout``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    # Imported here, not at the top: see the module's docstring.
    from matplotlib.figure import Figure

    return Figure(**kwargs)
