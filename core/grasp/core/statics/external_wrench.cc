#include "grasp/core/statics/external_wrench.h"

#include <cmath>

#include "grasp/core/grasp_error.h"
#include "grasp/core/input_rules.h"

namespace grasp::core {

Wrench GravityWrench(double weight_n, const Vector3& p_OCm) {
  if (!std::isfinite(weight_n) || weight_n < 0.0) {
    throw GraspError("weight", Describe("must be finite and >= 0 N, got ", weight_n));
  }
  if (!p_OCm.allFinite()) {
    throw GraspError("center_of_mass", Describe("must be finite, got (", p_OCm.transpose(), ")"));
  }
  Wrench w;
  const Vector3 force(0.0, 0.0, -weight_n);
  w << force, p_OCm.cross(force);
  return w;
}

void CheckWrench(const Wrench& w_ext, RuleViolations* out) {
  CheckForce(w_ext.head<3>(), "external_wrench.force_n", out);
  CheckTorque(w_ext.tail<3>(), "external_wrench.torque_nm", out);
}

void ValidateWrench(const Wrench& w_ext) {
  RuleViolations violations;
  CheckWrench(w_ext, &violations);
  ThrowIfAny(std::move(violations));
}

}  // namespace grasp::core
