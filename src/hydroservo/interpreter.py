"""What the command line asks of the Python interpreter: the garbage collector off while a
sweep's imports load, and an exit that skips the interpreter's teardown.

More in ``docs/cli.md``, "The exit".
"""

from __future__ import annotations

import atexit
import contextlib
import gc
import os
import sys
import threading
from collections.abc import Iterator

__all__ = ["collections_off", "exit_without_teardown", "flush_streams", "is_observed"]


@contextlib.contextmanager
def collections_off() -> Iterator[None]:
    """The garbage collector off inside the block (on again after it).

    A sweep's imports leave millions of objects that never become garbage: collections while
    they load walk them again and again (a fifth of the start-up, measured); after them
    ``gc.freeze`` keeps later collections off them.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def is_observed() -> bool:
    """Whether a tracer, profiler or monitoring tool (``sys.monitoring``: cProfile and
    coverage on Python 3.12 and later) watches the process, or it stays for inspection
    (``python -i``) or runs in development mode: then it ends the usual way, for them.

    Returns
    -------
    bool
    """
    if sys.gettrace() is not None or sys.getprofile() is not None:
        return True
    if sys.flags.inspect or sys.flags.dev_mode:
        return True
    monitoring = getattr(sys, "monitoring", None)
    return monitoring is not None and any(monitoring.get_tool(i) is not None
                                          for i in range(6))


def exit_without_teardown(code: object) -> None:
    """End the process with ``code``, without tearing the interpreter down.

    The command's work is done and written; what Python's own exit would do next is free
    every object of the imports (numba, pandas, pyarrow: a tenth of a second of a sweep,
    docs/cli.md). The exit handlers still run and the output is flushed first (Python's
    own streams; C's stdio buffers are not, and nothing here writes through them). A
    process with other threads, one that is observed (:func:`is_observed`), or a code that
    is not a number exits the usual way.

    Parameters
    ----------
    code : object
        The exit code (``SystemExit.code``: None is 0).

    Raises
    ------
    SystemExit
        Where the process exits the usual way.
    """
    if not isinstance(code, int | None) or threading.active_count() > 1 or is_observed():
        raise SystemExit(code)
    try:
        flush_streams()
        atexit._run_exitfuncs()  # what an exit runs (logging, finalizers, temporary folders)
        flush_streams()
    except (OSError, ValueError):  # a closed pipe or stream: Python's exit reports it
        raise SystemExit(code) from None
    os._exit(code or 0)


def flush_streams() -> None:
    """Flush stdout and stderr as Python's exit does: a stream that is gone is skipped."""
    for stream in (sys.stdout, sys.stderr):
        if stream is not None and not stream.closed:
            stream.flush()
