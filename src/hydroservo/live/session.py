"""One live run in a process of its own, driven and watched through a pipe (the server's).

The server must not pace the updates itself: its event loop and the computer's loop would
share one interpreter lock, and a page's request would be a late update. So
:func:`session_main` runs :func:`hydroservo.live.computer.run_live` in a spawned process;
it sends the server what it sees and takes its orders (stop, a new FG) between updates.
"""

from __future__ import annotations

import multiprocessing
import pickle
import threading
import time

from ..computer.scaling import physical_fg
from ..errors import HydroservoError
from .computer import run_live
from .scenarios import LiveSetup

__all__ = ["Session", "session_main"]

#: Rows of telemetry sent together (at 2000 updates/s and a row every 20: 10 messages/s).
ROWS_PER_MESSAGE = 5


def session_main(setup_bytes: bytes, conn, pace: bool = True) -> None:
    """The session process: run the setup, forwarding telemetry and taking orders.

    Messages out (tuples): ``("plant", pid)``, ``("data", rows)`` (each row: the plant's
    telemetry, the D/A word, the lateness in us, the missed updates so far, the update),
    ``("fg", info)``, ``("error", message)``, ``("done", summary, trace)``.
    Messages in: ``"stop"``, ``("force_shift", shift)`` (a new FG, as FEEL's shift),
    ``("plant", path)`` (a pickled setup whose servo the plant takes: new parameters).
    """
    setup: LiveSetup = pickle.loads(setup_bytes)
    rows: list = []

    def control(k):
        if k % 10 == 0 and conn.poll():
            msg = conn.recv()
            if msg == "stop":
                return "stop"
            if isinstance(msg, tuple) and msg[0] == "force_shift":
                # checked by the server (force_shift_for): a parameter set's checks can
                # take seconds, which here would be seconds of missed updates
                conn.send(("fg", {"force_shift": msg[1], **fg_info(setup, msg[1])}))
                return ("force_shift", int(msg[1]))
            if isinstance(msg, tuple) and msg[0] == "plant":
                conn.send(("plant_changed", k))
                return ("plant", msg[1])
        return None

    def telemetry(k, tele, word, late_us, missed):
        rows.append([*tele, word, late_us, missed, k])
        if len(rows) >= ROWS_PER_MESSAGE:
            conn.send(("data", list(rows)))
            rows.clear()

    try:
        result = run_live(setup, pace=pace, control=control, telemetry=telemetry,
                          on_start=lambda proc: conn.send(("plant", proc.pid)))
    except HydroservoError as exc:
        conn.send(("error", str(exc)))
        return
    if rows:
        conn.send(("data", list(rows)))
    summary = {"pacing": result.pacing, "metrics": result.metrics()}
    conn.send(("done", summary, {k: v.tolist() for k, v in result.trace().items()}))


def fg_info(setup: LiveSetup, shift: int) -> dict:
    """The FG a force shift realises and the steady contact force it gives (rate / FG)."""
    return {"fg_realised": physical_fg(setup.interface, shift),
            "steady_force_expected_lb": setup.steady_force_lb(shift)}


class Session:
    """A running :func:`session_main` process, its pipe and a thread reading it.

    Parameters
    ----------
    setup : LiveSetup
    on_message : callable
        Called (from the reading thread) with each message the session sends.
    """

    def __init__(self, setup: LiveSetup, on_message, pace: bool = True):
        ctx = multiprocessing.get_context("spawn")
        self.setup = setup
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=session_main, args=(pickle.dumps(setup), child,
                                                              pace), daemon=True)
        self.process.start()
        child.close()
        self.plant_pid = None
        self.on_message = on_message
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self):
        while True:
            try:
                msg = self.conn.recv()
            except (EOFError, OSError):
                self.on_message(("ended",))
                return
            if msg[0] == "plant":
                self.plant_pid = msg[1]
            self.on_message(msg)

    @property
    def running(self) -> bool:
        return self.process.is_alive()

    def send(self, msg) -> None:
        """An order for the session (ignored once it has ended)."""
        try:
            self.conn.send(msg)
        except (OSError, BrokenPipeError):
            pass

    def stop(self, timeout_s: float = 5.0) -> None:
        """Ask the run to stop, wait for its process, end it if it does not."""
        self.send("stop")
        self.process.join(timeout_s)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(1.0)
        deadline = time.monotonic() + 1.0
        while self.reader.is_alive() and time.monotonic() < deadline:
            time.sleep(0.01)

