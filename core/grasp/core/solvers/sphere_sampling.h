#pragma once
/// @file
/// Internal to the core: the deterministic direction samples and local charts that the
/// grip-force searches (min_torque, stable_grasp) run on.

#include <vector>

#include "grasp/core/types.h"

namespace grasp::core {

/// n directions of a Fibonacci lattice on the unit sphere (nearly uniform, deterministic).
std::vector<Vector3> FibonacciDirections(int n);

/// Two unit vectors orthogonal to the unit vector d and to each other (columns), a chart of the
/// sphere at d.
Eigen::Matrix<double, 3, 2> TangentBasis(const Vector3& d);

}  // namespace grasp::core
