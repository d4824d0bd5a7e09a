"""Machine-readable output (docs/output-formats.md lists the columns): proto3 JSON with every field,
and tables as records, pandas data frames and CSV, with the units in the column names.

The values are the server's, never recomputed; angles only are converted, rad to deg. The CSV is
grasp-client's (client/cpp/output_formats.cc), byte for byte: the same header, the same numbers
(the shortest text that reads back to the same double), the same quoting. pandas is imported only
by `to_dataframe`.
"""
import csv
import math
import os
from typing import List

import grpc
from google.protobuf import json_format

from ._stubs import types_pb2

# "thumb", "index", "middle": the proto's finger names, lower case.
FINGER_NAMES = tuple(types_pb2.Finger.Name(f).removeprefix("FINGER_").lower()
                     for f in (types_pb2.FINGER_THUMB, types_pb2.FINGER_INDEX, types_pb2.FINGER_MIDDLE))
_FINGER_COLUMNS = ("force_x_n", "force_y_n", "force_z_n", "internal_force_x_n", "internal_force_y_n",
                   "internal_force_z_n", "normal_force_n", "tangential_force_n", "friction_margin_n",
                   "friction_angle_margin_deg", "angular_error_deg")
# The result table: a row a condition of a batch, or a prediction.
RESULT_COLUMNS = (("id", "status") + tuple(f"{finger}_{c}" for finger in FINGER_NAMES for c in _FINGER_COLUMNS)
                  + ("stable", "grip_force_n", "cost_nm", "solver_status", "focus_x_m", "focus_y_m", "focus_z_m",
                     "warnings"))
# The fit table: a row a start (run) of FitWeights' search; k: the fitted weights, joints 1..4.
FIT_COLUMNS = (("run", "solver_status", "initial_mean_error_deg", "final_mean_error_deg", "evaluations", "best")
               + tuple(f"{finger}_k{j}" for finger in FINGER_NAMES for j in range(1, 5)))
# Columns that are text or true/false; every other one is a number.
_TEXT_COLUMNS = {"id", "status", "solver_status", "warnings", "run"}
_BOOL_COLUMNS = {"stable", "best"}
_STATUS_NAMES = {s.value[0]: s.name for s in grpc.StatusCode}


def json_with_defaults(message) -> str:
    """Proto3 JSON, indented, with the fields at their default values too: a 0.0 force component or
    a false `stable` is printed, not left out. Unset optional fields (an angular error without
    observed forces) stay out."""
    return json_format.MessageToJson(message, indent=1, including_default_value_fields=True)


def prediction_record(prediction: types_pb2.Prediction, id: str = "", angular_errors=None) -> dict:
    """A row of the result table as a dict, column -> value: numbers as floats, None where the cell
    is empty (an undefined focus, a zero force's friction angle margin, no angular error); warnings
    as their reasons' names joined by ";" ("" when there are none)."""
    record = {"id": id, "status": _STATUS_NAMES[0]}
    for i, finger in enumerate(FINGER_NAMES):
        if i >= len(prediction.fingers):
            record.update({f"{finger}_{c}": None for c in _FINGER_COLUMNS})
            continue
        f = prediction.fingers[i]
        c = f.constraints
        values = (f.force_n.x, f.force_n.y, f.force_n.z, f.internal_force_n.x, f.internal_force_n.y,
                  f.internal_force_n.z, c.normal_force_n, c.tangential_force_n, c.friction_margin_n,
                  math.degrees(c.friction_angle_margin_rad) if c.HasField("friction_angle_margin_rad") else None,
                  math.degrees(getattr(angular_errors, finger + "_rad"))
                  if angular_errors is not None and angular_errors.HasField(finger + "_rad") else None)
        record.update({f"{finger}_{column}": v for column, v in zip(_FINGER_COLUMNS, values)})
    record.update({"stable": prediction.stable, "grip_force_n": prediction.grip_force_n,
                   "cost_nm": prediction.cost_nm,
                   "solver_status": types_pb2.SolverStatus.Name(prediction.solver_status)})
    focus = prediction.focus
    for axis in "xyz":
        record[f"focus_{axis}_m"] = getattr(focus.position_m, axis) if focus.defined else None
    reasons = [types_pb2.WarningReason.Name(w.reason) for w in prediction.warnings]
    record["warnings"] = ";".join(dict.fromkeys(reasons))  # each reason once, in the order first found
    return record


def condition_record(result) -> dict:
    """A row of the result table for a ConditionResult message: a failed condition's has its id,
    its status and None elsewhere."""
    if result.status.code != 0:
        record = dict.fromkeys(RESULT_COLUMNS)
        record.update({"id": result.id, "status": _STATUS_NAMES.get(result.status.code, "UNKNOWN")})
        return record
    return prediction_record(result.prediction, result.id,
                             result.angular_errors if result.HasField("angular_errors") else None)


def fit_records(response) -> List[dict]:
    """The fit table of a FitWeightsResponse message: a dict per run."""
    records = []
    for r, run in enumerate(response.runs):
        record = {"run": run.name, "solver_status": types_pb2.SolverStatus.Name(run.status),
                  "initial_mean_error_deg": math.degrees(run.initial_mean_error_rad),
                  "final_mean_error_deg": math.degrees(run.final_mean_error_rad),
                  "evaluations": run.evaluations, "best": r == response.best_run}
        fitted = list(run.fitted.values)
        for k, column in enumerate(FIT_COLUMNS[6:]):
            record[column] = fitted[k] if k < len(fitted) else None
        records.append(record)
    return records


def csv_cell(value) -> str:
    """A value as the tables write it: "" for None, true/false, an integer as is, a float as the
    shortest text that reads back to it (Python's repr, without a trailing ".0")."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        text = repr(value)
        return text[:-2] if text.endswith(".0") else text
    return str(value)


def write_csv(records, columns, path_or_file) -> None:
    """Writes the header and a line per record to a path or an open text file."""
    def write(f):
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(columns)
        for record in records:
            writer.writerow([csv_cell(record[c]) for c in columns])
    if isinstance(path_or_file, (str, os.PathLike)):
        with open(path_or_file, "w", newline="", encoding="utf-8") as f:
            write(f)
    else:
        write(path_or_file)


def dataframe(records, columns):
    """A pandas DataFrame of the records, the columns in order: numbers as float64 (NaN for empty
    cells, integers as int64), true/false as pandas' nullable boolean, text as object."""
    import pandas  # only here: the rest of the client does not need it

    frame = pandas.DataFrame.from_records(list(records), columns=list(columns))
    for column in columns:
        if column in _BOOL_COLUMNS:
            frame[column] = frame[column].astype("boolean")
        elif column not in _TEXT_COLUMNS:
            frame[column] = pandas.to_numeric(frame[column])
    return frame


class _Table:
    """to_dataframe() and to_csv(path) from a subclass's to_records() and `columns`."""
    columns = RESULT_COLUMNS

    def to_records(self) -> List[dict]:
        raise NotImplementedError

    def to_dataframe(self):
        """The table as a pandas DataFrame, the columns in order (pandas is imported now, not before)."""
        return dataframe(self.to_records(), self.columns)

    def to_csv(self, path_or_file) -> None:
        """The table as CSV, the header (units in the names) first, to a path or an open text file."""
        write_csv(self.to_records(), self.columns, path_or_file)


class PredictionTable(_Table):
    """The result table of a Prediction (its `message`): one row, id empty, status OK."""

    def to_records(self) -> List[dict]:
        """One dict, column -> value (docs/output-formats.md): floats, None where a cell is empty."""
        return [prediction_record(self.message)]


class BatchTable(_Table):
    """The result table of a BatchResult (its `response`): a row per condition, in order."""

    def to_records(self) -> List[dict]:
        """A dict per condition, column -> value (docs/output-formats.md): floats, None where a cell
        is empty (every cell but id and status of a failed condition)."""
        return [condition_record(r) for r in self.response.results]


class FitTable(_Table):
    """The fit table of a WeightFit (its `message`): a row per start of the search."""
    columns = FIT_COLUMNS

    def to_records(self) -> List[dict]:
        """A dict per run, column -> value (docs/output-formats.md)."""
        return fit_records(self.message)
