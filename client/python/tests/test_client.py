"""The Python client against a real grasp-server."""
import copy
import math
import signal
import threading
import time

import numpy as np
import pytest
from google.protobuf import json_format

from conftest import EXAMPLE_BATCH, Server, assert_same_batch, example_batch_dict, in_process, large_batch_dict

import grasp_client
from grasp_client import GraspClient, GraspError, batch_from_csv, load_batch
from grasp_client._stubs import grasp_service_pb2 as pb


def test_evaluate_gives_the_servers_in_process_numbers(shared_server):
    batch = large_batch_dict(40)
    with GraspClient(shared_server.address) as client:
        result = client.evaluate(batch)
    expected = json_format.Parse(in_process(batch), pb.EvaluateConditionsResponse())
    assert result.response == expected
    assert result.forces.shape == (40, 3, 3)
    assert np.all(np.isfinite(result.angular_errors))
    assert result.summary.overall.count == 120


def test_predict_matches_the_batch_prediction(shared_server):
    batch = example_batch_dict()
    condition = dict(batch["conditions"][0]["condition"], weights={"preset": "WEIGHT_PRESET_KH"},
                     gripForceN=5.0)
    with GraspClient(shared_server.address) as client:
        single = client.predict(condition)
        result = client.evaluate(batch)
    assert np.array_equal(single.forces, result.results[0].prediction.forces)
    assert single.hand_jacobian.shape == (9, 12)
    # The hand's joints for drawing it, its fingertips at the contacts; a batch sends them when asked.
    contacts = np.array([[c["positionM"][a] for a in "xyz"] for c in condition["contacts"]])
    assert single.joint_positions.shape == (3, 5, 3)
    assert np.max(np.abs(single.joint_positions[:, 4, :] - contacts)) < 1e-9
    assert result.results[0].prediction.joint_positions is None
    asked = dict(batch, options=dict(batch.get("options", {}), includeJointPositions=True))
    with GraspClient(shared_server.address) as client:
        drawn = client.evaluate(asked)
    assert np.array_equal(drawn.results[0].prediction.joint_positions, single.joint_positions)
    assert math.isclose(single.grip_force, 5.0, rel_tol=1e-9)
    assert single.solver_status == "SOLVER_STATUS_CONVERGED"
    # Equilibrium without gravity: the forces sum to zero.
    assert np.allclose(single.forces.sum(axis=0), 0.0, atol=1e-9)


def test_chunked_batch_gives_exactly_the_unsplit_result(shared_server):
    batch = large_batch_dict(5000)
    for i, c in enumerate(batch["conditions"]):  # subjects over every chunk, and one late that sorts first
        c["subject"] = "A-late" if i >= 4200 and i % 5 == 0 else f"P{i % 7}"
    with GraspClient(shared_server.address, chunk_size=5000) as whole:
        expected = whole.evaluate(batch)
    progress = []
    with GraspClient(shared_server.address, chunk_size=650, max_in_flight=3) as split:
        chunked = split.evaluate(batch, progress=lambda done, total: progress.append((done, total)))
    assert_same_batch(chunked.response, expected.response)  # results bit for bit, summary to 1e-12
    merged = chunked.summary
    assert merged.overall.count == 15000 and merged.overall.sd_rad > 0.0
    assert progress[-1] == (8, 8)
    assert chunked.ids == [f"c{i}" for i in range(5000)]
    assert [s.subject for s in chunked.response.per_subject] == [f"P{i}" for i in range(7)] + ["A-late"]


def _statistics(values, with_m2=True):
    """A two-pass AngleStatistics message of `values`."""
    a = pb.AngleStatistics(count=len(values))
    if values:
        mean = sum(values) / len(values)
        m2 = sum((v - mean) ** 2 for v in values)
        a.mean_rad = mean
        a.sd_rad = math.sqrt(m2 / (len(values) - 1)) if len(values) > 1 else 0.0
        if with_m2:
            a.sum_squared_deviations_rad2 = m2
    return a


def test_merged_summaries_are_the_summary_of_the_union():
    import random
    rng = random.Random(4)
    values = [abs(rng.gauss(0.4, 0.05)) for _ in range(200)]
    for trial in range(50):
        cuts = sorted([0, len(values)] + [rng.randrange(len(values) + 1) for _ in range(rng.randrange(1, 10))])
        parts = [values[a:b] for a, b in zip(cuts, cuts[1:])]
        summaries = []
        for k, part in enumerate(parts):
            s = pb.BatchSummary(solved_count=len(part), stable_count=1, failed_count=2)
            # Every other part as an older server sends it, without M2.
            s.per_finger.extend([_statistics(part, with_m2=k % 2 == 0) for _ in range(3)])
            s.overall.CopyFrom(_statistics(part))
            summaries.append(s)
        merged = grasp_client.merge_summaries(summaries)
        whole = _statistics(values)
        for a in list(merged.per_finger) + [merged.overall]:
            assert a.count == 200
            assert a.mean_rad == pytest.approx(whole.mean_rad, rel=1e-12, abs=0.0)
            assert a.sd_rad == pytest.approx(whole.sd_rad, rel=1e-12, abs=0.0)
        assert merged.solved_count == 200
        assert (merged.stable_count, merged.failed_count) == (len(parts), 2 * len(parts))
    # No errors: count 0, mean and SD unset (no comparison, not a perfect fit of 0).
    empty = grasp_client.merge_summaries([pb.BatchSummary(), pb.BatchSummary()])
    assert empty.overall.count == 0
    assert not empty.overall.HasField("mean_rad") and not empty.overall.HasField("sd_rad")


def test_predict_with_the_batch_options_is_the_batch_prediction(shared_server):
    batch = load_batch(str(EXAMPLE_BATCH))  # Kh and the grip force 5 N come from its options only
    assert not batch.conditions[0].condition.HasField("grip_force_n")
    with GraspClient(shared_server.address) as client:
        result = client.evaluate(batch)
        alone = client.predict(batch.conditions[0].condition)
        with_options = client.predict(batch.conditions[0], options=batch.options)
        from_dicts = client.predict(json_format.MessageToDict(batch.conditions[0].condition),
                                    options=json_format.MessageToDict(batch.options))
        by_id = client.predict_batch_condition(batch, batch.conditions[3].id)
        by_index = client.predict_batch_condition(str(EXAMPLE_BATCH), 3)
        # The trap this guards against: alone, with no load and no grip force, every force is 0.
        assert np.all(alone.forces == 0.0)
        assert np.array_equal(with_options.forces, result.results[0].prediction.forces)
        assert np.array_equal(from_dicts.forces, result.results[0].prediction.forces)
        assert math.isclose(with_options.grip_force, 5.0, rel_tol=1e-9)
        assert np.array_equal(by_id.forces, result.results[3].prediction.forces)
        assert np.array_equal(by_index.forces, result.results[3].prediction.forces)
        # The average posture is the whole batch's: refused for one condition, computed whole here.
        average = pb.EvaluateConditionsRequest()
        average.CopyFrom(batch)
        average.options.posture_mode = pb.POSTURE_MODE_AVERAGE
        with pytest.raises(ValueError, match="average posture"):
            client.predict(average.conditions[0], options=average.options)
        whole = client.evaluate(average)
        assert np.array_equal(client.predict_batch_condition(average, 2).forces, whole.results[2].prediction.forces)
        with pytest.raises(ValueError, match="no condition with id"):
            client.predict_batch_condition(batch, "nonexistent")
        # A condition that fails in the batch raises, naming the field.
        broken = pb.BatchCondition()
        broken.condition.contacts.extend(batch.conditions[0].condition.contacts[:2])
        with pytest.raises(GraspError) as error:
            client.predict(broken, options=batch.options)
        assert error.value.code.name == "INVALID_ARGUMENT" and "contacts" in str(error.value.violations)


def test_summary_without_observed_forces_prints_a_dash_not_a_perfect_fit(shared_server):
    batch = example_batch_dict()
    for c in batch["conditions"]:
        c.pop("observed", None)
    with GraspClient(shared_server.address) as client:
        result = client.evaluate(batch)
    assert not result.summary.overall.HasField("mean_rad")  # the server leaves it unset
    rows = {line.split()[0]: line.split()[1:] for line in result.summary_table().splitlines()[2:]}
    assert set(rows) == {"thumb", "index", "middle", "overall"}
    for row in rows.values():
        assert row == ["0", "-", "-"]
    with GraspClient(shared_server.address) as client:
        observed = client.evaluate(example_batch_dict()).summary_table()
    overall = observed.splitlines()[-1].split()
    assert overall[:2] == ["overall", "45"] and float(overall[2]) > 0.0 and float(overall[3]) > 0.0


def test_command_line_exit_code_of_a_batch_with_failed_conditions(shared_server, tmp_path):
    import json
    import subprocess
    import sys
    from conftest import ROOT
    batch = example_batch_dict()
    batch["conditions"][1]["condition"]["contacts"] = batch["conditions"][1]["condition"]["contacts"][:2]
    path = tmp_path / "partial.json"
    path.write_text(json.dumps(batch))

    def run(*extra):
        return subprocess.run([sys.executable, "-m", "grasp_client", "--address", shared_server.address, "evaluate",
                               str(path), *extra], capture_output=True, text=True, cwd=str(ROOT / "client" / "python"))
    partial = run()
    assert partial.returncode == 4, partial.stderr
    assert "1 of 15 conditions failed" in partial.stderr and "solved 14" in partial.stdout
    assert run("--allow-partial").returncode == 0
    assert run("--json").returncode == 4
    assert run(str(EXAMPLE_BATCH)).returncode == 2  # usage: one batch only


def test_invalid_condition_error_names_the_field(shared_server):
    batch = example_batch_dict()
    condition = batch["conditions"][0]["condition"]
    condition["contacts"][1]["normal"] = {"x": 0.0, "y": 0.0, "z": 0.0}
    with GraspClient(shared_server.address) as client:
        with pytest.raises(GraspError) as error:
            client.predict(condition)
    assert error.value.code.name == "INVALID_ARGUMENT"
    assert error.value.violations[0][0] == "condition.contacts[1].normal"


def test_server_stopped_mid_batch_gives_a_clear_error_not_a_hang():
    server = Server("--threads", "1")
    try:
        client = GraspClient(server.address, chunk_size=200, max_in_flight=1, max_attempts=3)
        client.health()
        outcome = {}

        batch = large_batch_dict(30000)  # seconds of work on one thread, grip-constrained
        batch["options"]["gripForceN"] = 5.0

        def run():
            try:
                client.evaluate(batch)
                outcome["error"] = None
            except GraspError as e:
                outcome["error"] = e

        thread = threading.Thread(target=run)
        thread.start()
        time.sleep(0.4)
        assert thread.is_alive(), "the batch finished before the kill"
        server.process.kill()
        thread.join(30)
        assert not thread.is_alive(), "the client hangs"
        assert outcome["error"] is not None and outcome["error"].code.name == "UNAVAILABLE"
        assert "chunk" in str(outcome["error"])
    finally:
        server.stop()


def test_a_server_slow_to_answer_the_handshake_is_still_reached():
    """Stopped for 2.5 s (the kernel still accepts the TCP connection), the server is reached once
    it answers. With grpc.min_reconnect_backoff_ms at 100 (gRPC core's connection-attempt timeout)
    every attempt was cut ("tcp handshaker shutdown") and the call failed UNAVAILABLE in ~1.5 s."""
    server = Server()
    try:
        server.process.send_signal(signal.SIGSTOP)
        outcome = {}

        def run():
            with GraspClient(server.address, deadline_s=30.0) as client:
                try:
                    outcome["result"] = client.evaluate(large_batch_dict(3))
                except GraspError as e:
                    outcome["error"] = e

        thread = threading.Thread(target=run)
        thread.start()
        thread.join(2.5)
        server.process.send_signal(signal.SIGCONT)
        assert thread.is_alive(), f"gave up while the server was stopped: {outcome.get('error')}"
        thread.join(30)
        assert "error" not in outcome, outcome["error"]
        assert len(outcome["result"].ids) == 3
    finally:
        server.process.send_signal(signal.SIGCONT)
        server.stop()


def test_batch_spread_over_replicas_survives_losing_one():
    servers = [Server() for _ in range(3)]
    try:
        batch = large_batch_dict(6000)
        with GraspClient(servers[0].address, chunk_size=6000) as one:
            expected = one.evaluate(batch)
        addresses = ",".join(s.address for s in servers)
        with GraspClient(addresses, chunk_size=250, max_in_flight=3) as client:
            assert client.health()
            spread_result = client.evaluate(batch)
            assert all(n > 0 for n in client.last_spread.chunks_served), client.last_spread
            assert sum(client.last_spread.chunks_served) == 24
            assert_same_batch(spread_result.response, expected.response)

            def kill_second(done, _total):
                if done == 6:
                    servers[1].process.kill()

            after_kill = client.evaluate(batch, progress=kill_second)
            assert servers[1].process.wait(10) == -9
            assert client.last_spread.chunks_retried[1] > 0
            assert sum(client.last_spread.chunks_served) == 24
            assert after_kill.ids == [f"c{i}" for i in range(6000)]
            assert_same_batch(after_kill.response, expected.response)
    finally:
        for s in servers:
            s.stop()


def test_split_addresses():
    assert grasp_client.split_addresses(" a:1, b:2 ,,") == ["a:1", "b:2"]
    assert grasp_client.split_addresses(["dns:///grasp:50051"]) == ["dns:///grasp:50051"]
    assert grasp_client.split_addresses("ipv4:127.0.0.1:1,127.0.0.1:2") == ["ipv4:127.0.0.1:1,127.0.0.1:2"]
    with pytest.raises(ValueError):
        GraspClient(" , ")


def test_a_zero_force_has_no_friction_angle_margin():
    from grasp_client._stubs import types_pb2
    from grasp_client.results import Prediction
    message = types_pb2.Prediction()
    for i in range(3):
        f = message.fingers.add()
        if i != 1:  # the index finger carries no force: the server leaves its margin unset
            f.constraints.friction_angle_margin_rad = 0.0 if i == 0 else 0.25
    margins = [c["friction_angle_margin_rad"] for c in Prediction.from_message(message).constraints]
    assert margins == [0.0, None, 0.25]


def test_malformed_batch_files_name_the_line_or_field(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{\n "conditions": [\n  {"id": "a" "x"}\n ]\n}\n')
    with pytest.raises(ValueError, match="line 3 column 14"):
        load_batch(str(bad))
    bad.write_text('{"conditions": [{"condition": {"contacts": [{"frictionCoefficient": "high"}]}}]}')
    with pytest.raises(ValueError, match="frictionCoefficient"):
        load_batch(str(bad))


def test_csv_import_builds_the_same_batch_as_json(tmp_path):
    batch = load_batch(str(EXAMPLE_BATCH))
    fingers = ("thumb", "index", "middle")
    header = (["id"] + [f"{f}_{c}" for f in fingers for c in ("x_m", "y_m", "z_m", "nx", "ny", "nz", "mu")]
              + [f"{f}_f{a}_n" for f in fingers for a in "xyz"])
    rows = [",".join(header)]
    for c in batch.conditions:
        values = [c.id]
        for contact in c.condition.contacts:
            values += [repr(v) for v in (contact.position_m.x, contact.position_m.y, contact.position_m.z,
                                         contact.normal.x, contact.normal.y, contact.normal.z,
                                         contact.friction_coefficient)]
        values += [repr(getattr(f, a)) for f in c.observed.forces_n for a in "xyz"]
        rows.append(",".join(values))
    path = tmp_path / "batch.csv"
    path.write_text("\n".join(rows) + "\n")
    from_csv = batch_from_csv(str(path), json_format.MessageToDict(batch.options))
    for c in batch.conditions:  # a CSV has no column for where the forces come from
        assert c.observed.source
        c.observed.source = ""
    assert from_csv == batch
    path.write_text("\n".join(rows[:2] + [rows[2].replace(rows[2].split(",")[3], "abc", 1)]) + "\n")
    with pytest.raises(ValueError, match="line 3: column .*not a number"):
        batch_from_csv(str(path))


def test_valid_focus_map_and_health(shared_server):
    contacts = example_batch_dict()["conditions"][8]["condition"]["contacts"]
    with GraspClient(shared_server.address) as client:
        assert client.health()
        assert client.health("grasp.v1.GraspService")
        focus_map = client.valid_focus_map(contacts, {"u_min_m": -0.05, "u_max_m": 0.05, "v_min_m": -0.08,
                                                      "v_max_m": 0.04, "u_count": 50, "v_count": 40})
    assert focus_map.cells.shape == (40, 50)
    assert set(np.unique(focus_map.cells)) <= {1, 2, 3, 4}
    assert (focus_map.cells == grasp_client.FocusMap.BOTH).any()


def test_tls_and_mutual_tls(tmp_path):
    import subprocess
    from conftest import ROOT
    from grasp_client import TlsOptions
    subprocess.run([str(ROOT / "tests" / "support" / "make-test-certs"), str(tmp_path)], check=True)
    tls = Server("--tls-cert", str(tmp_path / "server.pem"), "--tls-key", str(tmp_path / "server.key"))
    try:
        with GraspClient(tls.address, tls=TlsOptions(ca_file=str(tmp_path / "ca.pem"))) as client:
            assert client.health()
        with GraspClient(tls.address, max_attempts=1, deadline_s=3) as plaintext:
            with pytest.raises(GraspError):
                plaintext.health()
    finally:
        tls.stop()
    mutual = Server("--tls-cert", str(tmp_path / "server.pem"), "--tls-key", str(tmp_path / "server.key"),
                    "--tls-client-ca", str(tmp_path / "ca.pem"))
    try:
        options = TlsOptions(ca_file=str(tmp_path / "ca.pem"), cert_file=str(tmp_path / "client.pem"),
                             key_file=str(tmp_path / "client.key"))
        with GraspClient(mutual.address, tls=options) as client:
            assert client.health()
        with GraspClient(mutual.address, tls=TlsOptions(ca_file=str(tmp_path / "ca.pem")), max_attempts=1,
                         deadline_s=3) as anonymous:
            with pytest.raises(GraspError):
                anonymous.health()
    finally:
        mutual.stop()


def test_bearer_token(tmp_path):
    token_file = tmp_path / "token"
    token_file.write_text("python-test-token\n")
    server = Server("--auth-token-file", str(token_file))
    try:
        condition = example_batch_dict()["conditions"][0]["condition"]
        with GraspClient(server.address) as anonymous:
            assert anonymous.health()  # probes stay open
            with pytest.raises(GraspError) as error:
                anonymous.predict(condition)
            assert error.value.code.name == "UNAUTHENTICATED"
        with GraspClient(server.address, token="python-test-token") as client:
            assert client.predict(condition).forces.shape == (3, 3)
    finally:
        server.stop()


KB = [0.3, 0.7, 0.7, 3.1, 7.3, 0.5, 1.0, 5.2, 7.3, 0.5, 1.0, 5.2]  # Table 2


def test_sign_dependent_weights_weigh_each_torque_by_its_sign(shared_server):
    condition = dict(example_batch_dict()["conditions"][0]["condition"],
                     objectWeight={"weightN": 2.0})
    negative = [3.0 * k for k in KB]
    with GraspClient(shared_server.address) as client:
        same = client.predict(dict(condition, weights=grasp_client.sign_dependent_weights(KB, KB)))
        custom = client.predict(dict(condition, weights=grasp_client.custom_weights(KB)))
        signed = client.predict(dict(condition, weights=grasp_client.sign_dependent_weights(KB, negative)))
    assert np.array_equal(same.forces, custom.forces)
    tau = signed.joint_torques
    k = np.where(tau >= 0, KB, negative)
    assert math.isclose(signed.cost, float(np.linalg.norm(k * tau)), rel_tol=1e-12)
    assert not np.allclose(signed.forces, custom.forces, atol=1e-6)
    with pytest.raises(ValueError):
        grasp_client.sign_dependent_weights(KB, negative[:11])


KH = [0.1, 0.1, 0.5, 1.0, 4.0, 1.0, 2.0, 3.0, 4.0, 1.0, 2.0, 3.0]  # Table 2


def test_fit_weights_recovers_the_predictions_of_a_known_k(shared_server):
    truth = list(KH)
    truth[4:8] = [2.5, 0.4, 3.0, 1.0]
    batch = example_batch_dict()
    batch["options"] = {"weights": grasp_client.custom_weights(truth), "gravity": True, "gripForceN": 5.0}
    with GraspClient(shared_server.address, deadline_s=300) as client:
        generated = client.evaluate(batch)
        for c, forces in zip(batch["conditions"], generated.forces):
            c["observed"] = {"forcesN": [dict(zip("xyz", map(float, f))) for f in forces]}
        batch["options"]["weights"] = {"preset": "WEIGHT_PRESET_KH"}
        before = client.evaluate(batch).summary.overall.mean_rad
        fit = client.fit_weights(batch, free_joints=[4, 5, 6, 7], extra_starts=[[1.0] * 12])
        batch["options"]["weights"] = grasp_client.custom_weights(fit.weights)
        after = client.evaluate(batch).summary.overall.mean_rad
    assert before > math.radians(1.0)
    assert fit.mean_error < math.radians(0.1)
    assert math.isclose(after, fit.mean_error, rel_tol=1e-9, abs_tol=1e-12)
    assert np.array_equal(fit.weights[[0, 1, 2, 3, 8, 9, 10, 11]], np.array(KH)[[0, 1, 2, 3, 8, 9, 10, 11]])
    assert [r["name"] for r in fit.runs] == ["Kb", "Kh", "uniform", "extra[0]"]
    assert all(r["final_error"] <= r["initial_error"] for r in fit.runs)
    assert fit.per_finger_mean_error.shape == (3,)
    # The standard errors of the fitted ln k: zero for the fixed weights; for the free ones small where
    # the data determine the weight (it is then the truth's), infinite where they do not.
    se = fit.log_weight_standard_errors
    assert se.shape == (12,)
    assert np.all(se[[0, 1, 2, 3, 8, 9, 10, 11]] == 0.0)
    determined = [j for j in range(4, 8) if np.isfinite(se[j])]
    assert len(determined) >= 1
    for j in determined:
        assert 0 < se[j] < 1e-3 and abs(math.log(fit.weights[j] / truth[j])) < 1e-3, j
    assert all(isinstance(r["derivative_free_search"], bool) for r in fit.runs)
    assert all(isinstance(r["stalled"], bool) for r in fit.runs)


def test_fit_weights_stall_evaluations_reach_the_server(shared_server):
    # The example batch's stand-in forces (the virtual finger's): no K explains them, and the
    # derivative-free search runs.
    batch = example_batch_dict()
    with GraspClient(shared_server.address, deadline_s=300) as client:
        quick = client.fit_weights(batch, max_evaluations_per_start=200, stall_evaluations=5)
        full = client.fit_weights(batch, max_evaluations_per_start=200, stall_evaluations=200)
    assert any(r["stalled"] for r in quick.runs), quick.runs
    assert not any(r["stalled"] for r in full.runs)
    for q, f in zip(quick.runs, full.runs):
        if q["stalled"]:
            assert q["status"] == "SOLVER_STATUS_ITERATION_LIMIT" and q["evaluations"] < f["evaluations"]


def test_per_subject_summaries_and_fits_are_the_servers(shared_server):
    batch = example_batch_dict()
    for i, c in enumerate(batch["conditions"]):
        c["subject"] = ["P1", "P2", "P3"][i % 3]
    with GraspClient(shared_server.address, deadline_s=300) as client:
        result = client.evaluate(batch)
        fit = client.fit_weights(batch, free_joints=[4, 5], max_evaluations_per_start=30, per_subject=True)
    assert list(result.subject_summaries) == ["P1", "P2", "P3"]
    p2 = result.subject_summaries["P2"]
    errors = result.angular_errors[1::3]
    assert p2.overall.count == np.count_nonzero(np.isfinite(errors))
    assert p2.overall.mean_rad == pytest.approx(np.nanmean(errors), rel=1e-12)
    assert list(fit.per_subject) == ["P1", "P2", "P3"]
    for subject, own in fit.per_subject.items():
        assert own["condition_count"] == len(batch["conditions"][int(subject[1]) - 1::3])
        assert own["weights"].shape == (12,) and own["per_finger_mean_error"].shape == (3,)
        assert own["mean_error"] == fit.message.per_subject[int(subject[1]) - 1].mean_error_rad


def test_stability_models_keep_the_margin_or_say_they_cannot(shared_server):
    condition = dict(example_batch_dict()["conditions"][0]["condition"], objectWeight={"weightN": 2.0},
                     gripForceN=5.0, model="MODEL_STABLE_MIN_TORQUE", stability={"marginRad": 0.2})
    with GraspClient(shared_server.address) as client:
        free = client.predict(dict(condition, model="MODEL_MIN_TORQUE"))
        stable = client.predict(condition)
        tradeoff = client.predict(dict(condition, model="MODEL_TORQUE_STABILITY_TRADEOFF",
                                       stability={"weightNmPerRad": 0.05}))
        impossible = client.predict(dict(condition, stability={"marginRad": 0.785}))
    margins = [c["friction_angle_margin_rad"] for c in stable.constraints]
    assert min(margins) >= 0.2 - 1e-12
    assert stable.cost >= free.cost
    assert stable.solver_status in ("SOLVER_STATUS_CONVERGED", "SOLVER_STATUS_ITERATION_LIMIT")
    assert min(c["friction_angle_margin_rad"] for c in tradeoff.constraints) >= \
        min(c["friction_angle_margin_rad"] for c in free.constraints)
    assert impossible.solver_status == "SOLVER_STATUS_INFEASIBLE"
    assert "no stable solution" in impossible.message.solver_message


def test_soft_finger_contacts_transmit_normal_torques(shared_server):
    condition = copy.deepcopy(example_batch_dict()["conditions"][0]["condition"])
    condition.update(objectWeight={"weightN": 2.0}, gripForceN=5.0)
    with GraspClient(shared_server.address) as client:
        hard = client.predict(condition)
        for c in condition["contacts"]:
            c.update(model="CONTACT_MODEL_SOFT_FINGER", torsionalFrictionM=0.004)
        soft = client.predict(condition)
    assert np.all(hard.normal_torques == 0.0)
    assert np.any(np.abs(soft.normal_torques) > 1e-6)
    assert soft.cost <= hard.cost + 1e-12  # more freedom never costs more
    for f, c in enumerate(soft.constraints):
        assert math.isclose(c["torsional_margin_nm"], 0.004 * c["normal_force_n"] - abs(soft.normal_torques[f]),
                            abs_tol=1e-15)
    # Equilibrium with the normal torques: the net torque balances the weight's (about O's origin).
    contacts = [np.array([c["positionM"].get(a, 0.0) for a in "xyz"]) for c in condition["contacts"]]
    normals = [np.array([c["normal"].get(a, 0.0) for a in "xyz"]) for c in condition["contacts"]]
    torque = sum(np.cross(p, f) + m * n for p, f, m, n in zip(contacts, soft.forces, soft.normal_torques, normals))
    assert np.allclose(torque, 0.0, atol=1e-12)  # the weight acts at O's origin: no torque
    assert np.allclose(soft.forces.sum(axis=0), [0.0, 0.0, 2.0], atol=1e-12)
