#include "grasp/core/solvers/sphere_sampling.h"

#include <cmath>
#include <numbers>

namespace grasp::core {

std::vector<Vector3> FibonacciDirections(int n) {
  std::vector<Vector3> directions;
  directions.reserve(n);
  const double golden_angle = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n;
    const double radius = std::sqrt(1.0 - z * z);
    const double phi = golden_angle * i;
    directions.emplace_back(radius * std::cos(phi), radius * std::sin(phi), z);
  }
  return directions;
}

Eigen::Matrix<double, 3, 2> TangentBasis(const Vector3& d) {
  const Vector3 helper = std::abs(d.x()) < 0.9 ? Vector3::UnitX() : Vector3::UnitY();
  const Vector3 t1 = d.cross(helper).normalized();
  const Vector3 t2 = d.cross(t1);
  Eigen::Matrix<double, 3, 2> U;
  U << t1, t2;
  return U;
}

}  // namespace grasp::core
