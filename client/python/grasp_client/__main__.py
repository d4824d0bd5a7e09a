"""python -m grasp_client: predict, sweep, evaluate, fit, compare models, plot, check health (grasp-client's commands).

  python -m grasp_client [common flags] predict [CONDITION.json] [--contact px,py,pz,nx,ny,nz,mu[,gamma]]x3
                         [--weights PRESET] [--weight-n N] [--grip-force N] [--model NAME] [--margin-rad R]
                         [--stability-weight W] [--grip-forces G1,G2,...] [--palm-pose x,y,z,rx,ry,rz]
                         [--thumb-ip-rad A] [--format table|json|csv] [--plot OUT.png]
  python -m grasp_client evaluate BATCH.json [--format table|json|csv] [--per-condition] [--allow-partial]
                         [--timing] [--plot OUT.png]
  python -m grasp_client fit BATCH.json [--free J1,J2,...] [--evaluations N] [--stall-evaluations N] [--per-subject]
                         [--format table|json|csv]
  python -m grasp_client compare BATCH.json [--candidates Kb,Kh,virtual-finger,fitted-K,fitted-margin,fitted-lambda]
                         [--validation loo|k-fold|loso] [--folds K] [--fold-seed S] [--bootstrap N]
                         [--bootstrap-seed S] [--confidence C] [--evaluations N] [--format table|json|csv]
  python -m grasp_client health [--service NAME]
  python -m grasp_client focus-map BATCH.json OUT.png [--condition N]
  python -m grasp_client csv-to-json BATCH.csv OUT.json [--options OPTIONS.json]
Common flags (before or after the command): --address, --deadline, --retries, --chunk-size, --in-flight, --tls,
--ca, --cert, --key, --token-file, as grasp-client's. The address also comes from GRASP_ADDRESS, the
token from GRASP_TOKEN. Exit codes: 0 ok, 1 the call failed, 2 usage, 3 unreadable input, 4 some
conditions of a batch failed (the others' results are printed; --allow-partial exits 0 then), as
grasp-client's. --format csv prints grasp-client's CSV (docs/output-formats.md); --json is --format json.
A batch of several chunks draws a progress bar with its ETA on stderr when stderr is a terminal.
"""
import argparse
import json
import math
import os
import re
import sys
import time

EXIT_SOME_CONDITIONS_FAILED = 4  # as grasp-client's

import matplotlib

from . import plots
from ._stubs import grasp_service_pb2 as pb, types_pb2
from .batch import batch_from_csv, load_batch, load_condition, to_json
from .client import GraspClient, GraspError, TlsOptions
from .enum_names import enum_names, parse_enum_name
from .comparison_candidates import (COMMON_CANDIDATES, DEFAULT_CANDIDATES, candidate_name_error,
                                    fitted_stability_parameter)
from .output_formats import (COMPARISON_TABLE_COLUMNS, RESULT_COLUMNS, comparison_records, json_with_defaults,
                             output_json, prediction_record, write_csv)
from .results import format_warnings

BAR_WIDTH = 30  # cells, as grasp-client's


def eta_seconds(elapsed_s: float, done: int, total: int) -> float:
    """Seconds still to go when `done` of `total` chunks took `elapsed_s`: elapsed/done*(total-done);
    negative (unknown) before the first chunk, 0 when all are done (grasp-client's EtaSeconds)."""
    if done <= 0 or total <= 0:
        return -1.0
    if done >= total:
        return 0.0
    return elapsed_s / done * (total - done)


def progress_line(done: int, total: int, elapsed_s: float) -> str:
    """The bar's text, as grasp-client's ProgressLine: 30 cells, done/total chunks, "  ETA N s"."""
    filled = BAR_WIDTH * done // total if total > 0 else 0
    line = f"[{'#' * filled}{' ' * (BAR_WIDTH - filled)}] {done}/{total} chunks"
    eta = eta_seconds(elapsed_s, done, total)
    if eta >= 0 and done < total:
        line += f"  ETA {math.ceil(eta)} s"
    return line


def progress_bar(stream=None, clock=time.monotonic):
    """A progress(done, total) callback for GraspClient.evaluate drawing the bar on `stream`
    (stderr), or None when it is no terminal."""
    stream = stream or sys.stderr
    if not stream.isatty():
        return None
    start = clock()

    def show(done, total):
        if total < 2:
            return
        stream.write(f"\r{progress_line(done, total, clock() - start):<60}")
        if done == total:
            stream.write("\n")
        stream.flush()
    return show


def _add_format(command):
    command.add_argument("--format", choices=("table", "json", "csv"),
                         help="table (the default), json (proto3 JSON, every field) or csv (a row per "
                              "condition, units in the column names; docs/output-formats.md)")
    command.add_argument("--json", action="store_true", help="--format json")


def _numbers(text: str, flag: str):
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{flag}: not a list of numbers: {text!r}")


INT32_MAX = 2**31 - 1
UINT64_MAX = 2**64 - 1
# --validation's names, grasp-client's ValidationSchemeNames(): leave one condition out, k-fold,
# leave one subject out.
VALIDATION_SCHEMES = ("loo", "k-fold", "loso")


def _integer(low: int, high: int, what: str):
    """An argparse type: a decimal integer in [low, high] (grasp-client's int and uint64 flags,
    PositiveNumber or NonNegativeNumber)."""
    def parse(text: str) -> int:
        if not re.fullmatch(r"[+-]?[0-9]+", text) or not low <= int(text) <= high:
            raise argparse.ArgumentTypeError(f"{text} is not {what}")
        return int(text)
    return parse


def _confidence(text: str) -> float:
    """--confidence: a number in (0, 1), as grasp-client checks it."""
    try:
        value = float(text) if "_" not in text and text == text.strip() else math.nan
    except ValueError:
        value = math.nan
    if not 0.0 < value < 1.0:  # NaN too
        raise argparse.ArgumentTypeError(f"{text} not in (0, 1)")
    return value


def _candidate_names(text: str):
    """--candidates NAME,...: the names as grasp-client splits them (empty names between commas
    dropped; an empty value is one empty name), each checked against the table
    (comparison_candidates.py), letter case aside."""
    names = [text] if text == "" else [name for name in text.split(",") if name]
    if not names:
        raise argparse.ArgumentTypeError("no candidate given")
    for name in names:
        error = candidate_name_error(name)
        if error:
            raise argparse.ArgumentTypeError(error)
    return names


def compare_usage_error(args) -> str:
    """What grasp-client refuses of compare's flags once they are parsed ("" when nothing): --folds
    or --fold-seed without --validation k-fold, no candidate, a candidate given twice (letter case
    aside). Makes args.candidates the table's spelling, in the order given, DEFAULT_CANDIDATES when
    not given."""
    if args.validation != "k-fold":
        for flag, value in (("--folds", args.folds), ("--fold-seed", args.fold_seed)):
            if value is not None:
                return f"{flag} is for --validation k-fold, not {args.validation}"
    given = list(DEFAULT_CANDIDATES) if args.candidates is None else [n for names in args.candidates for n in names]
    if not given:
        return "--candidates: no candidate given"
    spelled = {known.lower(): known for known in COMMON_CANDIDATES}
    args.candidates = []
    for name in given:
        name = spelled[name.lower()]
        if name in args.candidates:
            return f"--candidates: {name} is given twice"
        args.candidates.append(name)
    return ""


def _contact(text: str) -> dict:
    """--contact px,py,pz,nx,ny,nz,mu[,gamma] as a Contact's proto3-JSON dict (grasp-client's ParseContact)."""
    v = []
    for part in text.split(","):
        try:
            v.append(float(part))
        except ValueError:
            raise ValueError(f'--contact: not a number: "{part}"')
    if len(v) not in (7, 8):
        raise ValueError(f"--contact needs px,py,pz,nx,ny,nz,mu[,gamma] (7 numbers, or 8 for a soft finger), "
                         f"got {len(v)}")
    contact = {"positionM": {"x": v[0], "y": v[1], "z": v[2]}, "normal": {"x": v[3], "y": v[4], "z": v[5]},
               "frictionCoefficient": v[6]}
    if len(v) == 8:
        contact.update(model="CONTACT_MODEL_SOFT_FINGER", torsionalFrictionM=v[7])
    return contact


def quaternion_from_rotation_vector(rx: float, ry: float, rz: float):
    """(w, x, y, z) of the rotation vector (axis times angle, rad), as grasp-client's."""
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    s = math.sin(angle / 2) / angle if angle > 1e-12 else 0.5
    return math.cos(angle / 2), s * rx, s * ry, s * rz


def predict_request(args) -> pb.PredictGraspRequest:
    """The PredictGraspRequest of `predict`: the FILE's, then what the flags set (as grasp-client's
    main.cc builds it). ValueError on a usage error."""
    request = load_condition(args.condition) if args.condition else pb.PredictGraspRequest()
    c = request.condition
    if args.contact:
        del c.contacts[:]
        for text in args.contact:
            c.contacts.add().CopyFrom(load_condition({"condition": {"contacts": [_contact(text)]}})
                                      .condition.contacts[0])
    if not args.condition and not args.contact:
        raise ValueError("predict needs a FILE or three --contact flags (see --help)")
    if args.weights is not None:
        c.weights.preset = parse_enum_name(types_pb2.WeightPreset, args.weights, "--weights")
    if args.palm_pose is not None:
        if len(args.palm_pose) != 6:
            raise ValueError(f"--palm-pose needs 6 numbers x,y,z,rx,ry,rz (m, rad), got {len(args.palm_pose)}")
        pose = c.palm_pose.pose
        pose.position_m.x, pose.position_m.y, pose.position_m.z = args.palm_pose[:3]
        q = quaternion_from_rotation_vector(*args.palm_pose[3:])
        pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z = q
    if args.thumb_ip_rad is not None:
        if args.palm_pose is None:
            raise ValueError("--thumb-ip-rad needs --palm-pose")
        c.palm_pose.thumb_ip_angle_rad = args.thumb_ip_rad
    if args.weight_n is not None:
        c.object_weight.weight_n = args.weight_n
    if args.grip_force is not None:
        c.grip_force_n = args.grip_force
    if args.model is not None:
        c.model = parse_enum_name(types_pb2.Model, args.model, "--model")
    if args.margin_rad is not None:
        c.stability.margin_rad = args.margin_rad
    if args.stability_weight is not None:
        c.stability.weight_nm_per_rad = args.stability_weight
    return request


DEG = 180.0 / math.pi
FINGERS = ("thumb", "index", "middle")
_SOLVER_NAMES = {  # as grasp-client's SolverName
    types_pb2.SOLVER_STATUS_CONVERGED: "converged",
    types_pb2.SOLVER_STATUS_ITERATION_LIMIT: "iteration limit",
    types_pb2.SOLVER_STATUS_FAILURE: "FAILURE",
    types_pb2.SOLVER_STATUS_INFEASIBLE: "INFEASIBLE (no solution meets the constraints; the closest shown)",
}


def rotation_vector_from_quaternion(w: float, x: float, y: float, z: float):
    """The rotation vector (axis times angle in [0, pi], rad) of a quaternion, as grasp-client's
    RotationVectorFromQuaternion (the inverse of quaternion_from_rotation_vector)."""
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    if norm == 0.0:
        return 0.0, 0.0, 0.0
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    if w < 0:  # the same rotation, angle in [0, pi]
        w, x, y, z = -w, -x, -y, -z
    v = math.sqrt(x * x + y * y + z * z)
    if v < 1e-15:
        return 2 * x, 2 * y, 2 * z
    angle = 2 * math.atan2(v, w)
    return angle * x / v, angle * y / v, angle * z / v


def prediction_table(prediction) -> str:
    """grasp-client's table of one prediction (its FormatPrediction, the same printf formats) of the
    server's values: forces with their constraints, focus, grip force, cost, stability, solver, the
    normal torques of soft fingers, the palm pose, joint torques and angles, warnings."""
    p = prediction.message
    yes = lambda holds: "yes" if holds else "NO"  # noqa: E731
    out = "%-7s %27s %8s %9s %9s %5s %5s\n" % ("finger", "force (N, in O)", "|F| N", "normal N", "margin N",
                                              "push", "cone")
    for name, f in zip(FINGERS, p.fingers):
        F, c = f.force_n, f.constraints
        norm = math.sqrt(F.x * F.x + F.y * F.y + F.z * F.z)  # the length of the force sent, as grasp-client's
        out += "%-7s (%7.3f, %7.3f, %7.3f) %8.3f %9.3f %9.3f %5s %5s\n" % (
            name, F.x, F.y, F.z, norm, c.normal_force_n, c.friction_margin_n, yes(c.unilateral_holds),
            yes(c.friction_holds))
    if p.focus.defined:
        out += "force focus (mm, in O): (%.1f, %.1f, %.1f), residual %.2g mm\n" % (
            1e3 * p.focus.position_m.x, 1e3 * p.focus.position_m.y, 1e3 * p.focus.position_m.z,
            1e3 * p.focus.residual_m)
    else:
        out += "force focus: undefined\n"
    out += "grip force %.4f N   cost %.6f N m   stable %s   solver %s (%d evaluations)\n" % (
        p.grip_force_n, p.cost_nm, "yes" if p.stable else "no", _SOLVER_NAMES.get(p.solver_status, "unspecified"),
        p.evaluations)
    if p.solver_status == types_pb2.SOLVER_STATUS_INFEASIBLE:
        out += "solver: " + p.solver_message + "\n"
    if any(f.normal_torque_nm != 0.0 for f in p.fingers) and len(p.fingers) == 3:
        out += ("normal torques (N m): thumb %.5f, index %.5f, middle %.5f; within torsional friction: %s %s %s\n"
                % (*(f.normal_torque_nm for f in p.fingers), *(yes(f.constraints.torsional_holds) for f in p.fingers)))
    if p.HasField("posture") and p.posture.HasField("palm_pose"):
        palm = p.posture.palm_pose
        q = palm.orientation
        r = rotation_vector_from_quaternion(q.w, q.x, q.y, q.z)
        out += "palm pose (--palm-pose, m and rad): %.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n" % (
            palm.position_m.x, palm.position_m.y, palm.position_m.z, *r)
    out += "joint torques (N m) / angles (deg), joints 1..4\n"
    for name, f in zip(FINGERS, p.fingers):
        out += "  %-7s" % name + "".join(" %8.4f" % t for t in f.joint_torques_nm) + "  /" \
            + "".join(" %7.2f" % (DEG * q) for q in f.joint_angles_rad) + "\n"
    return out + "".join(line + "\n" for line in format_warnings(prediction))


def _print_prediction_table(prediction):
    sys.stdout.write(prediction_table(prediction))


def _print_sweep(grip_forces_n, predictions, fmt):
    if fmt == "csv":
        write_csv([prediction_record(p.message) for p in predictions], RESULT_COLUMNS, sys.stdout)
    elif fmt == "json":
        print(json_with_defaults(pb.SweepGripForceResponse(predictions=[p.message for p in predictions])))
    else:
        print(f"{'grip (N)':>10} {'cost (Nm)':>10} {'stable':>7} {'focus x mm':>10} {'focus y mm':>10}"
              f"   thumb / index / middle force (N, x y z)")
        for g, p in zip(grip_forces_n, predictions):
            m = p.message
            forces = "".join(f" ({F[0]:.3f} {F[1]:.3f} {F[2]:.3f})" for F in p.forces)
            print(f"{g:10.3f} {m.cost_nm:10.5f} {'yes' if m.stable else 'no':>7} "
                  f"{1e3 * m.focus.position_m.x:10.2f} {1e3 * m.focus.position_m.y:10.2f}  {forces}")


def _print_per_condition(result):
    """A row per condition before the summary, as grasp-client's evaluate --per-condition."""
    print(f"{'id':<14} {'stable':<6} {'grip N':>9} {'focus (mm)':>22} {'thumb':>8} {'index':>8} {'middle':>8}")
    for r in result.results:
        if not r.ok:
            print(f"{r.id:<14} error: {r.status_message}")
            continue
        p = r.prediction
        focus = f"({1e3 * p.focus[0]:.1f}, {1e3 * p.focus[1]:.1f})" if p.focus is not None else "undefined"
        angles = [f"{math.degrees(e):7.1f}" if not math.isnan(e) else "      -" for e in r.angular_errors]
        print(f"{r.id:<14} {'yes' if p.stable else 'no':<6} {p.grip_force:9.3f} {focus:>22} "
              f"{angles[0]:>8} {angles[1]:>8} {angles[2]:>8}")
        for line in format_warnings(p, "    "):
            print(line)
    print()


def _print_fit(fit, fmt):
    if fmt == "csv":
        fit.to_csv(sys.stdout)
        return
    if fmt == "json":
        print(json_with_defaults(fit.message))
        return
    deg = 180.0 / math.pi
    r = fit.message
    values = "".join(f"{' |' if j % 4 == 0 and j > 0 else ''} {v:.4g}" for j, v in enumerate(r.weights.values))
    print(f"fitted K (thumb 1..4 | index 1..4 | middle 1..4):{values}")
    per = [deg * f.mean_rad for f in r.per_finger]
    print(f"mean angular error {deg * r.mean_error_rad:.3f} deg over {r.overall.count} finger forces "
          f"(thumb {per[0]:.3f}, index {per[1]:.3f}, middle {per[2]:.3f} deg)")
    if len(r.log_weight_standard_errors):
        errors = "".join(f"{' |' if j % 4 == 0 and j > 0 else ''} {v:.3g}"
                         for j, v in enumerate(r.log_weight_standard_errors))
        print(f"standard error of ln k:{errors}")
    print(f"{'start':<10} {'start (deg)':>14} {'fitted (deg)':>14} {'evaluations':>11}  status")
    for k, run in enumerate(r.runs):
        print(f"{run.name:<10} {deg * run.initial_mean_error_rad:14.3f} {deg * run.final_mean_error_rad:14.3f} "
              f"{run.evaluations:11d}  {types_pb2.SolverStatus.Name(run.status)}{' (stalled)' if run.stalled else ''}"
              f"{'  (best)' if k == r.best_run else ''}")
    if len(r.per_subject):
        print(f"\neach subject's conditions fitted alone\n{'subject':<16} {'conditions':>10} {'mean (deg)':>10}  "
              "fitted K (thumb 1..4 | index 1..4 | middle 1..4)")
        for own in r.per_subject:
            values = "".join(f"{' |' if j % 4 == 0 and j > 0 else ''} {v:.4g}" for j, v in enumerate(own.weights.values))
            print(f"{_pad(own.subject, 16)} {own.condition_count:10d} {deg * own.mean_error_rad:10.3f} {values}")


def _pad(text: str, width: int) -> str:
    """`text` left-aligned in `width` bytes of UTF-8, as C's %-*s pads it."""
    return text + " " * max(0, width - len(text.encode("utf-8")))


def _label_width(labels, at_least: str) -> int:
    """The width of a label column, in bytes: the longest of `labels`, at least `at_least`'s."""
    return max([len(at_least.encode("utf-8"))] + [len(label.encode("utf-8")) for label in labels])


def _error_deg(interval, has: bool) -> str:
    """"12.345": an error in deg, or "-" when the response leaves it unset."""
    return "%.3f" % (DEG * interval.estimate_rad) if has else "-"


def _interval_deg(interval, has: bool) -> str:
    """"[10.123, 14.567]": an interval in deg, or "-"."""
    return "[%.3f, %.3f]" % (DEG * interval.low_rad, DEG * interval.high_rad) if has else "-"


def _comparison_settings(request, response) -> str:
    """The validation and bootstrap line of the comparison table."""
    out = "validation: "
    if request.validation == pb.VALIDATION_SCHEME_K_FOLD:
        out += "k-fold, %d folds (fold seed %d)" % (response.fold_count, request.fold_seed)
    elif request.validation == pb.VALIDATION_SCHEME_LEAVE_ONE_SUBJECT_OUT:
        out += "leave one subject out, %d folds" % response.fold_count
        if response.fold_subjects:
            out += " (" + ", ".join(response.fold_subjects) + ")"
    else:  # unset is leave one condition out
        out += "leave one condition out, %d folds" % response.fold_count
    out += "; bootstrap: "
    out += ("%d resamples" % request.bootstrap_samples if request.bootstrap_samples > 0
            else "the server's default resamples")
    out += " (seed %d), " % request.bootstrap_seed
    out += ("%g%% intervals" % (100.0 * request.confidence) if request.confidence > 0.0
            else "the server's default confidence")
    return out + "\n"


def _fitted_on_all(score, candidate) -> str:
    """What a candidate fitted on all conditions: "K 0.1 0.2 0.3 0.4 | ...", "margin 7.162 deg
    (0.125 rad)", "lambda 0.0123 N m/rad", or ""."""
    out = ""
    if len(score.all_data_weights.values):
        out = "K" + "".join(f"{' |' if j % 4 == 0 and j > 0 else ''} {v:.4g}"
                            for j, v in enumerate(score.all_data_weights.values))
    if score.HasField("all_data_stability_value"):
        value = score.all_data_stability_value
        parameter = (fitted_stability_parameter(candidate) if candidate is not None
                     else pb.STABILITY_PARAMETER_UNSPECIFIED)
        if parameter == pb.STABILITY_PARAMETER_MARGIN_RAD:
            out += "margin %.3f deg (%.4g rad)" % (DEG * value, value)
        elif parameter == pb.STABILITY_PARAMETER_WEIGHT_NM_PER_RAD:
            out += "lambda %.4g N m/rad" % value
        else:
            out += "stability parameter %.4g" % value
    return out


def _pair_label(pair) -> str:
    return f"{pair.candidate_a} - {pair.candidate_b}"


def _pair_rows(pairs, width: int) -> str:
    """The paired differences, one row each, the labels `width` wide; "*" where the difference's
    interval excludes 0 (a difference the experiment shows)."""
    out = ""
    for pair in pairs:
        has = pair.HasField("difference")
        d = pair.difference
        shown = "*" if has and (d.low_rad > 0.0 or d.high_rad < 0.0) else ""
        row = "%s %9s  %-20s %s" % (_pad(_pair_label(pair), width), _error_deg(d, has), _interval_deg(d, has), shown)
        out += row.rstrip(" ") + "\n"
    return out


def comparison_table(request, response) -> str:
    """grasp-client's table of a comparison (its FormatComparison, the same printf formats) of the
    server's values: the validation and bootstrap line; each candidate's cross-validated mean error
    with its interval, per finger, in-sample, failed and what it fitted on all conditions; the paired
    differences, starred where the interval excludes 0; and the same per subject."""
    out = _comparison_settings(request, response)
    level = "[%g%% interval]" % (100.0 * request.confidence) if request.confidence > 0.0 else "[interval]"
    width = _label_width([c.name for c in response.candidates], "candidate")
    out += "\nmean angular error (deg): cross-validated (held out), per finger, in-sample\n"
    out += "%s %9s  %-20s %8s %8s %8s %10s %7s  %s\n" % (
        _pad("candidate", width), "mean", level, "thumb", "index", "middle", "in-sample", "failed",
        "fitted on all conditions")
    for i, s in enumerate(response.candidates):
        f = s.per_finger
        row = "%s %9s  %-20s %8s %8s %8s %10.3f %7d  " % (
            _pad(s.name, width), _error_deg(s.cross_validated, s.HasField("cross_validated")),
            _interval_deg(s.cross_validated, s.HasField("cross_validated")),
            _error_deg(f.thumb, f.HasField("thumb")), _error_deg(f.index, f.HasField("index")),
            _error_deg(f.middle, f.HasField("middle")), DEG * s.in_sample_mean_error_rad, s.failed_count)
        row += _fitted_on_all(s, request.candidates[i] if i < len(request.candidates) else None)
        out += row.rstrip(" ") + "\n"
    if response.pairs:
        out += "\npaired differences (deg; below 0: a predicts better; * the interval excludes 0)\n"
        pair_width = _label_width([_pair_label(p) for p in response.pairs], "a - b")
        out += "%s %9s  %s\n" % (_pad("a - b", pair_width), "mean", level)
        out += _pair_rows(response.pairs, pair_width)
    for subject in response.per_subject:
        out += "\nsubject %s, %d conditions\n" % (subject.subject, subject.condition_count)
        subject_width = _label_width([_pair_label(p) for p in subject.pairs] + [c.name for c in subject.candidates],
                                     "candidate")
        out += "%s %9s  %s\n" % (_pad("candidate", subject_width), "mean", level)
        for c in subject.candidates:
            has = c.HasField("cross_validated")
            out += "%s %9s  %s\n" % (_pad(c.name, subject_width), _error_deg(c.cross_validated, has),
                                     _interval_deg(c.cross_validated, has))
        out += _pair_rows(subject.pairs, subject_width)
    return out


def _print_comparison(comparison, fmt):
    """compare's output: grasp-client's JSON, CSV or table of the response (and of its request,
    for the settings and the kind of each fitted value)."""
    if fmt == "json":
        sys.stdout.write(output_json(comparison.message) + "\n")
    elif fmt == "csv":
        write_csv(comparison_records(comparison.request, comparison.message), COMPARISON_TABLE_COLUMNS, sys.stdout)
    else:
        sys.stdout.write(comparison_table(comparison.request, comparison.message))


def _add_common(parser, suppress: bool):
    """The connection flags, before the command (with their defaults) and, `suppress`ed, after it: a
    subcommand's parser sets only those given after it, which override those given before."""
    def default(value):
        return argparse.SUPPRESS if suppress else value
    parser.add_argument("--address", default=default(os.environ.get("GRASP_ADDRESS", "127.0.0.1:50051")),
                        help="HOST:PORT, dns:///NAME:PORT, or several separated by commas (env GRASP_ADDRESS)")
    parser.add_argument("--deadline", type=float, default=default(60.0), help="seconds per call")
    parser.add_argument("--retries", type=int, default=default(5), help="attempts per call while UNAVAILABLE")
    parser.add_argument("--chunk-size", type=int, default=default(1000), help="conditions per call")
    parser.add_argument("--in-flight", type=int, default=default(4), help="chunks in flight at once")
    parser.add_argument("--tls", action="store_true", default=default(False),
                        help="TLS (with the system's CAs unless --ca)")
    parser.add_argument("--ca", default=default(None), help="PEM CA of the server's certificate (TLS)")
    parser.add_argument("--cert", default=default(None), help="PEM client certificate for mutual TLS")
    parser.add_argument("--key", default=default(None), help="PEM private key of --cert")
    parser.add_argument("--token-file", default=default(None),
                        help="send 'authorization: Bearer <token>' with the token in this file "
                             "(env GRASP_TOKEN: the token)")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m grasp_client", description=__doc__.split("\n")[0],
                                     epilog="exit codes: 0 ok, 1 the call failed (or NOT_SERVING), 2 usage, "
                                            "3 unreadable input, 4 some conditions of a batch failed")
    _add_common(parser, suppress=False)
    common = argparse.ArgumentParser(add_help=False)  # the same flags after the command, as grasp-client's
    _add_common(common, suppress=True)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    pr = sub.add_parser("predict", parents=[common],
                        help="one condition: FILE is a PredictGraspRequest in proto3 JSON, or give it by flags; "
                             "--grip-forces predicts at each grip force (SweepGripForce)")
    pr.add_argument("condition", nargs="?", metavar="FILE", help="PredictGraspRequest in proto3 JSON")
    pr.add_argument("--contact", action="append",
                    help="px,py,pz,nx,ny,nz,mu three times (thumb, index, middle; m); an 8th value gamma (m) "
                         "makes it a soft finger")
    pr.add_argument("--weights", choices=enum_names(types_pb2.WeightPreset), help="weight preset")
    pr.add_argument("--weight-n", type=float, help="object weight (gravity), N")
    pr.add_argument("--grip-force", type=float, help="grip force, N")
    pr.add_argument("--model", choices=enum_names(types_pb2.Model), help="all but min-torque need --grip-force")
    pr.add_argument("--margin-rad", type=float, help="stable-min-torque: each force this far inside its cone, rad")
    pr.add_argument("--stability-weight", type=float, help="tradeoff: N m per rad")
    pr.add_argument("--grip-forces", type=lambda t: _numbers(t, "--grip-forces"),
                    help="G1,G2,...: grip forces to predict at, N")
    pr.add_argument("--palm-pose", type=lambda t: _numbers(t, "--palm-pose"),
                    help="x,y,z,rx,ry,rz: the palm's origin in the object frame (m) and a rotation vector (rad)")
    pr.add_argument("--thumb-ip-rad", type=float, help="the thumb's IP angle for inverse kinematics, rad")
    _add_format(pr)
    pr.add_argument("--plot", help="write the forces and force triangle to this PNG or SVG")
    ev = sub.add_parser("evaluate", parents=[common],
                        help="a batch: an EvaluateConditionsRequest in proto3 JSON; prints a summary")
    ev.add_argument("batch", metavar="FILE")
    _add_format(ev)
    ev.add_argument("--per-condition", action="store_true", help="a row per condition")
    ev.add_argument("--allow-partial", action="store_true",
                    help=f"exit 0 when some conditions failed (else exit {EXIT_SOME_CONDITIONS_FAILED})")
    ev.add_argument("--timing", action="store_true", help="the call's time on stderr")
    ev.add_argument("--plot", help="write a panel per condition to this PNG or SVG")
    fi = sub.add_parser("fit", parents=[common], help="fits K to a batch's observed forces (FitWeights)")
    fi.add_argument("batch", metavar="FILE")
    fi.add_argument("--free", type=lambda t: [int(v) for v in t.split(",")],
                    help="J1,J2,...: the joints (0..11) to fit (default all)")
    fi.add_argument("--evaluations", type=int, default=0, help="evaluations per start")
    fi.add_argument("--stall-evaluations", type=_integer(1, INT32_MAX, "a positive integer"), default=0,
                    help="a start's derivative-free search ends after this many evaluations without progress "
                         "(default 200; at least --evaluations: never)")
    fi.add_argument("--per-subject", action="store_true",
                    help="also fit each subject's conditions alone (the batch's subjects)")
    _add_format(fi)
    co = sub.add_parser("compare", parents=[common],
                        help="which model predicts a batch's held-out observed forces best (CompareModels): each "
                             "candidate's cross-validated mean angular error with its bootstrap interval, the paired "
                             "differences and the same per subject; give fits a long --deadline")
    co.add_argument("batch", metavar="FILE", help="EvaluateConditionsRequest in proto3 JSON, with observed forces")
    co.add_argument("--candidates", type=_candidate_names, action="append",
                    help=f"NAME,...: the models to compare, from {'|'.join(COMMON_CANDIDATES)} (default "
                         f"{'|'.join(DEFAULT_CANDIDATES)}); fitted-K fits all 12 weights, fitted-margin and "
                         "fitted-lambda choose from the server's grid")
    co.add_argument("--validation", choices=VALIDATION_SCHEMES, default="loo",
                    help="the folds: leave one condition out, k-fold, or leave one subject out (every condition "
                         "names its subject); default loo")
    co.add_argument("--folds", type=_integer(1, INT32_MAX, "a positive integer"),
                    help="k-fold: the number of folds (default 5)")
    co.add_argument("--fold-seed", type=_integer(0, UINT64_MAX, "a non-negative integer"),
                    help="k-fold: the seed of the shuffle into folds (default 0)")
    co.add_argument("--bootstrap", type=_integer(1, INT32_MAX, "a positive integer"), default=2000,
                    help="resamples of the conditions for the intervals (100 to 20000; default 2000)")
    co.add_argument("--bootstrap-seed", type=_integer(0, UINT64_MAX, "a non-negative integer"), default=0,
                    help="the resampling's seed (default 0)")
    co.add_argument("--confidence", type=_confidence, default=0.95, help="of the intervals, in (0, 1); default 0.95")
    co.add_argument("--evaluations", type=_integer(1, INT32_MAX, "a positive integer"),
                    help="fitted-K: evaluations per start of each fit (default 3000)")
    _add_format(co)
    he = sub.add_parser("health", parents=[common], help="grpc.health.v1 Check; exit 0 when SERVING")
    he.add_argument("--service", default="", help="the service to ask for (default: the server)")
    fm = sub.add_parser("focus-map", parents=[common],
                        help="plot the valid-focus map of one condition of a batch")
    fm.add_argument("batch")
    fm.add_argument("out")
    fm.add_argument("--condition", type=int, default=0, help="index of the condition")
    cj = sub.add_parser("csv-to-json", parents=[common], help="convert a CSV batch to proto3 JSON")
    cj.add_argument("csv")
    cj.add_argument("out")
    cj.add_argument("--options", help="a JSON file of BatchOptions")
    return parser


# Flags whose values may begin with '-' (a negative first number), which argparse takes for a flag.
_LIST_FLAGS = ("--contact", "--palm-pose", "--grip-forces", "--free", "--weight-n", "--grip-force",
               "--margin-rad", "--stability-weight", "--thumb-ip-rad")


def _join_list_values(argv):
    """--contact -0.02,... as --contact=-0.02,..., so that argparse reads it as grasp-client does."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] in _LIST_FLAGS and i + 1 < len(argv):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def main(argv=None) -> int:
    # The command line writes figures to files and shows none: Agg, whatever the environment's
    # default (importing plots leaves the backend alone, for notebooks).
    matplotlib.use("Agg")
    parser = _parser()
    args = parser.parse_args(_join_list_values(sys.argv[1:] if argv is None else list(argv)))
    if hasattr(args, "format"):  # predict, evaluate, fit, compare: --json is --format json
        if args.json and args.format not in (None, "json"):
            parser.error(f"--json is --format json; it conflicts with --format {args.format}")
        args.format = "json" if args.json else args.format or "table"
    if args.command == "compare":
        error = compare_usage_error(args)
        if error:
            parser.error(error)

    token = os.environ.get("GRASP_TOKEN")
    try:
        if args.token_file:
            with open(args.token_file, encoding="utf-8") as f:
                token = f.readline().rstrip()
        if args.command == "csv-to-json":
            options = None
            if args.options:
                with open(args.options, encoding="utf-8") as f:
                    options = json.load(f)
            request = batch_from_csv(args.csv, options)
            with open(args.out, "w", encoding="utf-8") as f:
                f.write(to_json(request) + "\n")
            print(f"wrote {args.out} ({len(request.conditions)} conditions)")
            return 0
        request = None
        if args.command in ("evaluate", "focus-map", "fit", "compare"):
            request = load_batch(args.batch)
        elif args.command == "predict" and args.condition:
            load_condition(args.condition)  # an unreadable file is exit 3, before the flags
    except (OSError, ValueError) as e:
        print(f"grasp_client: {e}", file=sys.stderr)
        return 3
    if args.command == "predict":
        try:
            request = predict_request(args)
        except ValueError as e:
            print(f"grasp_client: {e}", file=sys.stderr)
            return 2

    tls = None
    if args.tls or args.ca or args.cert:
        tls = TlsOptions(ca_file=args.ca, cert_file=args.cert, key_file=args.key)
    try:
        client = GraspClient(args.address, deadline_s=args.deadline, max_attempts=args.retries,
                             chunk_size=args.chunk_size, max_in_flight=args.in_flight, tls=tls, token=token)
    except ValueError as e:  # a malformed address
        print(f"grasp_client: --address (or GRASP_ADDRESS): {e}", file=sys.stderr)
        return 2
    try:
        if args.command == "health":
            serving = client.health(args.service)
            print("SERVING" if serving else "NOT_SERVING")
            return 0 if serving else 1
        if args.command == "evaluate":
            if args.timing:  # warm the channel so that the timing is the batch's, not the connection's
                client.health()
            start = time.monotonic()
            result = client.evaluate(request, progress=progress_bar())
            seconds = time.monotonic() - start
            if args.timing:
                n = len(request.conditions)
                print(f"evaluate: {n} conditions in {seconds:.3f} s ({1e6 * seconds / max(1, n):.1f} us per "
                      f"condition; chunks of {args.chunk_size}, {args.in_flight} in flight)", file=sys.stderr)
            if args.format == "csv":
                result.to_csv(sys.stdout)
            elif args.format == "json":
                print(json_with_defaults(result.response))
            else:
                if args.per_condition:
                    _print_per_condition(result)
                print(result.summary_table())
            if args.plot:
                plots.save(plots.batch_overview(request, result), args.plot)
            if result.failed_count and not args.allow_partial:
                print(f"grasp_client: {result.failed_count} of {len(result.results)} conditions failed "
                      f"(exit {EXIT_SOME_CONDITIONS_FAILED}; --allow-partial exits 0)", file=sys.stderr)
                return EXIT_SOME_CONDITIONS_FAILED
            return 0
        if args.command == "fit":
            fit = client.fit_weights(request, free_joints=args.free, max_evaluations_per_start=args.evaluations,
                                     per_subject=args.per_subject, stall_evaluations=args.stall_evaluations)
            _print_fit(fit, args.format)
            return 0
        if args.command == "compare":  # the request grasp-client sends: every setting, folds when given
            comparison = client.compare_models(
                request, args.candidates, validation=args.validation, folds=args.folds or 0,
                fold_seed=args.fold_seed or 0, bootstrap_samples=args.bootstrap, bootstrap_seed=args.bootstrap_seed,
                confidence=args.confidence, max_evaluations_per_start=args.evaluations or 0)
            _print_comparison(comparison, args.format)
            return 0
        if args.command == "predict":
            if args.grip_forces is not None:
                _print_sweep(args.grip_forces, client.sweep_grip_force(request.condition, args.grip_forces),
                             args.format)
                return 0
            prediction = client.predict(request)
            if args.format == "csv":
                prediction.to_csv(sys.stdout)
            elif args.format == "json":
                print(json_with_defaults(prediction.message))
            else:
                _print_prediction_table(prediction)
            if args.plot:
                plots.save(plots.prediction_figure(request.condition.contacts, prediction), args.plot)
            return 0
        if args.command == "focus-map":
            if not 0 <= args.condition < len(request.conditions):
                print(f"grasp_client: --condition must lie in 0..{len(request.conditions) - 1}", file=sys.stderr)
                return 2
            contacts = request.conditions[args.condition].condition.contacts
            fig, ax = plots.plt.subplots(figsize=(5, 5))
            plots.plot_valid_focus_map(ax, client.valid_focus_map(contacts), contacts,
                                       title=request.conditions[args.condition].id)
            plots.save(fig, args.out)
            return 0
    except GraspError as e:
        print(f"grasp_client: {e}", file=sys.stderr)
        for field, description in e.violations[:20]:
            print(f"  {field}: {description}", file=sys.stderr)
        return 1
    except ValueError as e:
        print(f"grasp_client: {e}", file=sys.stderr)
        return 2
    finally:
        client.close()
    return 2


if __name__ == "__main__":
    sys.exit(main())
