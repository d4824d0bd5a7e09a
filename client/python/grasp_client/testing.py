"""A grasp-server of your own for your tests: started on a free loopback port, stopped afterwards.

    from grasp_client.testing import local_server
    with local_server() as server:       # grasp-server: the argument, GRASP_SERVER_BIN, or PATH
        server.address                   # "127.0.0.1:PORT", SERVING
        server.client.predict(...)       # a GraspClient connected to it

In pytest, the fixture `grasp_server` (one server for the test session) is the same object; make it
yours by importing it into your conftest.py:

    from grasp_client.testing import grasp_server  # noqa: F401

examples/pytest-local-server is such a project, run by grasp's own tests (docs/python.md).
"""
import contextlib
import os
import shutil
import signal
import subprocess
import tempfile
import time
from typing import Iterator, Optional, Sequence

from .client import GraspClient, GraspError

SERVER_ENV = "GRASP_SERVER_BIN"


class ServerNotFound(FileNotFoundError):
    """No grasp-server binary: none given, GRASP_SERVER_BIN unset and none on PATH, or not executable."""


def find_server(binary: Optional[str] = None) -> str:
    """The grasp-server to run: `binary`, else $GRASP_SERVER_BIN, else grasp-server on PATH."""
    if binary is None:
        binary = os.environ.get(SERVER_ENV) or None
    if binary is None:
        found = shutil.which("grasp-server")
        if found is None:
            raise ServerNotFound(f"no grasp-server: pass its path, set {SERVER_ENV}, or put it on PATH "
                                 "(it is built as build/<preset>/server/grasp-server)")
        return found
    if not (os.path.isfile(binary) and os.access(binary, os.X_OK)):
        raise ServerNotFound(f"grasp-server {binary!r} is not an executable file")
    return binary


class LocalServer:
    """A running grasp-server: address ("127.0.0.1:PORT"), port, process (subprocess.Popen), client
    (a GraspClient connected to it) and stop()."""

    def __init__(self, binary: str, args: Sequence[str], timeout_s: float, log_level: str):
        self._dir = tempfile.mkdtemp(prefix="grasp-server-")
        port_file = os.path.join(self._dir, "port")
        # The server reads GRASP_* settings from the environment: the caller's (an auth token, say)
        # would make a server other than the one asked for. Its settings are the arguments alone.
        env = {k: v for k, v in os.environ.items() if not k.startswith("GRASP_")}
        self.process = subprocess.Popen(
            [binary, "--address", "127.0.0.1:0", "--port-file", port_file, "--metrics-address", "", "--http-address", "",
             "--log-level", log_level, *args], env=env, stdin=subprocess.DEVNULL)
        self.port = 0
        self.address = ""
        self.client: Optional[GraspClient] = None
        self.stop_timeout_s = timeout_s
        try:
            self._wait_until_serving(port_file, time.monotonic() + timeout_s)
        except BaseException:
            self.stop()
            raise

    def _wait_until_serving(self, port_file: str, deadline: float):
        while not self.port:
            self._check_running()
            try:
                with open(port_file) as f:
                    self.port = int(f.read().strip() or 0)
            except (OSError, ValueError):
                pass
            if not self.port:
                if time.monotonic() > deadline:
                    raise TimeoutError("grasp-server did not report its port (--port-file) in time")
                time.sleep(0.02)
        self.address = f"127.0.0.1:{self.port}"
        self.client = GraspClient(self.address, deadline_s=5.0)
        while True:
            self._check_running()
            try:
                if self.client.health():
                    return
            except GraspError:
                pass
            if time.monotonic() > deadline:
                raise TimeoutError(f"grasp-server at {self.address} did not answer SERVING in time")
            time.sleep(0.05)

    def _check_running(self):
        if self.process.poll() is not None:
            raise RuntimeError(f"grasp-server exited with status {self.process.returncode} while starting "
                               "(its stderr says why)")

    def stop(self):
        """SIGTERM (the server drains and exits), then SIGKILL if it has not exited in time."""
        if self.client is not None:
            self.client.close()
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(self.stop_timeout_s)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        shutil.rmtree(self._dir, ignore_errors=True)


@contextlib.contextmanager
def local_server(binary: Optional[str] = None, *, args: Sequence[str] = (), timeout_s: float = 30.0,
                 log_level: str = "warn") -> Iterator[LocalServer]:
    """Starts grasp-server on 127.0.0.1 at a port the system picks (--address 127.0.0.1:0
    --port-file), without metrics or the HTTP port, yields it once its health says SERVING, and stops it on exit.

    binary: its path (default: GRASP_SERVER_BIN, else grasp-server on PATH; ServerNotFound when
    none). args: more flags, e.g. ("--threads", "1"). timeout_s: to start, and to exit after SIGTERM
    before SIGKILL. The server's stderr is the caller's (pytest shows it with a failing test);
    GRASP_* variables of the environment are not passed on."""
    server = LocalServer(find_server(binary), list(args), timeout_s, log_level)
    try:
        yield server
    finally:
        server.stop()


try:
    import pytest
except ImportError:  # grasp_client does not need pytest; the fixture exists where pytest does
    pytest = None

if pytest is not None:
    @pytest.fixture(scope="session")
    def grasp_server():
        """A grasp-server for the test session (local_server()): .address, .client."""
        with local_server() as server:
            yield server
