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

/// One finger's angular error as a residual with its derivative, for fits by Gauss-Newton
/// (weight_fit.h).
struct AngularResidual {
  /// kInPlane: the signed angle from the observed to the predicted in-plane force, rad in
  /// [-pi, pi], positive counterclockwise about the plane's normal; k3d: the angle, rad in [0, pi].
  /// Either way |value_rad| is ComputeAngularErrors' error, to rounding.
  double value_rad{0.0};
  /// d value_rad / d predicted force (3, rad/N, in O). k3d: zero where the angle is below 1e-12
  /// (the angle is not differentiable at 0).
  Vector3 gradient{Vector3::Zero()};
};

/// The residual of one finger: nullopt where ComputeAngularErrors' error is (a force without a
/// direction).
/// @param observed, predicted the finger's forces (3, N, in O).
std::optional<AngularResidual> ComputeAngularResidual(const ContactPlane& plane,
                                                      const Vector3& observed,
                                                      const Vector3& predicted,
                                                      AngularErrorMode mode);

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
