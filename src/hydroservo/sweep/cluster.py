"""A sweep's chunks on dask.distributed: a local cluster of worker processes, or a
scheduler at an address; each chunk one task (``docs/sweeps.md``, "Scale-out").
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import functools
import os
import re
import socket
import sys
import uuid
from collections.abc import Callable

from ..errors import HydroservoError, SettingError

__all__ = ["CONNECT_TIMEOUT", "SchedulerLostError", "check_scheduler", "run_on_dask",
           "scheduler_address"]


class SchedulerLostError(HydroservoError):
    """The dask scheduler went away while a sweep ran on it (its chunks were cancelled)."""

#: How long to wait for a dask scheduler given by address, s: for its port to accept the
#: connection, and again for it to answer as a dask scheduler does.
CONNECT_TIMEOUT = 20.0

#: ``[tcp://]host:port``; the host a name, an IPv4 address or an IPv6 one in brackets.
_ADDRESS = re.compile(r"(?:(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*)://)?"
                      r"(?P<host>\[[0-9A-Fa-f:.]+\]|[^\s:/\[\]@]+)?(?::(?P<port>[^:/]*))?")


def scheduler_address(text: str) -> tuple[str, str, int]:
    """A ``--scheduler`` address checked: ``tcp://HOST:PORT`` (or ``HOST:PORT``).

    Parameters
    ----------
    text : str

    Returns
    -------
    address : str
        ``tcp://HOST:PORT``, as dask takes it.
    host : str
        The host, without the brackets of an IPv6 address.
    port : int

    Raises
    ------
    SettingError
        Naming the address and what is wrong: another scheme than tcp, no host, a host
        that is no host name, no port, or a port outside 1 .. 65535.

    Examples
    --------
    >>> scheduler_address("tcp://127.0.0.1:8786")
    ('tcp://127.0.0.1:8786', '127.0.0.1', 8786)
    >>> scheduler_address("localhost:8786")[0]
    'tcp://localhost:8786'
    """
    form = "give tcp://HOST:PORT (a dask scheduler listens on port 8786 unless told otherwise)"
    text = text.strip() if isinstance(text, str) else text
    match = _ADDRESS.fullmatch(text) if isinstance(text, str) else None
    if match is None or not match["host"]:
        raise SettingError(f"--scheduler {text!r}: not a scheduler address: {form}")
    scheme = (match["scheme"] or "tcp").lower()
    if scheme != "tcp":
        raise SettingError(f"--scheduler {text!r}: the {scheme}:// scheme is not supported "
                           f"here: {form}")
    if match["port"] is None:
        raise SettingError(f"--scheduler {text!r}: no port: {form}")
    port = match["port"]
    if not port.isdigit() or not 1 <= int(port[:6]) <= 65535:
        raise SettingError(f"--scheduler {text!r}: port {port!r} must be a whole number from "
                           f"1 to 65535: {form}")
    host = match["host"]
    name = host.strip("[]")
    if len(name) > 253 or any(len(label) > 63 for label in name.split(".")):
        raise SettingError(f"--scheduler {text[:80]!r}...: the host is not a host name (at "
                           "most 253 characters, 63 between dots)")
    return f"tcp://{host}:{int(port)}", name, int(port)


def check_scheduler(text: str, timeout_s: float | None = None) -> str:
    """Refuse a ``--scheduler`` that is not a dask scheduler answering within the time bound.

    Two steps, each bounded by ``timeout_s``: the port must accept a TCP connection (a
    refused port or an unknown host fails at once), then the server must answer dask's
    handshake and an ``identity`` request as a scheduler. dask's own connection waits
    for a handshake without a bound (a server that accepts and never answers would hang the
    sweep), and reads a server of another protocol's bytes as a frame length (an HTTP
    server's answer asked for 3 EiB): both are caught here, before a client is made.

    Parameters
    ----------
    text : str
        The address (:func:`scheduler_address`).
    timeout_s : float, optional
        Default :data:`CONNECT_TIMEOUT`.

    Returns
    -------
    str
        The address as dask takes it.

    Raises
    ------
    SettingError
        Naming the address and what went wrong.
    """
    address, host, port = scheduler_address(text)
    timeout_s = CONNECT_TIMEOUT if timeout_s is None else float(timeout_s)
    where = f"--scheduler {text!r}"
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            pass
    except (socket.gaierror, UnicodeError) as exc:  # UnicodeError: the IDNA codec's
        why = getattr(exc, "strerror", None) or str(exc)
        raise SettingError(f"{where}: cannot resolve the host {host!r} ({why})") from None
    except TimeoutError:
        raise SettingError(f"{where}: no answer from {host}:{port} within {timeout_s:g} s "
                           "(a firewall, or no such machine?)") from None
    except OSError as exc:
        raise SettingError(f"{where}: cannot connect to {host}:{port} "
                           f"({exc.strerror or exc}): is a dask scheduler running there?"
                           ) from None
    with concurrent.futures.ThreadPoolExecutor(1) as pool:  # whatever loop runs here
        job = pool.submit(asyncio.run, _identity(address, timeout_s))
        try:
            reply = job.result()
        except TimeoutError:
            raise SettingError(f"{where}: {host}:{port} accepted the connection but did not "
                               f"answer as a dask scheduler within {timeout_s:g} s") from None
        except Exception as exc:  # noqa: BLE001 - any other protocol fails its own way
            raise SettingError(f"{where}: {host}:{port} does not answer as a dask scheduler "
                               f"does ({type(exc).__name__}): is it another kind of server?"
                               ) from None
    kind = reply.get("type") if isinstance(reply, dict) else None
    if kind != "Scheduler":
        what = f"a dask {kind}" if isinstance(kind, str) else "not a dask scheduler"
        raise SettingError(f"{where}: {host}:{port} answers as {what}, not as the "
                           "scheduler: give the scheduler's address")
    return address


async def _identity(address: str, timeout_s: float):
    """dask's handshake and an ``identity`` request to ``address``, within ``timeout_s``."""
    from distributed.comm import connect

    async def ask():
        comm = await connect(address, timeout=timeout_s)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    return await asyncio.wait_for(ask(), timeout_s)


def run_on_dask(case_fn, chunks: list[list[dict]], workers: int | None, scheduler,
                done: Callable[[int, object], None]) -> None:
    """Run ``case_fn`` over the chunks on a dask cluster, one task a chunk.

    Parameters
    ----------
    case_fn : callable
        ``case_fn(chunk) -> rows or columns``, picklable (top-level or a partial of one).
    chunks : list of list of dict
        The chunks of cases.
    workers : int or None
        With no ``scheduler``: a ``LocalCluster`` of that many single-threaded worker
        processes, started and closed here.
    scheduler : str, distributed.Client or None
        A scheduler address (checked by :func:`check_scheduler`, connected to within
        :data:`CONNECT_TIMEOUT`, closed after), or a connected client (left open).
    done : callable
        ``done(i, result)`` for chunk ``i``, as each finishes (in the order they finish).

    Raises
    ------
    SettingError
        If the address is malformed, or no dask scheduler answers there in time.
    SchedulerLostError
        If the scheduler goes away while the chunks run (those that came back were handed
        to ``done`` already).
    Exception
        Whatever a chunk or ``done`` raises (the other chunks are cancelled).
    """
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        # One thread per worker process, and numba's threads too: the processes are the
        # parallelism (no oversubscription of the cores).
        single = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
                  "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0", env=single)
        client = Client(cluster)
        own_client = True
    elif isinstance(scheduler, str):
        address = check_scheduler(scheduler)
        try:
            client = Client(address, timeout=CONNECT_TIMEOUT)
        except OSError as exc:
            raise SettingError(f"--scheduler {scheduler!r}: cannot connect to a dask "
                               f"scheduler there ({exc})") from None
        own_client = True
    else:
        client, own_client = scheduler, False
    token = uuid.uuid4().hex[:8]
    on_worker = functools.partial(_chunk_on_worker, case_fn)
    lost = False
    try:
        # one graph for all the chunks, each chunk's cases opaque to dask
        futures = client.map(on_worker, [_Cases(chunk) for chunk in chunks],
                             key=[f"hydroservo-sweep-{token}-{i}" for i in range(len(chunks))],
                             pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        finished = 0
        try:
            # results with the iterator: a future's result() is a round trip of its own
            for future, rows in as_completed(futures, with_results=True):
                if future.status == "cancelled" or isinstance(rows, BaseException):
                    # a lost scheduler cancels every chunk at once (reason
                    # "scheduler-connection-lost"); dask hands the error as the result
                    lost = True
                    where = scheduler if isinstance(scheduler, str) else "the cluster's"
                    raise SchedulerLostError(
                        f"the dask scheduler {where} went away (or cancelled the sweep's "
                        f"chunks: {str(rows)[:120]}) after {finished} of {len(chunks)} "
                        "chunks had come back")
                done(index[future.key], rows)
                finished += 1
        except BaseException:
            with contextlib.suppress(Exception):
                client.cancel(futures)
            raise
    finally:
        if own_client:
            # closing a client whose scheduler is gone cancels its reconnection, which
            # dask logs as an error with a traceback: the sweep's own message says it
            with _quiet_client_logs(lost), contextlib.suppress(Exception):
                client.close(timeout=CONNECT_TIMEOUT)
        if cluster is not None:
            cluster.close()


@contextlib.contextmanager
def _quiet_client_logs(quiet: bool):
    """distributed's client loggers silenced in the block (when ``quiet``), then restored."""
    import logging

    loggers = [logging.getLogger(n) for n in ("distributed.client", "distributed.utils",
                                              "distributed.core")] if quiet else []
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels, strict=True):
            lg.setLevel(level)


class _Cases:
    """A chunk's case dicts as one argument that dask does not look inside: a list of
    dicts it walks dict by dict for futures, five calls a case, in the client."""

    def __init__(self, cases: list[dict]):
        self.cases = cases


def _chunk_on_worker(case_fn, chunk: _Cases):
    """``case_fn(chunk)`` on a dask worker, with numba's threads as the worker's
    ``NUMBA_NUM_THREADS`` says.

    numba reads that variable once, when it is imported. A nanny sets a LocalCluster's
    ``env`` in a spawned worker only after the worker has re-imported the driver's main
    module, and a main module that imports numba (a script, the benchmark) has then fixed
    numba's threads at the core count: every worker would run the engine's ``prange`` on
    all the cores, and two workers on two cores would fight over them (docs/sweeps.md,
    "Scale-out, measured"). ``numba.set_num_threads`` holds for the calling thread, the
    worker's task thread, which is why it is set here and not by ``client.run``.
    """
    threads = os.environ.get("NUMBA_NUM_THREADS", "")
    numba = sys.modules.get("numba")  # not imported yet: it will read the variable itself
    if numba is not None and threads.isdigit() and int(threads) >= 1:
        wanted = min(int(threads), numba.config.NUMBA_NUM_THREADS)
        if numba.get_num_threads() != wanted:
            numba.set_num_threads(wanted)
    return case_fn(chunk.cases)
