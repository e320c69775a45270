"""The one progress bar: rich, on stderr, with a count, a rate and an ETA."""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from typing import TypeVar

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    SpinnerColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text

__all__ = ["progress_bar", "track"]

T = TypeVar("T")


class RateColumn(ProgressColumn):
    """Items per second (or seconds per item when slower than one a second)."""

    def __init__(self, unit: str):
        super().__init__()
        self.unit = unit

    def render(self, task):
        speed = task.speed
        if not speed:
            return Text(f"? {self.unit}/s", style="progress.data.speed")
        text = f"{speed:.2f} {self.unit}/s" if speed >= 1 else f"{1 / speed:.1f} s/{self.unit}"
        return Text(text, style="progress.data.speed")


def progress_bar(unit: str, enabled: bool = True, transient: bool = False) -> Progress:
    """A rich progress bar on stderr: description, bar, count, rate, elapsed time, ETA.

    Parameters
    ----------
    unit : str
        What is counted (``"exp"``, ``"chunk"``), for the rate column.
    enabled : bool
        False: a bar that draws nothing.
    transient : bool
        Remove the bar when it finishes.

    Returns
    -------
    rich.progress.Progress
        Use as a context manager; ``add_task(description, total=n)`` and ``advance``.
    """
    return Progress(SpinnerColumn(), TextColumn("{task.description:<20}"), BarColumn(),
                    MofNCompleteColumn(), RateColumn(unit), TimeElapsedColumn(),
                    TextColumn("ETA"), TimeRemainingColumn(), console=Console(stderr=True),
                    disable=not enabled, transient=transient)


def track(items: Iterable[T], description: str, total: int, unit: str = "item"
          ) -> Iterator[T]:
    """Iterate with a transient bar on stderr when it is a terminal, else plainly.

    Parameters
    ----------
    items : iterable
    description : str
    total : int
    unit : str
    """
    if not sys.stderr.isatty():
        yield from items
        return
    with progress_bar(unit, transient=True) as bar:
        task = bar.add_task(description, total=total)
        for item in items:
            yield item
            bar.advance(task)
