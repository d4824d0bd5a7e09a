"""data/example-batch.json, the demo's batch: its observed forces are the virtual-finger stand-in,
labelled so, written by scripts/make-example-batch, and its summary is a real goodness of fit."""
import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import EXAMPLE_BATCH, ROOT, SERVER_BIN, example_batch_dict

from grasp_client import GraspClient, load_batch
from grasp_client._stubs import types_pb2


def test_every_condition_carries_the_labelled_stand_in():
    batch = example_batch_dict()
    assert len(batch["conditions"]) == 15
    for c in batch["conditions"]:
        assert len(c["observed"]["forcesN"]) == 3, c["id"]
        source = c["observed"]["source"]
        assert "STAND-IN, not measurements" in source and "MODEL_VIRTUAL_FINGER" in source, c["id"]


def test_the_file_is_what_the_script_writes(tmp_path):
    out = tmp_path / "batch.json"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "make-example-batch"), "--server", SERVER_BIN,
                    "--out", str(out)], check=True, capture_output=True, text=True)
    written, bundled = json.loads(out.read_text()), example_batch_dict()
    assert written["options"] == bundled["options"]
    assert [c["id"] for c in written["conditions"]] == [c["id"] for c in bundled["conditions"]]
    for w, b in zip(written["conditions"], bundled["conditions"]):
        assert w["condition"] == b["condition"], w["id"]
        assert w["observed"]["source"] == b["observed"]["source"]
        # The same forces to rounding (another build of the server may differ in the last bits).
        for fw, fb in zip(w["observed"]["forcesN"], b["observed"]["forcesN"]):
            assert [fw[a] for a in "xyz"] == pytest.approx([fb[a] for a in "xyz"], abs=1e-9), w["id"]


def test_the_observations_are_the_virtual_finger_predictions_and_the_fit_is_real(shared_server):
    batch = load_batch(str(EXAMPLE_BATCH))
    observed = np.array([[[f.x, f.y, f.z] for f in c.observed.forces_n] for c in batch.conditions])
    with GraspClient(shared_server.address) as client:
        fit = client.evaluate(batch)  # minimum torque, Kh, against the stand-in: the demo's summary
        stand_in = load_batch(str(EXAMPLE_BATCH))
        stand_in.options.model = types_pb2.MODEL_VIRTUAL_FINGER
        itself = client.evaluate(stand_in)
    # Independent of the summary: the stand-in model reproduces the file's forces, so it scores 0.
    assert np.allclose(itself.forces, observed, atol=1e-9)
    assert np.nanmax(itself.angular_errors) < 1e-6
    # Minimum torque against it: 45 finger forces compared, a mean error that is neither 0 nor unset,
    # and the summary's mean equal to the mean of the per-condition errors.
    overall = fit.summary.overall
    assert overall.count == 45 and overall.HasField("mean_rad") and overall.HasField("sd_rad")
    assert overall.mean_rad == pytest.approx(np.nanmean(fit.angular_errors), rel=1e-12)
    assert 0.0 < overall.mean_rad < np.pi / 2
    # The stand-in's forces balance (no external load in this batch) and are not zero.
    assert np.allclose(observed.sum(axis=1), 0.0, atol=1e-9)
    assert np.all(np.linalg.norm(observed, axis=2) > 0.1)
