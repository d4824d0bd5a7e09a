#include "grasp/core/analysis/force_focus.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "grasp/core/statics/contact_plane.h"

namespace grasp::core {

ForceFocus ComputeForceFocus(const TripodContacts& contacts, const ContactForces& t) {
  const ContactPlane plane = ComputeContactPlane(contacts);
  std::array<Vector2, kNumFingers> force;
  double largest = 0.0;
  for (int i = 0; i < kNumFingers; ++i) {
    force[i] = plane.InPlane(t.segment<3>(3 * i));
    largest = std::max(largest, force[i].norm());
  }
  ForceFocus focus;
  if (!(largest > 0.0)) return focus;
  Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
  Vector2 rhs = Vector2::Zero();
  std::array<Eigen::Matrix2d, kNumFingers> projector;
  std::array<Vector2, kNumFingers> point;
  std::array<bool, kNumFingers> used{};
  for (int i = 0; i < kNumFingers; ++i) {
    if (force[i].norm() <= 1e-9 * largest) continue;
    const Vector2 u = force[i].normalized();
    projector[i] = Eigen::Matrix2d::Identity() - u * u.transpose();
    point[i] = plane.InPlane(contacts[i].p_OC - plane.origin);
    normal += projector[i];
    rhs += projector[i] * point[i];
    used[i] = true;
    ++focus.lines_used;
  }
  if (focus.lines_used < 2) return focus;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(normal, Eigen::EigenvaluesOnly);
  if (eig.eigenvalues()[0] < 1e-9) return focus;
  const Vector2 q = normal.ldlt().solve(rhs);
  double sum_sq = 0.0;
  for (int i = 0; i < kNumFingers; ++i) {
    if (used[i]) sum_sq += (projector[i] * (q - point[i])).squaredNorm();
  }
  focus.defined = true;
  focus.p_OF = plane.PointAt(q);
  focus.residual_m = std::sqrt(sum_sq / focus.lines_used);
  return focus;
}

}  // namespace grasp::core
