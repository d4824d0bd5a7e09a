#pragma once
/// @file
/// The grip force (paper 2.3): the perimeter of the force triangle, the sum of the magnitudes of
/// the three internal forces.

#include "grasp/core/types.h"

namespace grasp::core {

/// The internal force of each finger, E y split into its three 3-vectors (N, in O).
ContactForces InternalForces(const InternalForceBasis& E, const InternalForceCoordinates& y);

/// sum_i |(E y)_i|, N. A norm of y (E has full column rank), so {y : GripForce = c} is a closed
/// convex surface around the origin.
double GripForce(const InternalForceBasis& E, const InternalForceCoordinates& y);

}  // namespace grasp::core
