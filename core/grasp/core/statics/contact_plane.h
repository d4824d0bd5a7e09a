#pragma once
/// @file
/// The plane through the three contact points, where the internal forces live (paper 2.3). In the
/// paper's experiment it is held horizontal, so its in-plane components are the "horizontal" ones.

#include "grasp/core/statics/contact.h"
#include "grasp/core/types.h"

namespace grasp::core {

/// Frame Q of the contact plane: origin at the contacts' centroid, z along the plane normal
/// (oriented to have a non-negative z component in O), x along O's x projected onto the plane (O's
/// y when x is nearly normal to the plane), y = z cross x.
struct ContactPlane {
  /// p_OQo: centroid of the three contact points, m, in O.
  Vector3 origin{Vector3::Zero()};
  /// Unit x, y and normal (z) axes of Q, expressed in O.
  Vector3 x_axis{Vector3::UnitX()};
  Vector3 y_axis{Vector3::UnitY()};
  Vector3 normal{Vector3::UnitZ()};

  /// Components of a vector v_O along the plane's x and y axes.
  Vector2 InPlane(const Vector3& v_O) const { return {x_axis.dot(v_O), y_axis.dot(v_O)}; }
  /// The point with in-plane coordinates (u, v), m, expressed in O.
  Vector3 PointAt(const Vector2& uv) const { return origin + uv.x() * x_axis + uv.y() * y_axis; }
  /// v_O with its normal component removed.
  Vector3 Project(const Vector3& v_O) const { return v_O - normal.dot(v_O) * normal; }
};

/// @throws GraspError when the layout is degenerate (see CheckContactLayout).
ContactPlane ComputeContactPlane(const TripodContacts& contacts);

}  // namespace grasp::core
