"""LocalEngine against a real grasp-server: the same requests give the same response messages and
result arrays (bit for bit) and the same errors, since both run the service's own methods
(server/unary_methods.h); and an install without the compiled engine says so."""
import json
import os
import threading
import time

import numpy as np
import pytest

import grasp_client
from conftest import ROOT
from grasp_client import GraspClient, GraspError, LocalEngine, load_batch
from grasp_client._stubs import grasp_service_pb2 as pb

PAPER = ROOT / "data" / "paper-experiment.json"

if os.environ.get("GRASP_SANITIZED"):
    # The sanitize preset builds no engine (client/CMakeLists.txt); one of another build in the
    # source tree is not this build's code.
    pytest.skip("the sanitized build has no LocalEngine", allow_module_level=True)


@pytest.fixture(scope="module")
def engine():
    with LocalEngine() as e:
        yield e


@pytest.fixture(scope="module")
def client(shared_server):
    with GraspClient(shared_server.address, deadline_s=120) as c:
        yield c


def test_the_paper_experiment_evaluates_identically(engine, client):
    request = load_batch(str(PAPER))
    assert len(request.conditions) == 47
    local, remote = engine.evaluate_message(request), client.evaluate_message(request)
    assert local == remote  # every result and the summary, bit for bit
    assert local.summary.solved_count == 47
    a, b = engine.evaluate(str(PAPER)), client.evaluate(str(PAPER))
    assert type(a) is type(b) and a.response == b.response and a.ids == b.ids
    for name in ("ok", "stable", "forces", "grip_force", "focus", "angular_errors"):
        x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        assert x.shape == y.shape and x.dtype == y.dtype, name
        assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), name


def test_chunks_and_threads_change_nothing(engine):
    request = load_batch(str(PAPER))
    whole = engine.evaluate_message(request)
    seen = []
    with LocalEngine(threads=1, chunk_size=10) as single:
        chunked = single.evaluate_message(request, progress=lambda done, total: seen.append((done, total)))
    assert list(chunked.results) == list(whole.results)
    assert seen[-1] == (5, 5)
    assert (chunked.summary.solved_count, chunked.summary.stable_count) == (47, whole.summary.stable_count)


def test_a_call_lets_other_python_threads_run():
    """The engine releases the GIL while it computes: the longest pause of a Python loop beside a
    call of about 0.4 s is far shorter than the call (with the GIL held it would be all of it)."""
    paper = load_batch(str(PAPER))
    big = pb.EvaluateConditionsRequest(options=paper.options)
    for k in range(40):
        for c in paper.conditions:
            big.conditions.add().CopyFrom(c)
            big.conditions[-1].id = f"{c.id}-{k}"
    with LocalEngine(threads=1) as single:
        worker = threading.Thread(target=single.evaluate_message, args=(big,))
        started = last = time.perf_counter()
        longest = 0.0
        worker.start()
        while worker.is_alive():
            now = time.perf_counter()
            longest, last = max(longest, now - last), now
        took = time.perf_counter() - started
    assert took > 0.1, took
    assert longest < took / 4, (longest, took)


def test_one_condition_predicts_identically(engine, client):
    batch = load_batch(str(PAPER))
    condition = batch.conditions[3].condition
    request = pb.PredictGraspRequest(condition=condition)
    assert engine.predict_message(request) == client.predict_message(request)
    # with the batch's options (a one-condition batch), and the result types
    local, remote = engine.predict(condition, options=batch.options), client.predict(condition, options=batch.options)
    assert type(local) is type(remote) and local.message == remote.message
    assert np.array_equal(local.forces, remote.forces) and np.array_equal(local.joint_torques, remote.joint_torques)
    assert (local.grip_force, local.stable) == (remote.grip_force, remote.stable)
    assert engine.predict_batch_condition(batch, 5).message == client.predict_batch_condition(batch, 5).message


def test_sweep_focus_map_and_fit_are_identical(engine, client):
    batch = load_batch(str(PAPER))
    condition = batch.conditions[0].condition
    sweep = pb.SweepGripForceRequest(condition=condition, grip_forces_n=[1.0, 2.5, 5.0, 10.0])
    assert engine._call("SweepGripForce", sweep) == client._call("SweepGripForce", sweep)
    contacts = list(condition.contacts)
    grid = {"u_min_m": -0.05, "u_max_m": 0.05, "v_min_m": -0.08, "v_max_m": 0.04, "u_count": 30, "v_count": 20}
    assert np.array_equal(engine.valid_focus_map(contacts, grid).cells, client.valid_focus_map(contacts, grid).cells)
    # a small fit: observed forces from the predictions, two weights free, few evaluations
    generated = engine.evaluate_message(batch)
    fit_batch = pb.EvaluateConditionsRequest()
    fit_batch.CopyFrom(batch)
    del fit_batch.conditions[12:]
    for c, r in zip(fit_batch.conditions, generated.results):
        c.observed.forces_n.extend(f.force_n for f in r.prediction.fingers)
    fit_batch.options.weights.preset = grasp_client._stubs.types_pb2.WEIGHT_PRESET_KB
    local = engine.fit_weights(fit_batch, free_joints=[4, 5], max_evaluations_per_start=15)
    remote = client.fit_weights(fit_batch, free_joints=[4, 5], max_evaluations_per_start=15)
    assert local.message == remote.message
    assert np.array_equal(local.weights, remote.weights) and local.mean_error == remote.mean_error


def raised(call):
    with pytest.raises(GraspError) as error:
        call()
    e = error.value
    return e.code, e.message, e.violations, e.reason, e.metadata


def test_an_invalid_request_raises_the_same_error(engine, client):
    with open(PAPER) as f:
        batch = json.load(f)
    batch["options"]["gripForceN"] = -5.0
    batch["options"]["objectWeightN"] = "NaN"
    local, remote = raised(lambda: engine.evaluate(batch)), raised(lambda: client.evaluate(batch))
    assert local == remote
    code, message, violations, reason, metadata = local
    assert code.name == "INVALID_ARGUMENT" and reason == "INVALID_FIELDS"
    assert [f for f, _ in violations] == ["options.object_weight_n", "options.grip_force_n"]
    condition = batch["conditions"][2]["condition"]
    condition["contacts"][1]["frictionCoefficient"] = -1.0
    condition["contacts"][0]["normal"] = {"x": 0.0, "y": 0.0, "z": 0.0}
    local, remote = raised(lambda: engine.predict(condition)), raised(lambda: client.predict(condition))
    assert local == remote
    assert len(local[2]) >= 2 and "condition.contacts[1].friction_coefficient" in [f for f, _ in local[2]]
    # a condition the batch refuses alone is a failed result, the same in both
    batch = load_batch(str(PAPER))
    batch.conditions[2].condition.contacts[1].friction_coefficient = -1.0
    local_batch = engine.evaluate_message(batch)
    assert local_batch == client.evaluate_message(batch) and local_batch.results[2].status.code == 3


def test_bytes_that_do_not_parse_and_unknown_methods(engine):
    code, message, details, response = engine._engine.call("PredictGrasp", b"\x0a\x02\x08")
    error = GraspError.from_status(code, message, details)
    assert error.code.name == "INVALID_ARGUMENT" and error.reason == "MALFORMED_REQUEST"
    assert "not a valid grasp.v1.PredictGraspRequest" in error.message and response == b""
    code, message, _, _ = engine._engine.call("Nothing", b"")
    assert GraspError.from_status(code, message).code.name == "UNIMPLEMENTED"
    assert engine.health()


def test_an_install_without_the_engine_says_so(monkeypatch):
    import grasp_client.local_engine as local_engine
    assert grasp_client.local_engine_available()
    monkeypatch.setattr(local_engine, "_engine", None)
    monkeypatch.setattr(local_engine, "_ENGINE_ERROR", "no module named grasp_client._engine")
    assert not grasp_client.local_engine_available()
    with pytest.raises(RuntimeError, match="unavailable in this install.*pip install"):
        LocalEngine()
