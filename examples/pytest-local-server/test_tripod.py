"""Tests of your own code against a real grasp-server (the fixture of conftest.py)."""
import numpy as np
import pytest

from grasp_client.testing import local_server

# The paper's tripod: thumb opposite index and middle, 5 N of grip, weights Kh, no load.
TRIPOD = {
    "contacts": [
        {"positionM": {"x": 0.0, "y": -0.035, "z": 0.0}, "normal": {"x": 0.0, "y": 1.0, "z": 0.0},
         "frictionCoefficient": 1.0},
        {"positionM": {"x": -0.021, "y": 0.02, "z": 0.0}, "normal": {"x": 0.72413793, "y": -0.68965517, "z": 0.0},
         "frictionCoefficient": 1.0},
        {"positionM": {"x": 0.021, "y": 0.02, "z": 0.0}, "normal": {"x": -0.72413793, "y": -0.68965517, "z": 0.0},
         "frictionCoefficient": 1.0},
    ],
    "weights": {"preset": "WEIGHT_PRESET_KH"},
    "gripForceN": 5.0,
}


def test_the_fingers_squeeze_without_a_net_force(grasp_server):
    p = grasp_server.client.predict(TRIPOD)
    assert p.grip_force == pytest.approx(5.0)
    assert np.allclose(p.forces.sum(axis=0), 0.0, atol=1e-9)   # no load: the forces balance
    assert all(c["normal_force_n"] > 0 for c in p.constraints)  # every finger pushes


def test_a_server_of_its_own_with_other_flags():
    with local_server(args=("--threads", "1")) as server:
        assert server.client.health()
