#include "grasp/core/external_wrench.h"

#include <cmath>

#include "grasp/core/grasp_error.h"

namespace grasp {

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
  if (!w_ext.allFinite()) {
    out->push_back({"external_wrench", Describe("must be finite, got (", w_ext.transpose(), ")")});
  }
}

void ValidateWrench(const Wrench& w_ext) {
  RuleViolations violations;
  CheckWrench(w_ext, &violations);
  ThrowIfAny(std::move(violations));
}

}  // namespace grasp
