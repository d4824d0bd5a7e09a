#!/usr/bin/python3
"""The minimum-torque model as a researcher would write it with numpy and scipy.optimize (SLSQP),
timed on the same conditions as the C++ benchmark, for the speed ratio in docs/performance.md.

Input: a response of `grasp-server --evaluate` (JSON) for a batch, whose conditions carry the
contacts and whose predictions carry the posture (joint angles) and the forces grasp found. For each
condition this script rebuilds G, a null-space basis E (scipy.linalg.null_space), t_v (pinv), the
hand Jacobian from the default hand's DH table (numpy), and minimises ||K J^T (t_v + E y)|| with the
grip force held at c by SLSQP from the unconstrained direction (one start, as a script would).
Prints the median time per condition and how many of its solutions are grasp's (within 0.1% of
the force vector), its mirror image (-y: the same cost, the fingers pulling), or another point.
"""
import json
import math
import statistics
import sys
import time

import numpy as np
from scipy.linalg import null_space
from scipy.optimize import minimize

DEG = math.pi / 180
MM = 1e-3
KH = np.array([0.1, 0.1, 0.5, 1.0, 4.0, 1.0, 2.0, 3.0, 4.0, 1.0, 2.0, 3.0])
# The default hand (core/grasp/core/hand/default_hand.cc): fixed row, then four joint rows (a, alpha, d, theta).
FINGERS = [
    [(36.4 * MM, 75 * DEG, -10.5 * MM, 43.4 * DEG), (0, 90 * DEG, 0, 0), (40 * MM, 90 * DEG, 0, 0),
     (33 * MM, 0, 0, 0), (27 * MM, 0, 0, 0)],
    [(83.9 * MM, 0, 0, 12 * DEG), (0, -90 * DEG, 0, 0), (43.6 * MM, 0, 0, 0), (24.7 * MM, 0, 0, 0),
     (19.7 * MM, 0, 0, 0)],
    [(80.7 * MM, 0, 0, 0), (0, -90 * DEG, 0, 0), (49.5 * MM, 0, 0, 0), (31.9 * MM, 0, 0, 0),
     (20.0 * MM, 0, 0, 0)],
]


def dh(a, alpha, d, theta):
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                     [0, sa, ca, d], [0, 0, 0, 1.0]])


def palm_pose(pose):
    q = pose["orientation"]
    w, x, y, z = q.get("w", 0.0), q.get("x", 0.0), q.get("y", 0.0), q.get("z", 0.0)
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    X = np.eye(4)
    X[:3, :3] = R
    p = pose["positionM"]
    X[:3, 3] = [p.get("x", 0.0), p.get("y", 0.0), p.get("z", 0.0)]
    return X


def hand_jacobian(X_OP, q, contacts):
    J = np.zeros((9, 12))
    for f, rows in enumerate(FINGERS):
        X = X_OP @ dh(*rows[0])
        for j in range(4):
            axis, origin = X[:3, 2], X[:3, 3]
            J[3 * f:3 * f + 3, 4 * f + j] = np.cross(axis, contacts[f] - origin)
            a, alpha, d, theta = rows[j + 1]
            X = X @ dh(a, alpha, d, theta + q[4 * f + j])
    return J


def skew(r):
    return np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])


def solve(contacts, J, k, w_ext, c):
    G = np.vstack([np.hstack([np.eye(3)] * 3), np.hstack([skew(r) for r in contacts])])
    E = null_space(G)
    t_v = -np.linalg.pinv(G) @ w_ext
    A = (k[:, None] * J.T) @ E
    b = k * (J.T @ t_v)

    def cost(y):
        r = A @ y + b
        return r @ r

    def grip(y):
        t = E @ y
        return sum(np.linalg.norm(t[3 * i:3 * i + 3]) for i in range(3)) - c

    y0 = np.linalg.lstsq(A, -b, rcond=None)[0]
    if np.linalg.norm(y0) < 1e-12:
        y0 = np.ones(3)
    y0 = y0 * c / (grip(y0) + c)
    result = minimize(cost, y0, method="SLSQP", constraints=[{"type": "eq", "fun": grip}],
                      options={"ftol": 1e-12, "maxiter": 200})
    return t_v + E @ result.x


def vec(d):
    return np.array([d.get("x", 0.0), d.get("y", 0.0), d.get("z", 0.0)])


def main():
    batch_path, response_path, grip = sys.argv[1], sys.argv[2], float(sys.argv[3])
    batch = json.load(open(batch_path))
    response = json.load(open(response_path))
    times, same, mirror, other = [], 0, 0, 0
    for condition, result in zip(batch["conditions"], response["results"]):
        contacts = [vec(c["positionM"]) for c in condition["condition"]["contacts"]]
        posture = result["prediction"]["posture"]
        X_OP = palm_pose(posture["palmPose"])
        q = np.array(posture["jointAnglesRad"])
        start = time.perf_counter()
        J = hand_jacobian(X_OP, q, contacts)
        t = solve(contacts, J, KH, np.zeros(6), grip)
        times.append(time.perf_counter() - start)
        ours = np.concatenate([vec(f["forceN"]) for f in result["prediction"]["fingers"]])
        if np.linalg.norm(t - ours) <= 1e-3 * np.linalg.norm(ours):
            same += 1
        elif np.linalg.norm(t + ours) <= 1e-3 * np.linalg.norm(ours):
            mirror += 1  # the pulling twin -y of the squeezing solution: same cost
        else:
            other += 1   # another point (a local minimum, or not converged)
    print(json.dumps({"conditions": len(times), "median_s": statistics.median(times),
                      "same_solution": same, "mirror_solution": mirror, "other_solution": other}))


if __name__ == "__main__":
    main()
