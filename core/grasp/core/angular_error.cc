#include "grasp/core/angular_error.h"

#include <cmath>

namespace grasp {
namespace {

// Welford's running mean and variance.
struct Accumulator {
  int n = 0;
  double mean = 0.0;
  double m2 = 0.0;
  void Add(double x) {
    ++n;
    const double delta = x - mean;
    mean += delta / n;
    m2 += delta * (x - mean);
  }
  AngleStatistics Statistics() const {
    return {n, n > 0 ? mean : 0.0, n > 1 ? std::sqrt(m2 / (n - 1)) : 0.0};
  }
};

}  // namespace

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

AngularErrorSummary SummariseAngularErrors(const std::vector<FingerAngularErrors>& errors) {
  std::array<Accumulator, kNumFingers> per_finger;
  Accumulator overall;
  for (const FingerAngularErrors& e : errors) {
    for (int i = 0; i < kNumFingers; ++i) {
      if (!e[i]) continue;
      per_finger[i].Add(*e[i]);
      overall.Add(*e[i]);
    }
  }
  AngularErrorSummary summary;
  for (int i = 0; i < kNumFingers; ++i) summary.per_finger[i] = per_finger[i].Statistics();
  summary.overall = overall.Statistics();
  return summary;
}

}  // namespace grasp
