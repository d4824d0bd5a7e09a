#pragma once
/// @file
/// Input rules that more than one part of the core (and the service's request validation) applies:
/// each is written here once. A Check* function appends every violation to `out`; a Validate*
/// function throws them (GraspError).

#include <string>

#include "grasp/core/grasp_error.h"
#include "grasp/core/hand/finger_model.h"
#include "grasp/core/models/stable_grasp.h"

namespace grasp::core {

/// Largest accepted force, grip force or object weight, N (absurd beyond: a unit mix-up).
inline constexpr double kMaxForceN = 1e5;
/// Largest accepted distance of a point from O's origin, m (absurd beyond: a unit mix-up). Also
/// the largest DH link length or offset and the largest focus-grid coordinate.
inline constexpr double kMaxPositionM = 10.0;
/// Largest accepted torque, N m: the largest force at the largest distance (an object's weight at
/// its largest makes no more). At these bounds, with kMaxJointWeight and kMaxFrictionCoefficient,
/// every model's answer is finite (test: FinitePredictions.EveryModelIsFiniteAtTheLargest...);
/// a torque of 1e308 N m made 31 of a prediction's numbers NaN or Inf.
inline constexpr double kMaxTorqueNm = kMaxForceN * kMaxPositionM;
/// Largest accepted weight of the torque-stability trade-off, N m per rad.
inline constexpr double kMaxStabilityWeightNmPerRad = 1e6;

/// A pose (a palm pose, a finger's base pose): finite, its rotation orthonormal and proper.
/// @param X the pose (4x4 homogeneous, m).
/// @param field its path, for the violation.
void CheckRigidTransform(const RigidTransform& X, const std::string& field, RuleViolations* out);

/// A force: finite, magnitude at most kMaxForceN.
/// @param f_n the force, N.
/// @param field its path, for the violation.
void CheckForce(const Vector3& f_n, const std::string& field, RuleViolations* out);

/// A torque: finite, magnitude at most kMaxTorqueNm.
/// @param tau_nm the torque, N m.
/// @param field its path, for the violation.
void CheckTorque(const Vector3& tau_nm, const std::string& field, RuleViolations* out);

/// The grip-force rule: finite, > 0 and at most kMaxForceN.
/// @param grip_force_n the grip force, N.
/// @param field its path, for the violation.
void CheckGripForce(double grip_force_n, const std::string& field, RuleViolations* out);

/// @throws GraspError naming `field` when CheckGripForce finds a violation.
void ValidateGripForce(double grip_force_n, const std::string& field = "grip_force");

/// The thumb IP angle that inverse kinematics holds fixed must be finite and within the thumb's IP
/// limit (its joint 4).
/// @param thumb the thumb's model (its limits[3]).
/// @param thumb_ip_rad the angle, rad.
void CheckThumbIpAngle(const FingerModel& thumb, double thumb_ip_rad, const std::string& field,
                       RuleViolations* out);

/// The options of the stability-aware models: margin_rad in [0, pi/2), weight_nm_per_rad finite,
/// >= 0 and at most kMaxStabilityWeightNmPerRad, search settings positive (at least 8 coarse
/// directions). Fields are named below `prefix` ("stability").
void CheckStabilityOptions(const StabilityOptions& options, const std::string& prefix,
                           RuleViolations* out);

}  // namespace grasp::core
