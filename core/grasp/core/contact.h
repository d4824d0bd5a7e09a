#pragma once
/// @file
/// Finger-object contacts of the tripod grasp (paper section 2.1).

#include <array>
#include <string>

#include "grasp/core/types.h"

namespace grasp {

/// How a contact transmits load. Only the hard-finger model (a force, no torque) is implemented; a
/// soft-finger contact (force plus a torque about the normal) is a new enumerator here and a
/// different WrenchDimension, with no change to how callers build a Contact.
enum class ContactModel { kHardFinger };

/// Number of wrench components a contact of this model transmits (3 for a hard finger).
int WrenchDimension(ContactModel model);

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
};

/// The three contacts, thumb, index, middle.
using TripodContacts = std::array<Contact, kNumFingers>;

/// Largest accepted deviation of |n_O| from 1.
inline constexpr double kUnitNormalTolerance = 1e-6;

/// Checks one contact: finite position, finite unit normal, finite positive friction coefficient.
/// @throws GraspError naming `field_prefix` + ".position_m" / ".normal" / ".friction_coefficient".
void ValidateContact(const Contact& contact, const std::string& field_prefix);

/// ValidateContact for each of the three, with prefixes "contacts[i]".
void ValidateContacts(const TripodContacts& contacts);

}  // namespace grasp
