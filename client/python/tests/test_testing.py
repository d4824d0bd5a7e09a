"""grasp_client.testing: local_server() starts grasp-server on a free port, waits for SERVING, and
stops it (the process gone, the port closed); which binary, and the errors when there is none."""
import errno
import os
import socket

import pytest

from conftest import SERVER_BIN

from grasp_client.testing import ServerNotFound, find_server, local_server

TRIPOD = {"contacts": [{"positionM": {"y": -0.035}, "normal": {"y": 1.0}, "frictionCoefficient": 1.0},
                       {"positionM": {"x": -0.021, "y": 0.02}, "normal": {"x": 0.72413793, "y": -0.68965517},
                        "frictionCoefficient": 1.0},
                       {"positionM": {"x": 0.021, "y": 0.02}, "normal": {"x": -0.72413793, "y": -0.68965517},
                        "frictionCoefficient": 1.0}],
          "weights": {"preset": "WEIGHT_PRESET_KH"}, "gripForceN": 5.0}


def refused(port):
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) in (errno.ECONNREFUSED,)


def test_starts_serving_on_a_free_port_and_stops():
    with local_server(SERVER_BIN) as server, local_server(SERVER_BIN) as other:
        assert server.client.health() and other.client.health()
        assert server.address == f"127.0.0.1:{server.port}" and server.port != other.port
        assert not refused(server.port)
        process = server.process
    assert process.returncode == 0, "SIGTERM drains and exits 0"
    assert not os.path.exists(f"/proc/{process.pid}"), "the process is still there"
    assert refused(server.port) and refused(other.port), "something still listens on the port"


def test_the_binary_comes_from_the_argument_the_environment_or_path(monkeypatch, tmp_path):
    monkeypatch.setenv("GRASP_SERVER_BIN", SERVER_BIN)
    assert find_server() == SERVER_BIN
    assert find_server("/bin/true") == "/bin/true"
    monkeypatch.delenv("GRASP_SERVER_BIN")
    (tmp_path / "grasp-server").symlink_to(SERVER_BIN)
    monkeypatch.setenv("PATH", str(tmp_path))
    assert find_server() == str(tmp_path / "grasp-server")
    with local_server() as server:
        assert server.client.health()


def test_no_binary_is_a_clear_error(monkeypatch, tmp_path):
    monkeypatch.delenv("GRASP_SERVER_BIN", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(ServerNotFound, match="pass its path, set GRASP_SERVER_BIN, or put it on PATH"):
        with local_server():
            pass
    with pytest.raises(ServerNotFound, match="'/nonexistent/grasp-server' is not an executable file"):
        with local_server("/nonexistent/grasp-server"):
            pass
    monkeypatch.setenv("GRASP_SERVER_BIN", str(tmp_path / "missing"))
    with pytest.raises(ServerNotFound, match="missing' is not an executable file"):
        find_server()


def test_a_server_that_exits_while_starting_is_an_error():
    with pytest.raises(RuntimeError, match="grasp-server exited with status 2 while starting"):
        with local_server(SERVER_BIN, args=("--no-such-flag", "1")):
            pass


def test_the_callers_grasp_settings_do_not_reach_the_server(monkeypatch):
    # A token in the environment would make the server refuse calls without it.
    monkeypatch.setenv("GRASP_AUTH_TOKEN", "secret")
    with local_server(SERVER_BIN) as server:
        assert server.client.predict(TRIPOD).grip_force == pytest.approx(5.0)
