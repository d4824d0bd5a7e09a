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

std::optional<AngularResidual> ComputeAngularResidual(const ContactPlane& plane,
                                                      const Vector3& observed,
                                                      const Vector3& predicted,
                                                      AngularErrorMode mode) {
  if (mode == AngularErrorMode::kInPlane) {
    const Vector2 o = plane.InPlane(observed);
    const Vector2 p = plane.InPlane(predicted);
    if (!(o.norm() > 0.0) || !(p.norm() > 0.0)) return std::nullopt;
    // delta = atan2(p) - atan2(o), wrapped; d delta / dp = (-p_y, p_x) / |p|^2.
    AngularResidual r;
    r.value_rad = std::atan2(o.x() * p.y() - o.y() * p.x(), o.dot(p));
    r.gradient = (-p.y() * plane.x_axis + p.x() * plane.y_axis) / p.squaredNorm();
    return r;
  }
  const std::optional<double> angle = AngleBetween(observed, predicted);
  if (!angle) return std::nullopt;
  AngularResidual r;
  r.value_rad = *angle;
  // d angle / d b = -(a_hat - (a_hat . b_hat) b_hat) / (|b| sin angle); that vector has norm
  // sin angle.
  const Vector3 a_hat = observed.normalized();
  const Vector3 b_hat = predicted.normalized();
  const Vector3 w = a_hat - a_hat.dot(b_hat) * b_hat;
  const double sin_angle = w.norm();
  if (*angle > 1e-12 && sin_angle > 0.0) r.gradient = -w / (sin_angle * predicted.norm());
  return r;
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
