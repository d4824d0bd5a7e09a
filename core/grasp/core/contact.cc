#include "grasp/core/contact.h"

#include <cmath>

#include "grasp/core/grasp_error.h"

namespace grasp {

int WrenchDimension(ContactModel model) {
  switch (model) {
    case ContactModel::kHardFinger:
      return 3;
    case ContactModel::kSoftFinger:
      return 4;
  }
  throw GraspError("model", "unknown contact model");
}

void ValidateContact(const Contact& contact, const std::string& field_prefix) {
  if (!contact.p_OC.allFinite()) {
    throw GraspError(field_prefix + ".position_m",
                     Describe("must be finite, got (", contact.p_OC.transpose(), ")"));
  }
  if (!contact.n_O.allFinite()) {
    throw GraspError(field_prefix + ".normal",
                     Describe("must be finite, got (", contact.n_O.transpose(), ")"));
  }
  const double norm = contact.n_O.norm();
  if (std::abs(norm - 1.0) > kUnitNormalTolerance) {
    throw GraspError(field_prefix + ".normal",
                     Describe("must be a unit vector (|n| within ", kUnitNormalTolerance,
                              " of 1), got |n| = ", norm));
  }
  const double mu = contact.friction_coefficient;
  if (!std::isfinite(mu) || mu <= 0.0) {
    throw GraspError(field_prefix + ".friction_coefficient",
                     Describe("must be finite and > 0, got ", mu));
  }
  const double gamma = contact.torsional_friction_m;
  if (!std::isfinite(gamma) || gamma < 0.0 || gamma > kMaxTorsionalFrictionM) {
    throw GraspError(field_prefix + ".torsional_friction_m",
                     Describe("must lie in [0, ", kMaxTorsionalFrictionM, "] m, got ", gamma));
  }
}

void ValidateContacts(const TripodContacts& contacts) {
  for (int i = 0; i < kNumFingers; ++i) {
    ValidateContact(contacts[i], "contacts[" + std::to_string(i) + "]");  // no stream: every call
  }
}

}  // namespace grasp
