#include "grasp/core/finger_model.h"

#include <cmath>

#include "grasp/core/grasp_error.h"

namespace grasp {
namespace {

// Field names are built only on failure: validation runs on every call, and formatting a name
// through a stream for each of 15 rows cost a fifth of a whole prediction (callgrind).
void ValidateRow(const DhRow& row, const std::string& prefix, const char* name, int index = -1) {
  if (!std::isfinite(row.a_m) || !std::isfinite(row.alpha_rad) || !std::isfinite(row.d_m) ||
      !std::isfinite(row.theta_rad)) {
    const std::string field = prefix + name + (index >= 0 ? "[" + std::to_string(index) + "]" : "");
    throw GraspError(field, Describe("DH parameters must be finite, got a = ", row.a_m,
                                     " m, alpha = ", row.alpha_rad, " rad, d = ", row.d_m,
                                     " m, theta = ", row.theta_rad, " rad"));
  }
}

}  // namespace

void ValidateFingerModel(const FingerModel& finger, const std::string& field_prefix) {
  if (!finger.X_PB.matrix().allFinite()) {
    throw GraspError(field_prefix + ".base_pose", "must be finite");
  }
  const Matrix3 R = finger.X_PB.linear();
  if (!(R.transpose() * R).isApprox(Matrix3::Identity(), 1e-9) || R.determinant() < 0.0) {
    throw GraspError(field_prefix + ".base_pose", "rotation must be orthonormal and proper");
  }
  ValidateRow(finger.fixed_row, field_prefix, ".fixed_row");
  for (int j = 0; j < kJointsPerFinger; ++j) {
    ValidateRow(finger.joint_rows[j], field_prefix, ".joint_rows", j);
    const JointLimit& limit = finger.limits[j];
    if (!std::isfinite(limit.lower_rad) || !std::isfinite(limit.upper_rad) ||
        limit.lower_rad > limit.upper_rad) {
      throw GraspError(Describe(field_prefix, ".limits[", j, "]"),
                       Describe("must be finite with lower <= upper, got [", limit.lower_rad, ", ",
                                limit.upper_rad, "] rad"));
    }
  }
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

}  // namespace grasp
