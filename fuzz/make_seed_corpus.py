#!/usr/bin/python3
"""Writes the seed corpus of the request fuzzer: the example requests, each prefixed by the byte
that selects its message (0 PredictGrasp, 1 EvaluateConditions, 2 ComputeValidFocusMap, 3 FitWeights)."""
import pathlib
import sys

root = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(root / "client" / "python"))
from grasp_client import load_batch  # noqa: E402
from grasp_client._stubs import grasp_service_pb2 as pb  # noqa: E402

out = root / "fuzz" / "corpus"
out.mkdir(exist_ok=True)
batch = load_batch(str(root / "data" / "example-batch.json"))
small = pb.EvaluateConditionsRequest(options=batch.options)
small.conditions.extend(batch.conditions[:4])
seeds = {"predict-example": b"\0" + pb.PredictGraspRequest(condition=batch.conditions[0].condition).SerializeToString()}
constrained = pb.PredictGraspRequest(condition=batch.conditions[3].condition)
constrained.condition.grip_force_n = 5.0
constrained.condition.object_weight.weight_n = 2.0
seeds["predict-gravity-grip"] = b"\0" + constrained.SerializeToString()
seeds["evaluate-example"] = b"\1" + small.SerializeToString()
average = pb.EvaluateConditionsRequest()
average.CopyFrom(small)
average.options.posture_mode = 2
seeds["evaluate-average-posture"] = b"\1" + average.SerializeToString()
focus = pb.ComputeValidFocusMapRequest()
focus.contacts.extend(batch.conditions[8].condition.contacts)
focus.grid.u_min_m, focus.grid.u_max_m, focus.grid.v_min_m, focus.grid.v_max_m = -0.05, 0.05, -0.05, 0.05
focus.grid.u_count = focus.grid.v_count = 20
seeds["focus-map"] = b"\2" + focus.SerializeToString()
fit = pb.FitWeightsRequest(options=batch.options, max_evaluations_per_start=10)
for c in batch.conditions[:2]:
    fc = fit.conditions.add()
    fc.CopyFrom(c)
    for x in (0.1, -0.5, 0.5):
        f = fc.observed.forces_n.add()
        f.x, f.y, f.z = x, 1.0 - x, 0.0
fit.free_joints.extend([4, 5])
seeds["fit-weights"] = b"\3" + fit.SerializeToString()
for name, data in seeds.items():
    (out / name).write_bytes(data)
print(f"wrote {len(seeds)} seeds to {out}")
