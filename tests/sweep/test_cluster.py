"""``--scheduler``: a malformed address, a server that is not dask and one that never answers
end in a clear refusal within the connect bound, never a traceback or a hang."""

from __future__ import annotations

import socket
import threading
import time

import pytest
from typer.testing import CliRunner

from hydroservo.cli import app
from hydroservo.errors import SettingError
from hydroservo.sweep import cluster


@pytest.mark.parametrize("text, words", [
    ("tcp://localhost", "no port"), ("localhost", "no port"),
    ("tcp://localhost:", "port ''"), ("tcp://h:99999", "1 to 65535"),
    ("tcp://h:0", "1 to 65535"), ("tcp://h:87x6", "port '87x6'"),
    ("udp://h:8786", "udp:// scheme"), ("tcp://:8786", "not a scheduler address"),
    ("tcp://a b:8786", "not a scheduler address"), ("", "not a scheduler address"),
    ("tcp://" + "h" * 300 + ":1", "not a host name"),  # the fuzz suite: a UnicodeError
])
def test_a_malformed_address_is_refused_with_the_form(text, words):
    with pytest.raises(SettingError, match="--scheduler") as err:
        cluster.scheduler_address(text)
    assert words in str(err.value)
    assert "tcp://HOST:PORT" in str(err.value) or "host name" in str(err.value)


def test_well_formed_addresses():
    assert cluster.scheduler_address("tcp://127.0.0.1:8786") == \
        ("tcp://127.0.0.1:8786", "127.0.0.1", 8786)
    assert cluster.scheduler_address(" sched.local:18786 ")[0] == "tcp://sched.local:18786"
    assert cluster.scheduler_address("tcp://[::1]:8786")[1:] == ("::1", 8786)


class _Server:
    """A TCP server on 127.0.0.1 that answers every connection with ``reply`` (None: it
    accepts and never answers)."""

    def __init__(self, reply: bytes | None):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.port = self.sock.getsockname()[1]
        self.reply = reply
        self.held = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.held.append(conn)
            if self.reply is not None:
                conn.sendall(self.reply)

    def close(self):
        self.sock.close()
        for conn in self.held:
            conn.close()


@pytest.fixture
def http_server():
    server = _Server(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n" + b"\xff" * 64)
    yield server
    server.close()


@pytest.fixture
def silent_server():
    server = _Server(None)
    yield server
    server.close()


def test_a_server_of_another_protocol_is_refused(http_server):
    started = time.monotonic()
    with pytest.raises(SettingError, match="does not answer as a dask scheduler"):
        cluster.check_scheduler(f"tcp://127.0.0.1:{http_server.port}", timeout_s=5)
    assert time.monotonic() - started < 5


def test_a_server_that_never_answers_is_refused_after_the_bound(silent_server):
    started = time.monotonic()
    with pytest.raises(SettingError, match="did not answer as a dask scheduler within 1 s"):
        cluster.check_scheduler(f"tcp://127.0.0.1:{silent_server.port}", timeout_s=1)
    assert time.monotonic() - started < 4


def test_a_closed_port_is_refused_at_once():
    with socket.socket() as s:  # a port nothing listens on: bound, never listening
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        started = time.monotonic()
        with pytest.raises(SettingError, match="cannot connect to 127.0.0.1"):
            cluster.check_scheduler(f"tcp://127.0.0.1:{port}", timeout_s=5)
    assert time.monotonic() - started < 3


@pytest.mark.parametrize("address", ["tcp://localhost", "tcp://127.0.0.1:99999"])
def test_the_command_line_exits_2_on_a_malformed_scheduler(address):
    result = CliRunner().invoke(app, ["sweep", "gross-design", "--grid", "zeta=0.5:0.9:2",
                                      "--scheduler", address, "--no-progress"])
    assert result.exit_code == 2, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert "--scheduler" in result.stderr and "Traceback" not in result.output


def test_the_command_line_exits_2_on_a_silent_server(silent_server, monkeypatch):
    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT", 1.0)
    result = CliRunner().invoke(app, ["sweep", "gross-design", "--grid", "zeta=0.5:0.9:2",
                                      "--scheduler", f"tcp://127.0.0.1:{silent_server.port}",
                                      "--no-progress"])
    assert result.exit_code == 2, result.output
    assert "did not answer" in result.stderr
