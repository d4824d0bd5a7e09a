#pragma once
/// @file
/// Goodness of fit (paper eq. 15): the angle between observed and predicted contact forces.

#include <array>
#include <optional>
#include <vector>

#include "grasp/core/analysis/angle_statistics.h"
#include "grasp/core/statics/contact_plane.h"
#include "grasp/core/types.h"

namespace grasp::core {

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

/// The statistics of the angular errors of a set of conditions, per finger and pooled.
struct AngularErrorSummary {
  std::array<AngleStatistics, kNumFingers> per_finger;
  /// Over all fingers' errors pooled.
  AngleStatistics overall;

  /// Adds one condition's defined errors (in finger order).
  void Add(const FingerAngularErrors& errors);
  /// Adds a summary of other conditions (AngleStatistics::Merge per finger and pooled).
  void Merge(const AngularErrorSummary& other);
};

/// Summarises the defined errors over a set of conditions, in order (Welford's method).
AngularErrorSummary SummariseAngularErrors(const std::vector<FingerAngularErrors>& errors);

}  // namespace grasp::core
