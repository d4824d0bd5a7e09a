#pragma once
/// @file
/// Finger-object contacts of the tripod grasp (paper section 2.1).

#include <array>
#include <string>

#include "grasp/core/grasp_error.h"
#include "grasp/core/types.h"
#include "grasp/core/warning.h"

namespace grasp::core {

/// How a contact transmits load (paper 2.1): a hard finger a force only; a soft finger a force and
/// a torque about the surface normal (soft_finger.h), limited by torsional friction.
enum class ContactModel { kHardFinger, kSoftFinger };

/// Number of wrench components a contact of this model transmits (3 for a hard finger).
int WrenchDimension(ContactModel model);

/// Largest accepted Coulomb friction coefficient (skin on the stickiest surfaces stays below 10;
/// near 1e308 the friction margin mu f_n - |f_t| of the constraint report overflows).
inline constexpr double kMaxFrictionCoefficient = 1e3;

/// Largest accepted torsional friction coefficient, m (a fingertip pad is about 1 cm across).
inline constexpr double kMaxTorsionalFrictionM = 0.1;

/// One contact between a fingertip and the object.
struct Contact {
  /// p_OC: contact point C in the object frame O, m.
  Vector3 p_OC{Vector3::Zero()};
  /// n_O: unit normal of the object's surface at C, pointing into the object, expressed in O.
  Vector3 n_O{Vector3::UnitZ()};
  /// Coulomb friction coefficient mu (dimensionless, > 0).
  double friction_coefficient{1.0};
  /// Contact model; hard finger by default.
  ContactModel model{ContactModel::kHardFinger};
  /// Soft finger only: the torsional friction coefficient gamma, m: the normal torque M may reach
  /// |M| <= gamma f_n before the pad spins (>= 0; for a circular patch of radius a under uniform
  /// pressure, gamma = 2/3 mu a).
  double torsional_friction_m{0.0};
};

/// The three contacts, thumb, index, middle.
using TripodContacts = std::array<Contact, kNumFingers>;

/// Largest accepted deviation of |n_O| from 1.
inline constexpr double kUnitNormalTolerance = 1e-6;

/// Largest deviation of |n_O| from 1 that NormaliseNearUnitNormals corrects (normals typed with
/// three or four digits); beyond it a normal is refused, as a likely mistake.
inline constexpr double kNormalisableNormalTolerance = 1e-3;

/// The normalisation rule for one normal: when it is finite and |n_O| is off 1 by more than
/// kUnitNormalTolerance but at most kNormalisableNormalTolerance, makes it exactly unit and
/// returns true; otherwise leaves it (for CheckContact to accept or refuse) and returns false.
bool NormaliseNearUnitNormal(Vector3* n_O);

/// NormaliseNearUnitNormal for each contact, appending a kNormalNormalised warning named
/// "contacts[i].normal" (with the length it had) to `out` for each normal it changed.
void NormaliseNearUnitNormals(TripodContacts* contacts, Warnings* out);

/// Checks one contact: finite position, finite unit normal, a friction coefficient in
/// (0, kMaxFrictionCoefficient], a torsional friction coefficient in [0, kMaxTorsionalFrictionM].
/// Appends every violation to `out`, named `field_prefix` + ".position_m" / ".normal" /
/// ".friction_coefficient" / ".torsional_friction_m".
void CheckContact(const Contact& contact, const std::string& field_prefix, RuleViolations* out);

/// CheckContact for each of the three, with prefixes "contacts[i]".
void CheckContacts(const TripodContacts& contacts, RuleViolations* out);

/// CheckContact, then @throws GraspError with every violation.
void ValidateContact(const Contact& contact, const std::string& field_prefix);

/// CheckContacts, then @throws GraspError with every violation.
void ValidateContacts(const TripodContacts& contacts);

}  // namespace grasp::core
