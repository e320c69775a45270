"""The browser rig: a FastAPI app with the page, one websocket for live data, downloads.

``hydroservo serve`` runs :func:`serve_forever`. The page (``data/live/index.html``, with
uPlot shipped beside it so that it works offline) opens one websocket; over it the page
starts and stops a run and changes FG, and receives the plant's telemetry, the pacing and
every error, in the words the command line uses (``docs/live.md``).
"""


import asyncio
import errno
import pickle
import socket
import tempfile
import threading
from pathlib import Path

from ..catalog import BUILTIN_SETS
from ..errors import HydroservoError
from ..files import write_traces
from ..sim.simulate import kernel_arguments
from .scenarios import COMPUTERS, LIVE_FAULTS, SCENARIOS, force_shift_for, live_setup
from .session import Session, fg_info

__all__ = ["PAGE_FILES", "TWIN_WORDS", "Rig", "check_port", "create_app", "serve_forever"]

#: The parameters the twin's computer holds as words (its software loops' gains), which a
#: change of the plant's parameters while running cannot reach.
TWIN_WORDS = ("PG", "TG", "wF", "wD", "wG")

STATIC = Path(__file__).resolve().parents[1] / "data" / "live"
#: The page's files, by the name the page asks for, and their media types.
PAGE_FILES = {"index.html": "text/html", "app.js": "text/javascript",
              "uPlot.iife.min.js": "text/javascript", "uPlot.min.css": "text/css",
              "uPlot.LICENSE": "text/plain"}


class Rig:
    """The one live run a server drives (a second start stops the first)."""

    def __init__(self):
        self.session: Session | None = None
        self.last_trace: dict | None = None
        self.last_summary: dict | None = None
        self.lock = threading.Lock()

    def start(self, request: dict, send) -> dict:
        """Check a start request (as ``hydroservo live`` checks its options), start it.

        Raises
        ------
        HydroservoError
            The CLI's message for the same input.
        """
        if not isinstance(request.get("sets", {}), dict):
            raise HydroservoError("sets must be an object of name: value")
        sets = dict(request.get("sets") or {})
        if request.get("FG") not in (None, ""):
            sets["FG"] = request["FG"]
        setup = live_setup(str(request.get("scenario", "collision")),
                           request.get("params") or None, sets,
                           request.get("duration_s", 10.0),
                           str(request.get("computer") or "feel"))
        self.stop()

        def on_message(msg):
            if msg[0] == "done":
                self.last_summary, self.last_trace = msg[1], msg[2]
            send(msg)

        with self.lock:
            self.session = Session(setup, on_message, pace=not request.get("no_pace"))
        return {"scenario": setup.scenario, "computer": setup.computer,
                "params": setup.params.name,
                "duration_s": setup.duration_s, "barrier_rad": setup.barrier_rad,
                "rate": setup.rate, "fault": setup.fault,
                "update_hz": setup.interface.update_hz,
                **fg_info(setup, setup.interface.force_shift)}

    def change_plant(self, sets: dict) -> dict:
        """New plant parameters for the running servo (the page's settings while it runs).

        Checked as a start with the run's settings and these on top would be (the same
        messages); the model is built here first, so that its tables are in the disk
        caches when the plant's process takes it between two updates.

        Raises
        ------
        HydroservoError
            No run, or the CLI's message for the same input.
        """
        session = self.session
        if session is None or not session.running:
            raise HydroservoError("no run is going on: start one first")
        if not isinstance(sets, dict):
            raise HydroservoError("sets must be an object of name: value")
        old = session.setup
        words = sorted(set(sets) & set(TWIN_WORDS)) if old.computer == "twin" else []
        if words:  # the twin's loop gains are FEEL2's table: its plant has no such term
            raise HydroservoError(f"with the twin, {', '.join(words)} are the computer's "
                                  "words (FEEL2's table, built at START): they apply at the "
                                  "next start")
        new = live_setup(old.scenario, old.params_spec, {**old.overrides, **sets},
                         old.duration_s, old.computer)
        sc = new.scenario_object()
        running = old.scenario_object().model
        if sc.model.states + sc.model.inputs != running.states + running.inputs \
                or len(sc.model.modes) != len(running.modes):
            raise HydroservoError("these settings change the plant's structure (its limits "
                                  "or its kind): they apply at the next start")
        kernel_arguments(sc.model, sc.step_s, sc.schedule)
        folder = tempfile.mkdtemp(prefix="hydroservo-plant-")
        path = Path(folder) / "setup.pickle"
        path.write_bytes(pickle.dumps(new))
        session.send(("plant", str(path)))
        return {"type": "plant_sent", "sets": sets}

    def stop(self) -> None:
        """Stop the run, if one goes on (its process ends; nothing is left running)."""
        with self.lock:
            session, self.session = self.session, None
        if session is not None:
            session.stop()

    @property
    def running(self) -> bool:
        s = self.session
        return s is not None and s.running


def create_app(rig: Rig | None = None):
    """The FastAPI application (fastapi is imported here: the ``live`` extra)."""
    from fastapi import FastAPI, HTTPException, WebSocket, WebSocketDisconnect
    from fastapi.responses import FileResponse, JSONResponse, Response

    rig = rig or Rig()
    app = FastAPI(title="hydroservo live rig")
    app.state.rig = rig

    @app.get("/")
    def page():
        return Response((STATIC / "index.html").read_bytes(), media_type="text/html")

    @app.get("/static/{name}")
    def static(name: str):
        if name not in PAGE_FILES:
            raise HTTPException(404, f"no file {name!r}")
        return Response((STATIC / name).read_bytes(), media_type=PAGE_FILES[name])

    @app.get("/api/options")
    def page_options():
        return {"scenarios": {k: v[0] for k, v in SCENARIOS.items()},
                "params": list(BUILTIN_SETS), "faults": list(LIVE_FAULTS),
                "computers": dict(COMPUTERS)}

    @app.get("/api/status")
    def status():
        s = rig.session
        return {"running": rig.running, "plant_pid": s.plant_pid if s else None,
                "summary": rig.last_summary}

    @app.get("/api/trace.{fmt}")
    def trace(fmt: str):
        if fmt not in ("csv", "parquet"):
            raise HTTPException(404, "the trace is saved as .csv or .parquet")
        if rig.last_trace is None:
            return JSONResponse({"error": "no run has ended yet: start one, then stop it"},
                                status_code=404)
        folder = Path(tempfile.mkdtemp(prefix="hydroservo-trace-"))
        path = write_traces(folder / f"live.{fmt}", {"live": rig.last_trace}, fmt)[0]
        return FileResponse(path, filename=f"hydroservo-live.{fmt}")

    @app.websocket("/ws")
    async def ws(socket_: WebSocket):
        await socket_.accept()
        loop = asyncio.get_running_loop()
        queue: asyncio.Queue = asyncio.Queue()

        def send(msg):  # from the session's reading thread
            try:
                loop.call_soon_threadsafe(queue.put_nowait, msg)
            except RuntimeError:  # the page and its loop are gone: nobody to tell
                pass

        async def pump():
            while True:
                msg = await queue.get()
                await socket_.send_json(_as_json(msg))

        pumping = asyncio.create_task(pump())
        try:
            while True:
                request = await socket_.receive_json()
                kind = request.get("type")
                try:
                    if kind == "start":
                        info = await loop.run_in_executor(None, rig.start, request, send)
                        await socket_.send_json({"type": "started", **info})
                    elif kind == "stop":
                        await loop.run_in_executor(None, rig.stop)
                    elif kind == "set":
                        if rig.session is None or not rig.running:
                            raise HydroservoError("no run is going on: start one first")
                        if "sets" in request:
                            sent = await loop.run_in_executor(None, rig.change_plant,
                                                              request["sets"])
                            await socket_.send_json(sent)
                        if "FG" in request:
                            shift = await loop.run_in_executor(
                                None, force_shift_for, request["FG"], rig.session.setup)
                            rig.session.send(("force_shift", shift))
                    else:
                        raise HydroservoError(f"unknown request type {kind!r}: start, stop "
                                              "or set")
                except HydroservoError as exc:
                    await socket_.send_json({"type": "error", "message": str(exc)})
        except WebSocketDisconnect:
            pass
        finally:
            # The page is gone (closed, reloaded): its run stops, its processes end. In a
            # thread of its own: a cancelled handler (the server shutting down) must not
            # cancel the stop.
            pumping.cancel()
            threading.Thread(target=rig.stop, daemon=True).start()

    return app


def _as_json(msg) -> dict:
    kind = msg[0]
    if kind == "data":
        return {"type": "data", "rows": msg[1]}
    if kind == "plant":
        return {"type": "plant", "pid": msg[1]}
    if kind == "fg":
        return {"type": "fg", **msg[1]}
    if kind == "error":
        return {"type": "error", "message": msg[1]}
    if kind == "plant_changed":
        return {"type": "plant_changed", "update": msg[1]}
    if kind == "done":
        return {"type": "stopped", **msg[1]}
    return {"type": "ended"}


def check_port(host: str, port: int) -> None:
    """Refuse a port another program holds, before the server starts.

    Raises
    ------
    HydroservoError
        Naming the port and the option to change it.
    """
    if not 0 < port < 65536:
        raise HydroservoError(f"--port {port}: must be from 1 to 65535")
    probe = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        probe.bind((host, port))
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            raise HydroservoError(f"port {port} on {host} is in use by another program: "
                                  "give another with --port") from None
        raise HydroservoError(f"cannot listen on {host}:{port}: {exc.strerror}") from None
    finally:
        probe.close()


def serve_forever(host: str = "127.0.0.1", port: int = 8529) -> None:
    """Serve the page until interrupted (uvicorn)."""
    check_port(host, port)
    try:
        import uvicorn
    except ImportError:
        raise HydroservoError("hydroservo serve needs the live extra: pip install "
                              "'hydroservo[live]'") from None
    print(f"the live rig: http://{host}:{port}/")
    uvicorn.run(create_app(), host=host, port=port, log_level="warning")
