"""Reproduces sections 3 and 4 of the paper (min-torque-tripod-grasp) through the Python client and
a running grasp-server: the figures (PNG) and the claims, with the numbers behind each.

    /usr/bin/python3 scripts/reproduce_paper.py --address 127.0.0.1:50051 --out docs/reproduction

The batch is data/paper-experiment.json, a RECONSTRUCTION of the 47 configurations (see
scripts/make-paper-batch). The measured forces are not public: where the paper compares with
observations, this script compares with the virtual-finger stability model's predictions, a
STAND-IN for the observations, and says so on every figure and in claims.json.
"""
import argparse
import copy
import json
import math
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "client" / "python"))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from grasp_client import GraspClient, plots  # noqa: E402
from grasp_client.batch import load_batch  # noqa: E402

STAND_IN = "stand-in for the observations: the virtual-finger model, not measurements"
GRIP_N = 5.0
WEIGHT_N = 2.0


def variant(base, *, weights="KH", gravity=True, grip=GRIP_N, posture="AVERAGE", model=None, observed=None,
            joints=False):
    b = copy.deepcopy(base)
    options = {"weights": {"preset": f"WEIGHT_PRESET_{weights}"}, "gravity": gravity,
               "objectWeightN": WEIGHT_N, "postureMode": f"POSTURE_MODE_{posture}"}
    if joints:
        options["includeJointPositions"] = True
    if grip is not None:
        options["gripForceN"] = grip
    if model:
        options["model"] = model
    b["options"] = options
    if observed is not None:
        for c, f in zip(b["conditions"], observed):
            c["observed"] = {"forcesN": [{"x": float(v[0]), "y": float(v[1]), "z": float(v[2])} for v in f]}
    return b


def contacts_of(batch_dict, k):
    return load_batch(batch_dict).conditions[k].condition.contacts


def in_plane_angle(a, b):
    """Angle between the horizontal parts of two forces, rad (nan if either vanishes)."""
    a, b = np.asarray(a)[:2], np.asarray(b)[:2]
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    if na < 1e-12 or nb < 1e-12:
        return math.nan
    return math.atan2(abs(a[0] * b[1] - a[1] * b[0]), float(a @ b))


def panel_grid(client_result, batch_dict, ids, title, path, observed=None, columns=None):
    """Top views (and side views below them) of the conditions `ids`, at one arrow scale, the
    setting (from the batch's options) after `title` in the figure's title."""
    index = {c["id"]: k for k, c in enumerate(batch_dict["conditions"])}
    options = load_batch(batch_dict).options
    panels = []
    for cid in ids:
        k = index[cid]
        panels.append({"contacts": contacts_of(batch_dict, k), "prediction": client_result.results[k].prediction,
                       "observed": None if observed is None else observed[k], "label": cid})
    fig = plots.prediction_grid(panels, columns=columns,
                                suptitle=f"{title}: {plots.describe_setting(options, panels[0]['prediction'])}")
    plots.save(fig, str(path))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--address", default="127.0.0.1:50051")
    parser.add_argument("--out", default=str(ROOT / "docs" / "reproduction"))
    parser.add_argument("--evaluations", type=int, default=0,
                        help="objective evaluations per start of the fit and of each fold's fit (0: the server's "
                             "default, 3,000; the tests use fewer)")
    args = parser.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    base = json.loads((ROOT / "data" / "paper-experiment.json").read_text())
    ids = [c["id"] for c in base["conditions"]]
    n = len(ids)
    claims = {"batch": "data/paper-experiment.json (a reconstruction, see scripts/make-paper-batch)",
              "observations": STAND_IN, "grip_force_n": GRIP_N, "object_weight_n": WEIGHT_N}

    with GraspClient(args.address, deadline_s=600) as client:
        evaluate = lambda **kw: client.evaluate(variant(base, **kw))  # noqa: E731
        setting = lambda **kw: variant(base, **kw)  # noqa: E731  (the batch whose options a figure names)

        # The stand-in: the virtual finger with the object's weight, at the same grip force.
        stand_in = evaluate(model="MODEL_VIRTUAL_FINGER", posture="PER_CONDITION")
        assert all(r.ok for r in stand_in.results)
        observed = stand_in.forces

        # Fig. 3: where the focus may lie, for three layouts.
        fig, axes = plt.subplots(1, 3, figsize=(10, 3.9))
        for ax, cid in zip(axes, ["thumb+0deg-AA", "thumb+0deg-CC", "near-thumb+15mm-AC"]):
            k = ids.index(cid)
            contacts = contacts_of(base, k)
            plots.plot_valid_focus_map(ax, client.valid_focus_map(contacts), contacts, title=cid)
        fig.suptitle("Fig. 3 analogue: where the force focus may lie so that every force pushes inside its "
                     "friction cone (mu = 1)", fontsize=9)
        fig.legend(handles=plots.focus_map_legend_handles(), loc="lower center", ncol=7, fontsize=7, frameon=False)
        fig.tight_layout(rect=(0, 0.07, 1, 1))
        plots.save(fig, str(out / "fig3-valid-focus.png"))

        four = ["thumb+0deg-AA", "thumb+0deg-AC", "thumb+0deg-CA", "thumb+0deg-CC"]
        # Fig. 8: with gravity, free (A) and constrained (B) grip force.
        # (the paper's Fig. 8 uses Kb and the average posture)
        free = evaluate(weights="KB", gravity=True, grip=None)
        constrained = evaluate(weights="KB", gravity=True, grip=GRIP_N)
        free_kh = evaluate(weights="KH", gravity=True, grip=None)
        panel_grid(free, setting(weights="KB", gravity=True, grip=None), four, "Fig. 8A analogue",
                   out / "fig8a-gravity-free.png")
        panel_grid(constrained, setting(weights="KB", gravity=True, grip=GRIP_N), four, "Fig. 8B analogue",
                   out / "fig8b-gravity-constrained.png")
        # Fig. 9: without gravity, Kb (A) and Kh (B).
        kb = evaluate(weights="KB", gravity=False)
        kh = evaluate(weights="KH", gravity=False)
        panel_grid(kb, setting(weights="KB", gravity=False), four, "Fig. 9A analogue", out / "fig9a-kb.png")
        panel_grid(kh, setting(weights="KH", gravity=False), four, "Fig. 9B analogue", out / "fig9b-kh.png")
        # Fig. 10: per-condition postures (with the joint positions, for the 3D figure).
        per_condition = evaluate(weights="KH", gravity=False, posture="PER_CONDITION", joints=True)
        lateral = ["near-thumb-15mm-CC", "near-thumb+15mm-CC", "far-thumb-15mm-CC", "far-thumb+15mm-CC"]
        panel_grid(per_condition, setting(weights="KH", gravity=False, posture="PER_CONDITION"), lateral,
                   "Fig. 10 analogue", out / "fig10-per-condition.png")
        panel_grid(stand_in, setting(model="MODEL_VIRTUAL_FINGER", posture="PER_CONDITION"), four,
                   "The stand-in (NOT measurements)", out / "stand-in-virtual-finger.png")
        # Beyond the paper's figures: the hand in 3D, the posture inverse kinematics chose, for a
        # central and a lateral thumb (Fig. 10's setting).
        options = load_batch(setting(weights="KH", gravity=False, posture="PER_CONDITION")).options
        fig = plt.figure(figsize=(11, 5.6))
        shown = ["thumb+0deg-CC", "near-thumb+15mm-CC"]
        scale = plots.common_scale([per_condition.results[ids.index(cid)].prediction for cid in shown])
        for j, cid in enumerate(shown):
            k = ids.index(cid)
            ax = fig.add_subplot(1, 2, j + 1, projection="3d")
            plots.plot_hand_3d(ax, contacts_of(base, k), per_condition.results[k].prediction, legend=j == 0,
                               scale_mm_per_n=scale,
                               title=f"{cid}: {plots.describe_setting(options, per_condition.results[k].prediction)}")
        fig.suptitle("The hand in 3D: the postures inverse kinematics chose, with the contacts, normals, friction "
                     "cones, forces and focus", fontsize=9)
        fig.tight_layout(rect=(0, 0, 1, 0.95))
        plots.save(fig, str(out / "hand-3d.png"))

        # Fig. 11: angular error to the stand-in, 8 settings.
        settings = {}
        for gravity in (True, False):
            for weights in ("KB", "KH"):
                for posture in ("AVERAGE", "PER_CONDITION"):
                    label = f"{'gravity' if gravity else 'no gravity'}, {weights[0]}{weights[1].lower()}, " \
                            f"{'average' if posture == 'AVERAGE' else 'per-condition'}"
                    settings[label] = client.evaluate(variant(base, weights=weights, gravity=gravity,
                                                              posture=posture, observed=observed))
        fig, ax = plt.subplots(figsize=(10, 4.6))
        plots.plot_error_bars(ax, settings, per_finger=True)
        ax.set_title("Fig. 11 analogue: angular error (mean, SD clipped to [0, 180] deg, n errors) of minimum torque, "
                     f"grip {GRIP_N:g} N,\nto the " + STAND_IN, fontsize=8)
        fig.tight_layout()
        plots.save(fig, str(out / "fig11-angular-error.png"))

        # Beyond the paper: K fitted to the stand-in (FitWeights, all 12 free, from Kb, Kh and
        # uniform) in the setting where the paper's Kh did best, no gravity and the average posture.
        fit_batch = variant(base, weights="KH", gravity=False, posture="AVERAGE", observed=observed)
        started = time.monotonic()
        fit = client.fit_weights(fit_batch, max_evaluations_per_start=args.evaluations)
        fit_seconds = time.monotonic() - started
        fit_batch["options"]["weights"] = {"custom": {"values": [float(k) for k in fit.weights]}}
        fitted = client.evaluate(fit_batch)
        fit_errors = {"Kb": math.degrees(settings["no gravity, Kb, average"].summary.overall.mean_rad),
                      "Kh": math.degrees(settings["no gravity, Kh, average"].summary.overall.mean_rad),
                      "fitted": math.degrees(fitted.summary.overall.mean_rad)}
        fit_per_finger = {name: [math.degrees(f.mean_rad) for f in r.summary.per_finger] for name, r in
                          (("Kb", settings["no gravity, Kb, average"]), ("Kh", settings["no gravity, Kh, average"]),
                           ("fitted", fitted))}

        # Beyond the paper: the paper's settings compared by cross-validated error (CompareModels),
        # in the fit's setting: fitted K is fitted on each fold's training conditions only.
        started = time.monotonic()
        comparison = client.compare_models(fit_batch, ["Kb", "Kh", "fitted-K", "virtual-finger"],
                                           validation="k-fold", folds=5, fold_seed=1,
                                           bootstrap_samples=2000, bootstrap_seed=1,
                                           max_evaluations_per_start=args.evaluations)
        comparison_seconds = time.monotonic() - started
        fig, ax = plt.subplots(figsize=(7, 4.2))
        plots.plot_model_comparison(comparison, ax=ax, per_finger=True, show_in_sample=True,
                                    title="Cross-validated angular error (5-fold, 95% bootstrap intervals) to the\n"
                                          + STAND_IN)
        fig.tight_layout()
        plots.save(fig, str(out / "model-comparison.png"))

        # Fig. 8's convergence: constrained predictions with gravity against those without.
        convergence = {}
        for grip in (2.0, 5.0, 10.0, 20.0, 40.0):
            with_g = evaluate(weights="KH", gravity=True, grip=grip)
            without = evaluate(weights="KH", gravity=False, grip=grip)
            angles = [in_plane_angle(with_g.forces[k, i], without.forces[k, i]) for k in range(n) for i in range(3)]
            convergence[grip] = float(np.degrees(np.nanmax(angles)))

    # The claims.
    def unstable_count(result):
        return int(sum(1 for r in result.results if r.ok and not r.prediction.stable))

    positions = {}
    for k, c in enumerate(base["conditions"]):
        key = json.dumps([[p["positionM"][a] for a in "xyz"] for p in c["condition"]["contacts"]])
        positions.setdefault(key, []).append(k)
    spread_same_positions = max(float(np.max(np.abs(kh.forces[g] - kh.forces[g[0]]))) for g in positions.values())
    thumb_between = 0
    for k in range(n):
        c = base["conditions"][k]["condition"]["contacts"]
        p = [np.array([q["positionM"]["x"], q["positionM"]["y"]]) for q in c]
        f = kh.forces[k, 0, :2]
        a_i, a_m = p[1] - p[0], p[2] - p[0]
        cross = lambda u, v: u[0] * v[1] - u[1] * v[0]  # noqa: E731
        if cross(a_i, f) * cross(a_i, a_m) > 0 and cross(f, a_m) * cross(a_i, a_m) > 0:
            thumb_between += 1
    moves = []
    for k in range(n):
        fa, fp = kh.focus[k, :2], per_condition.focus[k, :2]
        d = fp - fa
        if np.all(np.isfinite(d)) and np.linalg.norm(d) > 5e-4:
            thumb = per_condition.forces[k, 0, :2]
            moves.append(abs(float(d @ thumb)) / (np.linalg.norm(d) * np.linalg.norm(thumb)))
    errors = {label: math.degrees(r.summary.overall.mean_rad) for label, r in settings.items()}
    best = min(errors, key=errors.get)
    claims["claims"] = [
        {"claim": "1. with gravity the predicted forces break the friction and unilateral constraints",
         "numbers": {"unstable_of_47_kb_free_grip": unstable_count(free),
                     "unstable_of_47_kh_free_grip": unstable_count(free_kh),
                     "unstable_of_47_kb_grip_5n": unstable_count(constrained),
                     "unilateral_broken_of_47_kb_free_grip": int(sum(
                         1 for r in free.results if not all(c["unilateral_holds"] for c in r.prediction.constraints))),
                     "friction_broken_of_47_kb_free_grip": int(sum(
                         1 for r in free.results if not all(c["friction_holds"] for c in r.prediction.constraints)))},
         "holds": unstable_count(free) == n},
        {"claim": "2. with the average posture the predictions do not depend on the surface orientations, only on "
                  "the thumb position",
         "numbers": {"largest_force_difference_n_among_conditions_with_the_same_positions": spread_same_positions,
                     "groups_of_same_positions": len(positions)},
         "holds": spread_same_positions < 1e-9},
        {"claim": "3. as the constrained grip force grows, predictions with gravity converge to those without",
         "numbers": {"largest_in_plane_angle_deg_by_grip_n": convergence},
         "holds": all(a >= b for a, b in zip(list(convergence.values()), list(convergence.values())[1:]))
                  and convergence[10.0] < 5.0},
        {"claim": "4. without gravity Kh satisfies both constraints for every thumb position, the thumb force "
                  "pointing between index and middle",
         "numbers": {"stable_of_47": int(kh.stable.sum()), "thumb_between_of_47": thumb_between,
                     "unstable_ids": [r.id for r in kh.results if not r.prediction.stable],
                     "kb_stable_of_47_for_comparison (Fig. 9A)": int(kb.stable.sum())},
         "holds": bool(kh.stable.all()) and thumb_between == n},
        {"claim": "5. per-condition postures move the force focus along the thumb force direction",
         "numbers": {"conditions_whose_focus_moved_over_0.5_mm": len(moves),
                     "mean_abs_cos_between_move_and_thumb_force": float(np.mean(moves)) if moves else None},
         "holds": bool(moves) and float(np.mean(moves)) > 0.9},
        {"claim": "6. the lowest angular error is Kh without gravity (against the stand-in)",
         "numbers": {"mean_error_deg": errors, "lowest": best},
         "holds": best.startswith("no gravity, Kh")},
    ]
    claims["fit"] = {
        "what": "K fitted to the stand-in (FitWeights, all 12 weights free, starts Kb, Kh, uniform), no gravity, "
                "average posture, grip force 5 N; the stand-in is a model, not measurements",
        "fitted_weights": [round(float(k), 6) for k in fit.weights],
        "mean_error_deg": fit_errors, "per_finger_mean_error_deg": fit_per_finger,
        "evaluations": fit.evaluations, "best_start": fit.runs[fit.best_run]["name"],
        "runs": [{"name": r["name"], "initial_deg": math.degrees(r["initial_error"]),
                  "final_deg": math.degrees(r["final_error"]), "evaluations": r["evaluations"],
                  "status": r["status"], "derivative_free_search": r["derivative_free_search"],
                  "stalled": r["stalled"]}
                 for r in fit.runs],
        # null: infinite, a weight the stand-in does not determine
        "log_weight_standard_errors": (None if fit.log_weight_standard_errors is None else
                                       [round(float(s), 4) if math.isfinite(s) else None
                                        for s in fit.log_weight_standard_errors]),
        "seconds": round(fit_seconds, 1)}
    claims["comparison"] = {
        "what": "Kb, Kh, K fitted (all 12 free) and the virtual finger scored by their cross-validated mean angular "
                "error to the stand-in (CompareModels: 5 folds, seed 1; 2,000 bootstrap resamples, seed 1; 95% "
                "percentile intervals), no gravity, average posture, grip force 5 N; the stand-in is the "
                "virtual-finger model with gravity and per-condition postures, not measurements",
        "fold_of_condition": [int(f) for f in comparison.fold_of_condition],
        "candidates": [{"name": c.name,
                        "cross_validated_deg": [round(v, 3) for v in c.cross_validated.degrees()],
                        "per_finger_deg": {f: [round(v, 3) for v in i.degrees()] for f, i in c.per_finger.items()},
                        "in_sample_deg": round(math.degrees(c.in_sample_mean_error_rad), 3),
                        "failed": c.failed_count} for c in comparison.candidates],
        "paired_differences_deg": [{"a": p.candidate_a, "b": p.candidate_b,
                                    "difference": [round(v, 3) for v in p.difference.degrees()],
                                    "excludes_zero": p.difference.low_rad > 0 or p.difference.high_rad < 0}
                                   for p in comparison.pairs],
        "evaluations_per_start": args.evaluations or 3000,
        "seconds": round(comparison_seconds, 1)}
    (out / "claims.json").write_text(json.dumps(claims, indent=1) + "\n")
    for c in claims["claims"]:
        print(("HOLDS       " if c["holds"] else "DOES NOT    ") + c["claim"])
        print("            " + json.dumps(c["numbers"]))
    print("fit to the stand-in: mean error (deg) " + json.dumps(claims["fit"]["mean_error_deg"]) +
          f", {fit.evaluations} evaluations in {fit_seconds:.1f} s")
    print("comparison (cross-validated mean error, deg [95% interval]): " + ", ".join(
        f"{c.name} {c.cross_validated.degrees()[0]:.2f} [{c.cross_validated.degrees()[1]:.2f}, "
        f"{c.cross_validated.degrees()[2]:.2f}]" for c in comparison.candidates) + f" in {comparison_seconds:.1f} s")


if __name__ == "__main__":
    main()
