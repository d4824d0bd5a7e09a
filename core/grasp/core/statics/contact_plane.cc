#include "grasp/core/statics/contact_plane.h"

#include <cmath>

#include "grasp/core/statics/grasp_matrix.h"

namespace grasp::core {

ContactPlane ComputeContactPlane(const TripodContacts& contacts) {
  CheckContactLayout(contacts);
  ContactPlane plane;
  plane.origin = (contacts[0].p_OC + contacts[1].p_OC + contacts[2].p_OC) / 3.0;
  Vector3 normal =
      (contacts[1].p_OC - contacts[0].p_OC).cross(contacts[2].p_OC - contacts[0].p_OC).normalized();
  if (normal.z() < 0.0 || (normal.z() == 0.0 && normal.y() < 0.0)) normal = -normal;
  plane.normal = normal;
  Vector3 x = Vector3::UnitX() - normal.x() * normal;
  if (x.norm() < 1e-6) x = Vector3::UnitY() - normal.y() * normal;
  plane.x_axis = x.normalized();
  plane.y_axis = plane.normal.cross(plane.x_axis);
  return plane;
}

}  // namespace grasp::core
