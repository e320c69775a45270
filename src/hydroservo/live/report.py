"""What ``hydroservo live`` prints without ``--json``: the pacing and the metrics, in 80
columns."""

from __future__ import annotations

from rich.table import Table

from ..terminal import console

__all__ = ["print_live"]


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
