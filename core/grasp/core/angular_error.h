#pragma once
/// @file
/// Goodness of fit (paper eq. 15): the angle between observed and predicted contact forces.

#include <array>
#include <optional>
#include <vector>

#include "grasp/core/contact_plane.h"
#include "grasp/core/types.h"

namespace grasp {

/// The angle between two vectors, rad in [0, pi], by atan2(|a x b|, a . b); nullopt when either is
/// zero (no direction).
std::optional<double> AngleBetween(const Vector3& a, const Vector3& b);

/// Which components enter the angle.
enum class AngularErrorMode {
  kInPlane,  ///< the components in the contact plane (horizontal in the paper): the default
  k3d,       ///< all three components
};

/// Per-finger angular errors of one condition, rad; nullopt where a force has no direction.
using FingerAngularErrors = std::array<std::optional<double>, kNumFingers>;

FingerAngularErrors ComputeAngularErrors(const ContactPlane& plane, const ContactForces& observed,
                                         const ContactForces& predicted,
                                         AngularErrorMode mode = AngularErrorMode::kInPlane);

/// Mean and sample standard deviation (n - 1 in the denominator; 0 for n = 1) of a set of angles.
struct AngleStatistics {
  int count{0};
  double mean_rad{0.0};
  double sd_rad{0.0};
};

struct AngularErrorSummary {
  std::array<AngleStatistics, kNumFingers> per_finger;
  /// Over all fingers' errors pooled.
  AngleStatistics overall;
};

/// Summarises the defined errors over a set of conditions.
AngularErrorSummary SummariseAngularErrors(const std::vector<FingerAngularErrors>& errors);

}  // namespace grasp
