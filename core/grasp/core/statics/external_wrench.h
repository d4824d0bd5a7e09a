#pragma once
/// @file
/// External wrenches acting on the grasped object.

#include "grasp/core/grasp_error.h"
#include "grasp/core/types.h"

namespace grasp::core {

/// Standard gravity, m/s^2.
inline constexpr double kStandardGravity = 9.80665;

/// The wrench of gravity on an object of weight `weight_n` (N, >= 0) whose centre of mass is at
/// p_OCm (m, in O), with gravity along O's -z: force (0, 0, -weight), torque p_OCm x force.
/// @throws GraspError when the weight is negative or not finite, or p_OCm is not finite.
Wrench GravityWrench(double weight_n, const Vector3& p_OCm = Vector3::Zero());

/// The load's rules (input_rules.h): its force finite and at most kMaxForceN, named
/// "external_wrench.force_n"; its torque finite and at most kMaxTorqueNm,
/// "external_wrench.torque_nm".
void CheckWrench(const Wrench& w_ext, RuleViolations* out);

/// CheckWrench, then @throws GraspError.
void ValidateWrench(const Wrench& w_ext);

}  // namespace grasp::core
