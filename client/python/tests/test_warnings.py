"""Warnings reach the Python client: on each prediction, in the batch table and the CLI."""
import copy
import json
import subprocess
import sys

from conftest import ROOT, example_batch_dict

from grasp_client import GraspClient


def unloaded_batch():
    batch = example_batch_dict()
    batch["options"].pop("gripForceN", None)
    batch["options"]["gravity"] = False
    for c in batch["conditions"]:
        for key in ("gripForceN", "objectWeight", "externalWrench"):
            c["condition"].pop(key, None)
    return batch


def test_predictions_and_the_batch_table_carry_the_warnings(shared_server):
    batch = unloaded_batch()
    with GraspClient(shared_server.address) as client:
        result = client.evaluate(batch)
        single = client.predict(batch["conditions"][0]["condition"])
        loaded = client.predict(batch["conditions"][0]["condition"], options=example_batch_dict()["options"])
    assert [w["reason"] for w in single.warnings] == ["WARNING_REASON_NO_LOAD"]
    assert loaded.warnings == []
    n = len(batch["conditions"])
    assert all(r.prediction.warnings[0]["reason"] == "WARNING_REASON_NO_LOAD" for r in result.results)
    assert f"warnings   {n} conditions (no load {n})" in result.summary_table()


def test_the_command_line_prints_them(shared_server, tmp_path):
    condition = copy.deepcopy(unloaded_batch()["conditions"][0]["condition"])
    normal = condition["contacts"][1]["normal"]
    for axis in normal:
        normal[axis] *= 1.0004
    condition["objectWeight"] = {"weightN": 2.0}
    path = tmp_path / "condition.json"
    path.write_text(json.dumps({"condition": condition}))
    run = subprocess.run([sys.executable, "-m", "grasp_client", "--address", shared_server.address, "predict",
                          str(path)], capture_output=True, text=True, cwd=str(ROOT / "client" / "python"))
    assert run.returncode == 0, run.stderr
    assert "warning (normal normalised): contacts[1].normal: normalised: |n| was 1.0004" in run.stdout, run.stdout
