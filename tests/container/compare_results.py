"""Compares two EvaluateConditionsResponse JSON files: the same structure, ids and strings, and
numbers equal to within 1e-12 relative (the image and the host build use the same compiler and
libraries, so they are expected to agree exactly). Prints the largest difference; exit 1 if not."""
import json
import math
import sys


def walk(a, b, path, worst):
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            raise AssertionError(f"{path}: keys {sorted(a)} != {sorted(b)}")
        for k in a:
            walk(a[k], b[k], f"{path}.{k}", worst)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            raise AssertionError(f"{path}: {len(a)} != {len(b)} items")
        for i, (x, y) in enumerate(zip(a, b)):
            walk(x, y, f"{path}[{i}]", worst)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        diff = abs(a - b) / max(1.0, abs(a), abs(b))
        if not math.isfinite(diff) or diff > 1e-12:
            raise AssertionError(f"{path}: {a} != {b}")
        worst[0] = max(worst[0], diff)
    elif a != b:
        raise AssertionError(f"{path}: {a!r} != {b!r}")


def main(first, second):
    with open(first) as f:
        a = json.load(f)
    with open(second) as f:
        b = json.load(f)
    worst = [0.0]
    try:
        walk(a, b, "$", worst)
    except AssertionError as e:
        print(f"compare_results: {first} and {second} differ at {e}")
        return 1
    n = len(a.get("results", []))
    print(f"compare_results: {n} results agree (largest relative difference {worst[0]:.3g})")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
