"""Plain Python and numpy views of the service's responses."""
import math
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from ._stubs import grasp_service_pb2 as pb
from ._stubs import types_pb2
from .enum_names import enum_name
from .output_formats import BatchTable, FitTable, PredictionTable

FINGERS = ("thumb", "index", "middle")


def _vec(v) -> np.ndarray:
    return np.array([v.x, v.y, v.z], dtype=float)


@dataclass
class Prediction(PredictionTable):
    """One prediction. SI units; vectors in the object frame O (docs/model.md); the rows of the
    (3, ...) arrays are the fingers thumb, index, middle.

    forces               (3, 3) N: the force each finger applies to the object, in O
    manipulating_forces  (3, 3) N, in O: its part -G^+ w_ext that balances the load
    internal_forces      (3, 3) N, in O: its part E y that squeezes
    normal_torques       (3,) N m: the torque about each surface normal (0 at hard fingers)
    joint_torques        (12,) N m: J^T t, thumb joints 1..4, index 1..4, middle 1..4
    joint_angles         (12,) rad, in the same order
    cost                 float, N m: ||K tau|| (K dimensionless)
    grip_force           float, N: the perimeter of the internal-force triangle
    focus                (3,) m, in O: the force focus; None when undefined
    focus_residual       float, m: RMS distance of the focus to the force lines
    stable               bool: every finger pushes, inside its friction cone (and torsional limit)
    solver_status        str, e.g. "SOLVER_STATUS_CONVERGED"
    constraints          a dict per finger: normal_force_n (N, > 0 pushing), tangential_force_n (N),
                         friction_margin_n (N, >= 0 inside the cone), friction_angle_margin_rad
                         (rad, None for a zero force), unilateral_holds, friction_holds,
                         torsional_margin_nm (N m), torsional_holds
    hand_jacobian        (9, 12) m/rad when requested (include_hand_jacobian), else None: contact
                         velocity in O (rows thumb x y z, index x y z, middle x y z) per joint rate
    joint_positions      (3, 5, 3) m, in O, else None (a batch sends them when asked,
                         include_joint_positions): per finger the origins of its joints 1..4 (joint
                         1 at its base in the palm) and its fingertip, the posture's segments; with a
                         posture by inverse kinematics the fingertip is the contact (the average
                         posture's: the mean contact)
    warnings             a dict each: reason ("WARNING_REASON_..."), field, message
    message              the grasp.v1 Prediction it was made from
    """
    forces: np.ndarray
    manipulating_forces: np.ndarray
    internal_forces: np.ndarray
    normal_torques: np.ndarray
    joint_torques: np.ndarray
    joint_angles: np.ndarray
    cost: float
    grip_force: float
    focus: Optional[np.ndarray]
    focus_residual: float
    stable: bool
    solver_status: str
    constraints: List[dict]
    hand_jacobian: Optional[np.ndarray]
    joint_positions: Optional[np.ndarray]
    warnings: List[dict]
    message: types_pb2.Prediction = field(repr=False)

    @classmethod
    def from_message(cls, p: types_pb2.Prediction) -> "Prediction":
        c = [{"normal_force_n": f.constraints.normal_force_n,
              "tangential_force_n": f.constraints.tangential_force_n,
              "friction_margin_n": f.constraints.friction_margin_n,
              "friction_angle_margin_rad": (f.constraints.friction_angle_margin_rad  # None: zero force
                                            if f.constraints.HasField("friction_angle_margin_rad") else None),
              "unilateral_holds": f.constraints.unilateral_holds,
              "friction_holds": f.constraints.friction_holds,
              "torsional_margin_nm": f.constraints.torsional_margin_nm,
              "torsional_holds": f.constraints.torsional_holds} for f in p.fingers]
        jac = p.posture.hand_jacobian
        return cls(
            forces=np.array([_vec(f.force_n) for f in p.fingers]),
            manipulating_forces=np.array([_vec(f.manipulating_force_n) for f in p.fingers]),
            internal_forces=np.array([_vec(f.internal_force_n) for f in p.fingers]),
            normal_torques=np.array([f.normal_torque_nm for f in p.fingers]),
            joint_torques=np.array([t for f in p.fingers for t in f.joint_torques_nm]),
            joint_angles=np.array(list(p.posture.joint_angles_rad)),
            cost=p.cost_nm, grip_force=p.grip_force_n,
            focus=_vec(p.focus.position_m) if p.focus.defined else None,
            focus_residual=p.focus.residual_m, stable=p.stable,
            solver_status=types_pb2.SolverStatus.Name(p.solver_status), constraints=c,
            hand_jacobian=(np.array(jac.values).reshape(jac.rows, jac.cols) if jac.values else None),
            joint_positions=(np.array([[_vec(v) for v in f.joint_positions_m] for f in p.fingers])
                             if all(len(f.joint_positions_m) == 5 for f in p.fingers) and p.fingers else None),
            warnings=[{"reason": types_pb2.WarningReason.Name(w.reason), "field": w.field, "message": w.message}
                      for w in p.warnings],
            message=p)


@dataclass
class WeightFit(FitTable):
    """A FitWeights response: the fitted K, its errors, and each start's run.

    weights                (12,) dimensionless: the diagonal of K, thumb joints 1..4, index 1..4,
                           middle 1..4
    mean_error             float, rad: the mean angular error over every defined finger error
    per_finger_mean_error  (3,) rad: thumb, index, middle (NaN where a finger has no error)
    evaluations            int: objective evaluations over all runs
    best_run               int: index into runs of the best
    runs                   a dict per start: name ("Kb", "Kh", "uniform", "extra[i]"), initial and
                           fitted ((12,) K), initial_error and final_error (rad), evaluations, status,
                           derivative_free_search (bool: the derivative-free fallback ran)
    log_weight_standard_errors
                           (12,) the standard error of each fitted ln k (0 for weights not free;
                           with all free, the geometric mean held), None where not available
    message                the grasp.v1 FitWeightsResponse
    """
    weights: np.ndarray
    mean_error: float
    per_finger_mean_error: np.ndarray
    evaluations: int
    best_run: int
    runs: List[dict]
    log_weight_standard_errors: Optional[np.ndarray]
    message: pb.FitWeightsResponse = field(repr=False)

    @classmethod
    def from_message(cls, r: pb.FitWeightsResponse) -> "WeightFit":
        runs = [{"name": run.name, "initial": np.array(run.initial.values), "fitted": np.array(run.fitted.values),
                 "initial_error": run.initial_mean_error_rad, "final_error": run.final_mean_error_rad,
                 "evaluations": run.evaluations, "status": types_pb2.SolverStatus.Name(run.status),
                 "derivative_free_search": run.derivative_free_search}
                for run in r.runs]
        return cls(weights=np.array(r.weights.values), mean_error=r.mean_error_rad,
                   per_finger_mean_error=np.array([f.mean_rad if f.HasField("mean_rad") else np.nan
                                                   for f in r.per_finger]),
                   evaluations=r.evaluations, best_run=r.best_run, runs=runs,
                   log_weight_standard_errors=(np.array(r.log_weight_standard_errors)
                                               if len(r.log_weight_standard_errors) else None),
                   message=r)


@dataclass
class ConditionResult:
    """One condition of a batch: its prediction or why it failed, and its angular errors.

    id              str: the condition's id
    ok              bool: status_code is 0 (OK)
    status_code     int: a google.rpc.Code; status_message and violations (field, description) say why
    prediction      Prediction, None when not ok
    angular_errors  (3,) rad in [0, pi] (eq. 15), thumb, index, middle: predicted against observed
                    forces; NaN where undefined or not observed
    """
    id: str
    ok: bool
    status_code: int
    status_message: str
    violations: List[tuple]
    prediction: Optional[Prediction]
    angular_errors: np.ndarray


@dataclass
class FocusMap:
    """The valid-focus map (Fig. 3): which constraints hold when the force focus lies in each cell
    of a grid over the contact plane. Cell (iv, iu) is centred at origin + u[iu] x_axis + v[iv] y_axis.

    cells   (v_count, u_count) int: BOTH, FRICTION_ONLY, UNILATERAL_ONLY or NEITHER
    u       (u_count,) m: the cell centres along x_axis
    v       (v_count,) m: the cell centres along y_axis
    origin  (3,) m, in O: the contacts' centroid, the plane frame's origin
    x_axis  (3,) unit, in O: the plane's x (O's x projected onto the plane)
    y_axis  (3,) unit, in O: the plane's y (z is the plane's normal, non-negative z in O)
    """
    BOTH = 1
    FRICTION_ONLY = 2
    UNILATERAL_ONLY = 3
    NEITHER = 4
    cells: np.ndarray
    u: np.ndarray
    v: np.ndarray
    origin: np.ndarray
    x_axis: np.ndarray
    y_axis: np.ndarray

    @classmethod
    def from_message(cls, r: pb.ComputeValidFocusMapResponse) -> "FocusMap":
        g = r.grid
        du = (g.u_max_m - g.u_min_m) / g.u_count
        dv = (g.v_max_m - g.v_min_m) / g.v_count
        return cls(cells=np.array(r.cells, dtype=int).reshape(g.v_count, g.u_count),
                   u=g.u_min_m + du * (np.arange(g.u_count) + 0.5),
                   v=g.v_min_m + dv * (np.arange(g.v_count) + 0.5),
                   origin=_vec(r.plane.origin_m), x_axis=_vec(r.plane.x_axis),
                   y_axis=_vec(r.plane.y_axis))


class _Moments:
    """Count, mean and sum of squared deviations (M2) of an AngleStatistics message: the parts that
    merge (the parallel formula of Chan et al., as documented on the message)."""

    def __init__(self, message=None):
        self.n, self.mean, self.m2 = 0, 0.0, 0.0
        if message is not None and message.count > 0:
            self.n, self.mean = message.count, message.mean_rad
            if message.HasField("sum_squared_deviations_rad2"):
                self.m2 = message.sum_squared_deviations_rad2
            elif message.count > 1:  # a server older than the field: M2 = sd^2 (n - 1)
                self.m2 = message.sd_rad * message.sd_rad * (message.count - 1)

    def merge(self, other: "_Moments"):
        if other.n == 0:
            return
        if self.n == 0:
            self.n, self.mean, self.m2 = other.n, other.mean, other.m2
            return
        na, nb = float(self.n), float(other.n)
        n = na + nb
        delta = other.mean - self.mean
        self.mean += delta * nb / n
        self.m2 += other.m2 + delta * delta * na * nb / n
        self.n += other.n

    def fill(self, out):
        out.count = self.n
        if self.n > 0:  # no error: mean and SD stay unset, as the server leaves them
            out.mean_rad = self.mean
            out.sd_rad = math.sqrt(self.m2 / (self.n - 1)) if self.n > 1 else 0.0
        out.sum_squared_deviations_rad2 = self.m2


def merge_summaries(summaries) -> pb.BatchSummary:
    """The summary of the union of disjoint sets of results from their BatchSummary messages, in
    order: counts added, the angle statistics merged with the parallel formula. Equal to the
    server's single pass over all results to rounding (1e-12 relative is tested), not bit for bit."""
    per_finger = [_Moments() for _ in FINGERS]
    overall = _Moments()
    merged = pb.BatchSummary()
    for s in summaries:
        for i, a in enumerate(list(s.per_finger)[:len(FINGERS)]):
            per_finger[i].merge(_Moments(a))
        overall.merge(_Moments(s.overall))
        merged.solved_count += s.solved_count
        merged.stable_count += s.stable_count
        merged.failed_count += s.failed_count
    for m in per_finger:
        m.fill(merged.per_finger.add())
    overall.fill(merged.overall)
    return merged


class BatchResult(BatchTable):
    """The result of EvaluateConditions, as objects and numpy arrays, a row per condition in the
    batch's order (N conditions); SI units, vectors in the object frame O, fingers thumb, index, middle.

    results         list of N ConditionResult
    ids             list of N str
    ok              (N,) bool: the condition was solved (a failed one's forces, grip_force, focus: NaN)
    stable          (N,) bool: solved and stable
    forces          (N, 3, 3) N, in O: [condition, finger, x y z]
    grip_force      (N,) N
    focus           (N, 3) m, in O: NaN where undefined
    angular_errors  (N, 3) rad: NaN where undefined or not observed
    summary         the grasp.v1 BatchSummary (counts; angle statistics in rad); response, the
                    EvaluateConditionsResponse
    """

    def __init__(self, response: pb.EvaluateConditionsResponse):
        self.response = response
        self.results: List[ConditionResult] = []
        for r in response.results:
            errors = np.full(3, np.nan)
            if r.HasField("angular_errors"):
                for i, name in enumerate(FINGERS):
                    if r.angular_errors.HasField(name + "_rad"):
                        errors[i] = getattr(r.angular_errors, name + "_rad")
            ok = r.status.code == 0
            self.results.append(ConditionResult(
                id=r.id, ok=ok, status_code=r.status.code, status_message=r.status.message,
                violations=[(v.field, v.description) for v in r.status.field_violations],
                prediction=Prediction.from_message(r.prediction) if ok else None,
                angular_errors=errors))
        n = len(self.results)
        self.ids = [r.id for r in self.results]
        self.ok = np.array([r.ok for r in self.results], dtype=bool)
        self.stable = np.array([bool(r.prediction and r.prediction.stable) for r in self.results], dtype=bool)
        self.forces = np.full((n, 3, 3), np.nan)
        self.grip_force = np.full(n, np.nan)
        self.focus = np.full((n, 3), np.nan)
        for k, r in enumerate(self.results):
            if r.prediction is not None:
                self.forces[k] = r.prediction.forces
                self.grip_force[k] = r.prediction.grip_force
                if r.prediction.focus is not None:
                    self.focus[k] = r.prediction.focus
        self.angular_errors = np.array([r.angular_errors for r in self.results]).reshape(n, 3)

    @property
    def summary(self) -> pb.BatchSummary:
        return self.response.summary

    def summary_table(self) -> str:
        s = self.summary
        lines = [f"conditions {len(self.results)}   solved {s.solved_count}   stable "
                 f"{s.stable_count}   failed {s.failed_count}",
                 f"{'angular error (deg)':<22} {'n':>6} {'mean':>9} {'sd':>9}"]
        warned = {}  # reason -> conditions with it
        for r in self.results:
            for reason in {w["reason"] for w in (r.prediction.warnings if r.prediction else [])}:
                warned[reason] = warned.get(reason, 0) + 1
        if warned:
            count = sum(1 for r in self.results if r.prediction and r.prediction.warnings)
            by_reason = ", ".join(f"{warning_name(k)} {n}" for k, n in sorted(warned.items()))
            lines.insert(1, f"warnings   {count} conditions ({by_reason})")
        rows = list(zip(FINGERS, s.per_finger)) + [("overall", s.overall)]
        for name, a in rows:
            lines.append(f"{name:<22} {a.count:>6} {_degrees_or_dash(a, 'mean_rad'):>9} "
                         f"{_degrees_or_dash(a, 'sd_rad'):>9}")
        return "\n".join(lines)

    @property
    def failed_count(self) -> int:
        """Conditions with an error status (each failed alone; the others have results)."""
        return int(np.count_nonzero(~self.ok))


def warning_name(reason: str) -> str:
    """"no load" for WARNING_REASON_NO_LOAD: the typed name (enum_names), with spaces for humans."""
    return enum_name(types_pb2.WarningReason, types_pb2.WarningReason.Value(reason)).replace("-", " ")


def format_warnings(prediction: Prediction, indent: str = "") -> List[str]:
    """A line per warning of a prediction."""
    return [f"{indent}warning ({warning_name(w['reason'])}): " + (f"{w['field']}: " if w["field"] else "")
            + w["message"] for w in prediction.warnings]


def _degrees_or_dash(statistics, field: str) -> str:
    """A field of AngleStatistics in degrees to 2 decimals, or "-" when unset (no errors: no fit,
    not a perfect one)."""
    if statistics.count == 0 or not statistics.HasField(field):
        return "-"
    return f"{math.degrees(getattr(statistics, field)):.2f}"

