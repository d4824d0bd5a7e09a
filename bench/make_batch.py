#!/usr/bin/python3
"""Writes a benchmark batch of N conditions: the example layout with the thumb shifted laterally
across +-10 mm, Kh, grip force 5 N, no gravity (the paper's best setting).
  bench/make_batch.py N OUT.json"""
import json
import sys

n, out = int(sys.argv[1]), sys.argv[2]
base = json.load(open(__file__.rsplit("/", 2)[0] + "/data/example-batch.json"))["conditions"][8]
base.pop("observed", None)  # the benchmark times predictions alone, as it always has
conditions = []
for i in range(n):
    c = json.loads(json.dumps(base))
    c["id"] = f"c{i}"
    c["condition"]["contacts"][0]["positionM"]["x"] = -0.01 + 0.02 * i / max(n - 1, 1)
    conditions.append(c)
json.dump({"conditions": conditions, "options": {"weights": {"preset": "WEIGHT_PRESET_KH"}, "gripForceN": 5.0}},
          open(out, "w"))
