"""Batch files: the canonical proto3 JSON of EvaluateConditionsRequest (protobuf's own JSON
mapping), and a CSV import for spreadsheets.

CSV columns (one row a condition; header required; units in the names):
  id                                   condition id (unique)
  thumb_x_m, thumb_y_m, thumb_z_m      contact point in the object frame O, m
  thumb_nx, thumb_ny, thumb_nz         inward unit normal
  thumb_mu                             friction coefficient
  index_..., middle_...                the same for index and middle
optional:
  thumb_fx_n, thumb_fy_n, thumb_fz_n   observed force, N (all nine of the three fingers, or none)
  (index_f*_n, middle_f*_n likewise)
  grip_force_n                         grip force held constant for this condition, N
  weight_n                             object weight for this condition (gravity along -z), N
Batch options (weights, gravity, posture mode, ...) come from the `options` argument.
"""
import csv
import json
from typing import Optional, Union

from google.protobuf import json_format

from ._stubs import grasp_service_pb2 as pb

FINGERS = ("thumb", "index", "middle")


def _parse(text: str, message, source: str):
    try:
        return json_format.Parse(text, message)
    except json_format.ParseError as e:
        raise ValueError(f"{source}: {e}") from None


def load_batch(path_or_dict: Union[str, dict]) -> pb.EvaluateConditionsRequest:
    """An EvaluateConditionsRequest from a JSON file path or an already-loaded dict. Errors name
    the line and column (syntax) or the field (types and names)."""
    if isinstance(path_or_dict, dict):
        return json_format.ParseDict(path_or_dict, pb.EvaluateConditionsRequest())
    with open(path_or_dict, encoding="utf-8") as f:
        return _parse(f.read(), pb.EvaluateConditionsRequest(), path_or_dict)


def load_condition(path_or_dict: Union[str, dict]) -> pb.PredictGraspRequest:
    """A PredictGraspRequest from a JSON file path or dict."""
    if isinstance(path_or_dict, dict):
        return json_format.ParseDict(path_or_dict, pb.PredictGraspRequest())
    with open(path_or_dict, encoding="utf-8") as f:
        return _parse(f.read(), pb.PredictGraspRequest(), path_or_dict)


def to_json(message) -> str:
    """Canonical proto3 JSON, indented."""
    return json_format.MessageToJson(message, indent=1)


def _number(row: dict, column: str, line: int, source: str) -> float:
    value = row.get(column)
    if value is None or value.strip() == "":
        raise ValueError(f"{source}: line {line}: column {column} is missing or empty")
    try:
        return float(value)
    except ValueError:
        raise ValueError(f"{source}: line {line}: column {column}: not a number: {value!r}") from None


def batch_from_csv(path: str, options: Optional[Union[dict, pb.BatchOptions]] = None
                   ) -> pb.EvaluateConditionsRequest:
    """An EvaluateConditionsRequest from a CSV file (columns in this module's docstring)."""
    request = pb.EvaluateConditionsRequest()
    if isinstance(options, dict):
        json_format.ParseDict(options, request.options)
    elif options is not None:
        request.options.CopyFrom(options)
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames is None:
            raise ValueError(f"{path}: empty file (a header row is required)")
        missing = [f"{finger}_{c}" for finger in FINGERS
                   for c in ("x_m", "y_m", "z_m", "nx", "ny", "nz", "mu")
                   if f"{finger}_{c}" not in reader.fieldnames]
        if "id" not in reader.fieldnames:
            missing.insert(0, "id")
        if missing:
            raise ValueError(f"{path}: line 1: missing columns: {', '.join(missing)}")
        observed = [f"{finger}_f{a}_n" for finger in FINGERS for a in "xyz"]
        has_observed = [c in reader.fieldnames for c in observed]
        if any(has_observed) and not all(has_observed):
            raise ValueError(f"{path}: line 1: give all nine observed-force columns or none")
        for row in reader:
            line = reader.line_num
            c = request.conditions.add()
            c.id = row["id"]
            for finger in FINGERS:
                contact = c.condition.contacts.add()
                p, n = contact.position_m, contact.normal
                p.x, p.y, p.z = (_number(row, f"{finger}_{a}_m", line, path) for a in "xyz")
                n.x, n.y, n.z = (_number(row, f"{finger}_n{a}", line, path) for a in "xyz")
                contact.friction_coefficient = _number(row, f"{finger}_mu", line, path)
            if all(has_observed):
                for finger in FINGERS:
                    F = c.observed.forces_n.add()
                    F.x, F.y, F.z = (_number(row, f"{finger}_f{a}_n", line, path) for a in "xyz")
            if (row.get("grip_force_n") or "").strip():
                c.condition.grip_force_n = _number(row, "grip_force_n", line, path)
            if (row.get("weight_n") or "").strip():
                c.condition.object_weight.weight_n = _number(row, "weight_n", line, path)
    return request
