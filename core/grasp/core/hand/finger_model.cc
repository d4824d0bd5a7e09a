#include "grasp/core/hand/finger_model.h"

#include <cmath>
#include <utility>

#include "grasp/core/grasp_error.h"
#include "grasp/core/input_rules.h"

namespace grasp::core {
namespace {

// Field names are built only on failure: validation runs on every call, and formatting a name
// through a stream for each of 15 rows cost a fifth of a whole prediction (callgrind).
void CheckRow(const DhRow& row, const std::string& prefix, const char* name, int index,
              RuleViolations* out) {
  if (!std::isfinite(row.a_m) || !std::isfinite(row.alpha_rad) || !std::isfinite(row.d_m) ||
      !std::isfinite(row.theta_rad) || std::abs(row.a_m) > kMaxPositionM ||
      std::abs(row.d_m) > kMaxPositionM) {
    const std::string field = prefix + name + (index >= 0 ? "[" + std::to_string(index) + "]" : "");
    out->push_back({field, Describe("DH parameters must be finite, lengths at most ", kMaxPositionM,
                                    " m, got a = ", row.a_m, " m, alpha = ", row.alpha_rad,
                                    " rad, d = ", row.d_m, " m, theta = ", row.theta_rad, " rad")});
  }
}

}  // namespace

void CheckFingerModel(const FingerModel& finger, const std::string& field_prefix,
                      RuleViolations* out) {
  CheckRigidTransform(finger.X_PB, field_prefix + ".base_pose", out);
  CheckRow(finger.fixed_row, field_prefix, ".fixed_row", -1, out);
  for (int j = 0; j < kJointsPerFinger; ++j) {
    CheckRow(finger.joint_rows[j], field_prefix, ".joint_rows", j, out);
    const JointLimit& limit = finger.limits[j];
    if (!std::isfinite(limit.lower_rad) || !std::isfinite(limit.upper_rad) ||
        limit.lower_rad > limit.upper_rad) {
      out->push_back({Describe(field_prefix, ".limits[", j, "]"),
                      Describe("must be finite with lower <= upper, got [", limit.lower_rad, ", ",
                               limit.upper_rad, "] rad")});
    }
  }
}

void ValidateFingerModel(const FingerModel& finger, const std::string& field_prefix) {
  RuleViolations violations;
  CheckFingerModel(finger, field_prefix, &violations);
  ThrowIfAny(std::move(violations));
}

FingerKinematics ComputeFingerKinematics(const FingerModel& finger, const RigidTransform& X_OP,
                                         const Vector4& q) {
  FingerKinematics kin;
  RigidTransform X = X_OP * finger.X_PB * DhTransform(finger.fixed_row);
  for (int j = 0; j < kJointsPerFinger; ++j) {
    kin.p_OJ[j] = X.translation();
    kin.axis_O[j] = X.linear().col(2);
    X = X * DhTransform(finger.joint_rows[j], q[j]);
  }
  kin.X_OT = X;
  return kin;
}

Eigen::Matrix<double, 3, kJointsPerFinger> ComputeFingerJacobian(const FingerKinematics& kinematics,
                                                                 const Vector3& p_OC) {
  Eigen::Matrix<double, 3, kJointsPerFinger> J;
  for (int j = 0; j < kJointsPerFinger; ++j) {
    J.col(j) = kinematics.axis_O[j].cross(p_OC - kinematics.p_OJ[j]);
  }
  return J;
}

}  // namespace grasp::core
