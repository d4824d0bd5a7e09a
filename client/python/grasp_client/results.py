"""Plain Python and numpy views of the service's responses."""
import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional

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
                           derivative_free_search (bool: the derivative-free fallback ran),
                           stalled (bool: that search ended on stall_evaluations, before its
                           budget)
    log_weight_standard_errors
                           (12,) the standard error of each fitted ln k (0 for weights not free;
                           with all free, the geometric mean held), None where not available
    per_subject            fit_weights(per_subject=True): subject -> a dict of its own fit
                           (condition_count, weights (12,), mean_error (rad), per_finger_mean_error
                           (3,) rad, evaluations, log_weight_standard_errors (12,) or None), in the
                           order the subjects first appear; else empty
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
    per_subject: Dict[str, dict] = field(default_factory=dict)

    @classmethod
    def from_message(cls, r: pb.FitWeightsResponse) -> "WeightFit":
        runs = [{"name": run.name, "initial": np.array(run.initial.values), "fitted": np.array(run.fitted.values),
                 "initial_error": run.initial_mean_error_rad, "final_error": run.final_mean_error_rad,
                 "evaluations": run.evaluations, "status": types_pb2.SolverStatus.Name(run.status),
                 "derivative_free_search": run.derivative_free_search, "stalled": run.stalled}
                for run in r.runs]
        return cls(weights=np.array(r.weights.values), mean_error=r.mean_error_rad,
                   per_finger_mean_error=np.array([f.mean_rad if f.HasField("mean_rad") else np.nan
                                                   for f in r.per_finger]),
                   evaluations=r.evaluations, best_run=r.best_run, runs=runs,
                   log_weight_standard_errors=(np.array(r.log_weight_standard_errors)
                                               if len(r.log_weight_standard_errors) else None),
                   message=r,
                   per_subject={s.subject: {
                       "condition_count": s.condition_count, "weights": np.array(s.weights.values),
                       "mean_error": s.mean_error_rad,
                       "per_finger_mean_error": np.array([f.mean_rad if f.HasField("mean_rad") else np.nan
                                                          for f in s.per_finger]),
                       "evaluations": s.evaluations,
                       "log_weight_standard_errors": (np.array(s.log_weight_standard_errors)
                                                      if len(s.log_weight_standard_errors) else None)}
                       for s in r.per_subject})


@dataclass
class ErrorInterval:
    """A mean angular error and its bootstrap percentile confidence interval, rad (grasp.v1's
    ErrorInterval): the estimate on the conditions as they are, the interval's low and high ends."""
    estimate_rad: float
    low_rad: float
    high_rad: float

    @classmethod
    def from_message(cls, m: pb.ErrorInterval) -> "ErrorInterval":
        return cls(estimate_rad=m.estimate_rad, low_rad=m.low_rad, high_rad=m.high_rad)

    def degrees(self) -> tuple:
        """(estimate, low, high) in degrees."""
        return math.degrees(self.estimate_rad), math.degrees(self.low_rad), math.degrees(self.high_rad)


def _interval_or_none(parent, name: str) -> Optional[ErrorInterval]:
    return ErrorInterval.from_message(getattr(parent, name)) if parent.HasField(name) else None


@dataclass
class CandidateScore:
    """One candidate's scores in a ModelComparison (grasp.v1's CandidateScore).

    name                      str: the candidate's name
    cross_validated           ErrorInterval, rad: the mean of every held-out finger error (each
                              condition predicted by the parameters fitted without its fold); None
                              when no error was defined
    per_finger                dict thumb, index, middle -> ErrorInterval (None where a finger has no
                              defined error)
    in_sample_mean_error_rad  float, rad: the mean error with the parameters fitted on all
                              conditions (nothing fitted: the cross-validated error)
    failed_count              int: conditions whose held-out prediction failed (no error counted)
    fold_weights              (folds, 12) dimensionless, a fitted K's weights per fold (thumb
                              joints 1..4, index 1..4, middle 1..4); None when K is not fitted
    all_data_weights          (12,) the fitted K on all conditions; None when K is not fitted
    fold_stability_values     (folds,) a fitted stability parameter's value per fold (rad for the
                              margin, N m/rad for lambda); None when none is fitted
    all_data_stability_value  float, its value chosen on all conditions; None when none is fitted
    held_out_errors           (N, 3) rad, per condition in request order, thumb, index, middle:
                              its held-out errors (NaN where undefined or failed)
    """
    name: str
    cross_validated: Optional[ErrorInterval]
    per_finger: Dict[str, Optional[ErrorInterval]]
    in_sample_mean_error_rad: float
    failed_count: int
    fold_weights: Optional[np.ndarray]
    all_data_weights: Optional[np.ndarray]
    fold_stability_values: Optional[np.ndarray]
    all_data_stability_value: Optional[float]
    held_out_errors: np.ndarray

    @classmethod
    def from_message(cls, c: pb.CandidateScore) -> "CandidateScore":
        errors = np.array([[getattr(e, f + "_rad") if e.HasField(f + "_rad") else np.nan for f in FINGERS]
                           for e in c.held_out_errors], dtype=float).reshape(-1, 3)
        return cls(name=c.name, cross_validated=_interval_or_none(c, "cross_validated"),
                   per_finger={f: _interval_or_none(c.per_finger, f) for f in FINGERS},
                   in_sample_mean_error_rad=c.in_sample_mean_error_rad, failed_count=c.failed_count,
                   fold_weights=(np.array([list(w.values) for w in c.fold_weights], dtype=float)
                                 if len(c.fold_weights) else None),
                   all_data_weights=(np.array(c.all_data_weights.values, dtype=float)
                                     if c.HasField("all_data_weights") else None),
                   fold_stability_values=(np.array(c.fold_stability_values, dtype=float)
                                          if len(c.fold_stability_values) else None),
                   all_data_stability_value=(c.all_data_stability_value
                                             if c.HasField("all_data_stability_value") else None),
                   held_out_errors=errors)


@dataclass
class PairedDifference:
    """Candidate a's cross-validated mean error minus candidate b's (grasp.v1's PairedDifference):
    below 0, a predicts better; an interval that excludes 0 is a difference the experiment shows."""
    candidate_a: str
    candidate_b: str
    difference: ErrorInterval

    @classmethod
    def from_message(cls, p: pb.PairedDifference) -> "PairedDifference":
        return cls(candidate_a=p.candidate_a, candidate_b=p.candidate_b,
                   difference=ErrorInterval.from_message(p.difference))


@dataclass
class SubjectScores:
    """The scores over one subject's conditions (grasp.v1's SubjectScores): `candidates` maps each
    candidate with a defined error there, in the request's order, to its cross-validated error;
    `pairs` every pair with errors in common there."""
    subject: str
    condition_count: int
    candidates: Dict[str, ErrorInterval]
    pairs: List[PairedDifference]

    @classmethod
    def from_message(cls, s: pb.SubjectScores) -> "SubjectScores":
        return cls(subject=s.subject, condition_count=s.condition_count,
                   candidates={c.name: ErrorInterval.from_message(c.cross_validated) for c in s.candidates},
                   pairs=[PairedDifference.from_message(p) for p in s.pairs])


def _pandas(what: str):
    try:
        import pandas  # only here: the rest of the client does not need it
    except ImportError as error:
        raise ImportError(f"{what} needs pandas (Debian: apt-get install python3-pandas; "
                          f"else pip install pandas): {error}") from None
    return pandas


# The columns of ModelComparison.to_dataframe: the interval of the cross-validated error (cv_) and
# of each finger's, and the in-sample error, in degrees and in rad.
def _interval_columns(prefix: str, unit: str) -> tuple:
    return tuple(f"{prefix}_{part}_{unit}" for part in ("mean", "low", "high"))


COMPARISON_COLUMNS = ("candidate", "failed") + tuple(
    c for unit in ("deg", "rad")
    for c in sum((_interval_columns(prefix, unit) for prefix in ("cv",) + FINGERS), ()) + (f"in_sample_mean_{unit}",))
PAIR_COLUMNS = ("candidate_a", "candidate_b") + tuple(
    f"difference_{part}_{unit}" for unit in ("deg", "rad") for part in ("mean", "low", "high"))
SUBJECT_COLUMNS = ("subject", "condition_count", "candidate") + _interval_columns("cv", "deg") + \
    _interval_columns("cv", "rad")
SUBJECT_PAIR_COLUMNS = ("subject", "condition_count") + PAIR_COLUMNS


def _interval_cells(prefix: str, interval: Optional[ErrorInterval]) -> dict:
    """The interval's six cells, degrees and rad; NaN when there is none."""
    rad = ((interval.estimate_rad, interval.low_rad, interval.high_rad) if interval is not None
           else (math.nan,) * 3)
    cells = {}
    for unit, values in (("deg", [math.degrees(v) for v in rad]), ("rad", rad)):
        cells.update(zip(_interval_columns(prefix, unit), values))
    return cells


def _pair_cells(pair: PairedDifference) -> dict:
    return {"candidate_a": pair.candidate_a, "candidate_b": pair.candidate_b,
            **_interval_cells("difference", pair.difference)}


@dataclass
class ModelComparison:
    """A CompareModels response: each candidate's cross-validated error with its bootstrap
    confidence interval, the paired differences, the same per subject, and the folds. Every number
    is the server's; the data frames only convert rad to degrees (columns named _deg and _rad).

    candidates         list of CandidateScore, in the request's order
    pairs              list of PairedDifference: every pair, a before b in the request's order
    per_subject        list of SubjectScores, in the order the subjects first appear (empty when
                       no condition names one)
    fold_of_condition  (N,) int: the fold of each condition, in request order, from 0
    fold_count         int: how many folds
    fold_subjects      list of str: leave-one-subject-out, the subject of each fold (else empty)
    message            the grasp.v1 CompareModelsResponse
    request            the CompareModelsRequest it answers, when known (compare_models keeps it)
    """
    candidates: List[CandidateScore]
    pairs: List[PairedDifference]
    per_subject: List[SubjectScores]
    fold_of_condition: np.ndarray
    fold_count: int
    fold_subjects: List[str]
    message: pb.CompareModelsResponse = field(repr=False)
    request: Optional[pb.CompareModelsRequest] = field(default=None, repr=False)

    @classmethod
    def from_message(cls, r: pb.CompareModelsResponse,
                     request: Optional[pb.CompareModelsRequest] = None) -> "ModelComparison":
        return cls(candidates=[CandidateScore.from_message(c) for c in r.candidates],
                   pairs=[PairedDifference.from_message(p) for p in r.pairs],
                   per_subject=[SubjectScores.from_message(s) for s in r.per_subject],
                   fold_of_condition=np.array(r.fold_of_condition, dtype=int), fold_count=r.fold_count,
                   fold_subjects=list(r.fold_subjects), message=r, request=request)

    def candidate(self, name: str) -> CandidateScore:
        """The scores of the candidate `name`; KeyError when there is none."""
        for c in self.candidates:
            if c.name == name:
                return c
        raise KeyError(f"no candidate {name!r}; the candidates: {', '.join(c.name for c in self.candidates)}")

    def to_records(self) -> List[dict]:
        """A dict per candidate, COMPARISON_COLUMNS -> value (NaN where a finger has no error)."""
        records = []
        for c in self.candidates:
            record = {"candidate": c.name, "failed": c.failed_count}
            record.update(_interval_cells("cv", c.cross_validated))
            for finger in FINGERS:
                record.update(_interval_cells(finger, c.per_finger[finger]))
            record["in_sample_mean_deg"] = math.degrees(c.in_sample_mean_error_rad)
            record["in_sample_mean_rad"] = c.in_sample_mean_error_rad
            records.append(record)
        return records

    def to_dataframe(self):
        """A pandas DataFrame, a row per candidate (COMPARISON_COLUMNS): candidate, failed (its
        failed held-out predictions), then cv_mean/low/high (the cross-validated error and its
        interval) and thumb_, index_, middle_ the same, in degrees (_deg) and rad (_rad), and the
        in-sample mean error. pandas is imported now, not before."""
        return _pandas("ModelComparison.to_dataframe").DataFrame.from_records(
            self.to_records(), columns=list(COMPARISON_COLUMNS))

    def pairs_dataframe(self):
        """A pandas DataFrame, a row per pair (PAIR_COLUMNS): candidate_a, candidate_b and a's
        cross-validated error minus b's (difference_mean) with its interval, degrees and rad."""
        return _pandas("ModelComparison.pairs_dataframe").DataFrame.from_records(
            [_pair_cells(p) for p in self.pairs], columns=list(PAIR_COLUMNS))

    def subjects_dataframe(self):
        """A pandas DataFrame, a row per subject and candidate with an error there
        (SUBJECT_COLUMNS): subject, condition_count, candidate, and its cross-validated error over
        the subject's conditions with its interval, degrees and rad."""
        records = []
        for s in self.per_subject:
            for name, interval in s.candidates.items():
                record = {"subject": s.subject, "condition_count": s.condition_count, "candidate": name}
                record.update(_interval_cells("cv", interval))
                records.append(record)
        return _pandas("ModelComparison.subjects_dataframe").DataFrame.from_records(
            records, columns=list(SUBJECT_COLUMNS))

    def subject_pairs_dataframe(self):
        """A pandas DataFrame, a row per subject and pair with errors in common there
        (SUBJECT_PAIR_COLUMNS): as pairs_dataframe, over the subject's conditions."""
        records = [{"subject": s.subject, "condition_count": s.condition_count, **_pair_cells(p)}
                   for s in self.per_subject for p in s.pairs]
        return _pandas("ModelComparison.subject_pairs_dataframe").DataFrame.from_records(
            records, columns=list(SUBJECT_PAIR_COLUMNS))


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
    subject_summaries
                    subject -> its grasp.v1 BatchSummary, in the order the subjects first appear
                    (empty when no condition names one)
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

    @property
    def subject_summaries(self) -> Dict[str, pb.BatchSummary]:
        return {s.subject: s.summary for s in self.response.per_subject}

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

