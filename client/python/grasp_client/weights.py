"""Builders of the grasp.v1 Weights message (as dicts for the JSON mapping)."""
from typing import Sequence

import numpy as np


def _twelve(values: Sequence[float], name: str) -> list:
    v = np.asarray(values, dtype=float).reshape(-1)
    if v.shape != (12,) or not np.all(np.isfinite(v)) or not np.all(v > 0):
        raise ValueError(f"{name}: need 12 finite positive weights (thumb 1..4, index 1..4, middle 1..4), got {values!r}")
    return [float(x) for x in v]


def custom_weights(values: Sequence[float]) -> dict:
    """K's diagonal, the same for both signs of the torque."""
    return {"custom": {"values": _twelve(values, "values")}}


def sign_dependent_weights(positive_torque: Sequence[float], negative_torque: Sequence[float]) -> dict:
    """K depending on the sign of each joint torque (paper section 5): `positive_torque` where
    tau_j >= 0 (flexion at the flexion joints of the default hand), `negative_torque` where tau_j < 0."""
    return {"signDependent": {"positiveTorque": _twelve(positive_torque, "positive_torque"),
                              "negativeTorque": _twelve(negative_torque, "negative_torque")}}
