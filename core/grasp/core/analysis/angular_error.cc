#include "grasp/core/analysis/angular_error.h"

#include <cmath>

namespace grasp::core {

std::optional<double> AngleBetween(const Vector3& a, const Vector3& b) {
  if (!(a.norm() > 0.0) || !(b.norm() > 0.0)) return std::nullopt;
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

FingerAngularErrors ComputeAngularErrors(const ContactPlane& plane, const ContactForces& observed,
                                         const ContactForces& predicted, AngularErrorMode mode) {
  FingerAngularErrors errors;
  for (Finger f : kAllFingers) {
    Vector3 a = FingerForce(observed, f);
    Vector3 b = FingerForce(predicted, f);
    if (mode == AngularErrorMode::kInPlane) {
      a = plane.Project(a);
      b = plane.Project(b);
    }
    errors[FingerIndex(f)] = AngleBetween(a, b);
  }
  return errors;
}

void AngularErrorSummary::Add(const FingerAngularErrors& errors) {
  for (int i = 0; i < kNumFingers; ++i) {
    if (!errors[i]) continue;
    per_finger[i].Add(*errors[i]);
    overall.Add(*errors[i]);
  }
}

void AngularErrorSummary::Merge(const AngularErrorSummary& other) {
  for (int i = 0; i < kNumFingers; ++i) per_finger[i].Merge(other.per_finger[i]);
  overall.Merge(other.overall);
}

AngularErrorSummary SummariseAngularErrors(const std::vector<FingerAngularErrors>& errors) {
  AngularErrorSummary summary;
  for (const FingerAngularErrors& e : errors) summary.Add(e);
  return summary;
}

}  // namespace grasp::core
