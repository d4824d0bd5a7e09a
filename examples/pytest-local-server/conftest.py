"""Your project's conftest.py: the fixture grasp_server, a grasp-server for the test session on a
free port (grasp-server from GRASP_SERVER_BIN or PATH), stopped when the session ends."""
from grasp_client.testing import grasp_server  # noqa: F401
