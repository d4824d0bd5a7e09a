#include "grasp/core/input_rules.h"

#include <cmath>
#include <numbers>

namespace grasp::core {

void CheckRigidTransform(const RigidTransform& X, const std::string& field, RuleViolations* out) {
  if (!X.matrix().allFinite()) {
    out->push_back({field, "must be finite"});
    return;
  }
  const Matrix3 R = X.linear();
  if (!(R.transpose() * R).isApprox(Matrix3::Identity(), 1e-9) || R.determinant() < 0.0) {
    out->push_back({field, Describe("rotation must be orthonormal and proper, got det R = ",
                                    R.determinant())});
  }
}

void CheckForce(const Vector3& f_n, const std::string& field, RuleViolations* out) {
  if (!f_n.allFinite()) {
    out->push_back(
        {field, Describe("must be finite, got (", f_n.x(), ", ", f_n.y(), ", ", f_n.z(), ")")});
  } else if (f_n.norm() > kMaxForceN) {
    out->push_back({field, Describe("magnitude must be at most ", kMaxForceN, " N, got (", f_n.x(),
                                    ", ", f_n.y(), ", ", f_n.z(), ")")});
  }
}

void CheckTorque(const Vector3& tau_nm, const std::string& field, RuleViolations* out) {
  if (!tau_nm.allFinite()) {
    out->push_back({field, Describe("must be finite, got (", tau_nm.x(), ", ", tau_nm.y(), ", ",
                                    tau_nm.z(), ")")});
  } else if (tau_nm.norm() > kMaxTorqueNm) {
    out->push_back({field, Describe("magnitude must be at most ", kMaxTorqueNm, " N m, got (",
                                    tau_nm.x(), ", ", tau_nm.y(), ", ", tau_nm.z(), ")")});
  }
}

void CheckGripForce(double grip_force_n, const std::string& field, RuleViolations* out) {
  if (!std::isfinite(grip_force_n) || grip_force_n <= 0.0) {
    out->push_back({field, Describe("must be finite and > 0 N, got ", grip_force_n)});
  } else if (grip_force_n > kMaxForceN) {
    out->push_back({field, Describe("must be at most ", kMaxForceN, " N, got ", grip_force_n)});
  }
}

void ValidateGripForce(double grip_force_n, const std::string& field) {
  RuleViolations violations;
  CheckGripForce(grip_force_n, field, &violations);
  ThrowIfAny(std::move(violations));
}

void CheckThumbIpAngle(const FingerModel& thumb, double thumb_ip_rad, const std::string& field,
                       RuleViolations* out) {
  const JointLimit& limit = thumb.limits[3];
  if (!std::isfinite(thumb_ip_rad) || !limit.Contains(thumb_ip_rad)) {
    out->push_back({field, Describe("must lie in the thumb IP limit [", limit.lower_rad, ", ",
                                    limit.upper_rad, "] rad, got ", thumb_ip_rad)});
  }
}

void CheckStabilityOptions(const StabilityOptions& options, const std::string& prefix,
                           RuleViolations* out) {
  const double m = options.margin_rad, w = options.weight_nm_per_rad;
  if (!std::isfinite(m) || m < 0.0 || m >= std::numbers::pi / 2) {
    out->push_back({prefix + ".margin_rad", Describe("must lie in [0, pi/2) rad, got ", m)});
  }
  if (!std::isfinite(w) || w < 0.0 || w > kMaxStabilityWeightNmPerRad) {
    out->push_back({prefix + ".weight_nm_per_rad",
                    Describe("must be finite, >= 0 and at most ", kMaxStabilityWeightNmPerRad,
                             " N m/rad, got ", w)});
  }
  if (options.coarse_directions < 8 || options.refine_starts < 1 ||
      options.max_evaluations_per_start < 1) {
    out->push_back({prefix, "search settings must be positive (at least 8 coarse directions)"});
  }
}

}  // namespace grasp::core
