#include "grasp/core/statics/contact.h"

#include <cmath>
#include <string>
#include <utility>

#include "grasp/core/grasp_error.h"

namespace grasp::core {

int WrenchDimension(ContactModel model) {
  switch (model) {
    case ContactModel::kHardFinger:
      return 3;
    case ContactModel::kSoftFinger:
      return 4;
  }
  throw GraspError("model", "unknown contact model");
}

void CheckContact(const Contact& contact, const std::string& field_prefix, RuleViolations* out) {
  if (!contact.p_OC.allFinite()) {
    out->push_back({field_prefix + ".position_m",
                    Describe("must be finite, got (", contact.p_OC.transpose(), ")")});
  }
  if (!contact.n_O.allFinite()) {
    out->push_back({field_prefix + ".normal",
                    Describe("must be finite, got (", contact.n_O.transpose(), ")")});
  } else if (const double norm = contact.n_O.norm(); std::abs(norm - 1.0) > kUnitNormalTolerance) {
    out->push_back(
        {field_prefix + ".normal", Describe("must be a unit vector, got |n| = ", norm,
                                            " (normals within ", kNormalisableNormalTolerance,
                                            " of unit length are normalised, with a warning)")});
  }
  const double mu = contact.friction_coefficient;
  if (!std::isfinite(mu) || mu <= 0.0 || mu > kMaxFrictionCoefficient) {
    out->push_back(
        {field_prefix + ".friction_coefficient",
         Describe("must be finite, > 0 and at most ", kMaxFrictionCoefficient, ", got ", mu)});
  }
  const double gamma = contact.torsional_friction_m;
  if (!std::isfinite(gamma) || gamma < 0.0 || gamma > kMaxTorsionalFrictionM) {
    out->push_back({field_prefix + ".torsional_friction_m",
                    Describe("must lie in [0, ", kMaxTorsionalFrictionM, "] m, got ", gamma)});
  }
}

bool NormaliseNearUnitNormal(Vector3* n_O) {
  if (!n_O->allFinite()) return false;
  const double off = std::abs(n_O->norm() - 1.0);
  if (off <= kUnitNormalTolerance || off > kNormalisableNormalTolerance) return false;
  n_O->normalize();
  return true;
}

void NormaliseNearUnitNormals(TripodContacts* contacts, Warnings* out) {
  for (size_t i = 0; i < contacts->size(); ++i) {
    Vector3& n = (*contacts)[i].n_O;
    const double norm = n.norm();
    if (NormaliseNearUnitNormal(&n)) {
      out->push_back({WarningReason::kNormalNormalised,
                      "contacts[" + std::to_string(i) + "].normal",
                      Describe("normalised: |n| was ", norm)});
    }
  }
}

void CheckContacts(const TripodContacts& contacts, RuleViolations* out) {
  for (int i = 0; i < kNumFingers; ++i) {
    CheckContact(contacts[i], "contacts[" + std::to_string(i) + "]", out);  // no stream: every call
  }
}

void ValidateContact(const Contact& contact, const std::string& field_prefix) {
  RuleViolations violations;
  CheckContact(contact, field_prefix, &violations);
  ThrowIfAny(std::move(violations));
}

void ValidateContacts(const TripodContacts& contacts) {
  RuleViolations violations;
  CheckContacts(contacts, &violations);
  ThrowIfAny(std::move(violations));
}

}  // namespace grasp::core
