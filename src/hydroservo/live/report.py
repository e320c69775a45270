"""What ``hydroservo live`` shows: its progress while paced (stderr), and without
``--json`` the pacing and the metrics, in 80 columns."""

from __future__ import annotations

import multiprocessing
import sys

from rich.table import Table

from ..progress import progress_bar
from ..terminal import console
from .computer import LiveResult, run_live
from .scenarios import LiveSetup

__all__ = ["print_live", "run_with_progress"]


def _draw(done, total: int, description: str, stop) -> None:
    """The bar's own process: draw ``done.value`` of ``total`` until ``stop`` is set."""
    with progress_bar("update", transient=True) as bar:
        task = bar.add_task(description, total=total)
        while not stop.wait(0.1):
            bar.update(task, completed=done.value)
        bar.update(task, completed=done.value)


def run_with_progress(setup: LiveSetup, pace: bool = True) -> LiveResult:
    """:func:`~hydroservo.live.computer.run_live` with the one progress bar on stderr when
    paced and stderr is a terminal (``--json``'s stdout is untouched).

    The bar is drawn by a process of its own at normal priority, from a shared counter the
    paced loop sets (a store, under a microsecond): drawn in the loop's process, a redraw
    (0.13 ms at the median here, some milliseconds at times) cost missed updates at the
    moments it ran, and a drawing thread would take the interpreter from the loop at its
    own times (measured: ``docs/live.md``).
    """
    if not (pace and sys.stderr.isatty()):
        return run_live(setup, pace=pace)
    ctx = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods()
                                      else "spawn")
    done = ctx.Value("q", 0, lock=False)
    stop = ctx.Event()
    drawer = ctx.Process(target=_draw, args=(done, setup.n_steps + 1,
                                             f"live {setup.scenario} ({setup.computer})", stop),
                         daemon=True)
    drawer.start()

    def count(k: int) -> None:
        done.value = k

    try:
        return run_live(setup, pace=pace, progress=count)
    finally:
        stop.set()
        drawer.join(2.0)
        if drawer.is_alive():
            drawer.kill()
            drawer.join()


def print_live(summary: dict) -> None:
    """Print a live run's pacing and metrics as two small tables."""
    p = summary["pacing"]
    t = Table(title="pacing", width=78)
    for c in ("figure", "p50", "p99", "p99.9", "max"):
        t.add_column(c)
    for name, key in (("lateness, us", "lateness_us"), ("round trip, us", "round_trip_us")):
        v = p[key]
        t.add_row(name, *(("-" if v.get(q) is None else f"{v[q]:.1f}")
                          for q in ("p50", "p99", "p999", "max")))
    out = console()
    out.print(t)
    out.print(f"updates {p['updates']}, missed {p['missed']}, paced: {p['paced']}, "
              f"real time: {p['realtime']}")
    m = Table(title="metrics", width=78)
    m.add_column("metric")
    m.add_column("value")
    for k, v in summary["metrics"].items():
        m.add_row(k, f"{v:.6g}" if isinstance(v, float) else str(v))
    out.print(m)
