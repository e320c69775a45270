"""Pacing by an absolute-time clock, real-time scheduling where allowed, and the figures.

``clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)`` through ctypes (Python's ``time.sleep``
takes a relative time, which drifts by the loop's own work) to a margin before each
deadline, then a spin on ``time.monotonic_ns`` (the same clock) to the deadline itself.
``docs/live.md`` gives the figures this machine achieved.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import time

import numpy as np

__all__ = ["CLOCK_MONOTONIC", "make_realtime", "percentiles_us", "restore_normal",
           "sleep_until_ns", "spin_until_ns"]

CLOCK_MONOTONIC = 1  # time.monotonic_ns reads the same clock
TIMER_ABSTIME = 1
PR_SET_TIMERSLACK = 29
MCL_CURRENT, MCL_FUTURE = 1, 2
EINTR = 4


class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


_LIBC = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
_SLEEP = getattr(_LIBC, "clock_nanosleep", None)


def sleep_until_ns(deadline_ns: int) -> None:
    """Sleep until ``time.monotonic_ns()`` reaches ``deadline_ns`` (absolute; resumed after
    a signal). Falls back to ``time.sleep`` where libc has no ``clock_nanosleep``."""
    if _SLEEP is None:
        left = deadline_ns - time.monotonic_ns()
        if left > 0:
            time.sleep(left * 1e-9)
        return
    ts = _Timespec(deadline_ns // 1_000_000_000, deadline_ns % 1_000_000_000)
    while _SLEEP(CLOCK_MONOTONIC, TIMER_ABSTIME, ctypes.byref(ts), None) == EINTR:
        pass


def spin_until_ns(deadline_ns: int) -> int:
    """Busy-wait to ``deadline_ns``; returns the time read when it was reached."""
    now = time.monotonic_ns()
    while now < deadline_ns:
        now = time.monotonic_ns()
    return now


def make_realtime(priority: int = 50) -> dict[str, str]:
    """Ask for what a real-time loop wants; say what was granted and why not.

    ``SCHED_FIFO`` at ``priority``, all memory locked (``mlockall``: no page fault in the
    loop), a timer slack of 1 ns (the kernel otherwise wakes a normal thread up to 50 us
    late to merge timers). Each is tried; a refusal (an unprivileged process, a container
    without ``CAP_SYS_NICE``/``CAP_IPC_LOCK``, a low ``RLIMIT_MEMLOCK``) is recorded, not
    raised: the run goes on with normal scheduling and says so.

    Returns
    -------
    dict
        ``sched_fifo``, ``mlockall``, ``timer_slack``: ``"yes"`` or the reason it is not.
    """
    out = {}
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        out["sched_fifo"] = "yes"
    except (OSError, AttributeError) as exc:
        out["sched_fifo"] = f"no ({getattr(exc, 'strerror', None) or exc})"
    if _LIBC.mlockall(MCL_CURRENT | MCL_FUTURE) == 0:
        out["mlockall"] = "yes"
    else:
        out["mlockall"] = f"no ({os.strerror(ctypes.get_errno())})"
    try:
        ok = _LIBC.prctl(PR_SET_TIMERSLACK, ctypes.c_ulong(1), 0, 0, 0) == 0
        out["timer_slack"] = "1 ns" if ok else f"no ({os.strerror(ctypes.get_errno())})"
    except AttributeError:
        out["timer_slack"] = "no (no prctl)"
    return out


def restore_normal() -> None:
    """Undo :func:`make_realtime` (normal scheduling, memory unlocked): a process that
    goes on after a run (a test, the server's) must not keep a real-time priority."""
    try:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except (OSError, AttributeError):
        pass
    _LIBC.munlockall()


def percentiles_us(values_ns, keys=("p50", "p99", "p999", "max")) -> dict[str, float | None]:
    """Percentiles of nanosecond figures, in microseconds (``None`` with no values)."""
    v = np.asarray(values_ns, dtype=float)
    q = {"p50": 50.0, "p99": 99.0, "p999": 99.9, "max": 100.0}
    if v.size == 0:
        return {k: None for k in keys}
    return {k: round(float(np.percentile(v, q[k])) * 1e-3, 2) for k in keys}
