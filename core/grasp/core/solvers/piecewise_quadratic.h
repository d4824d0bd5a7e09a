#pragma once
/// @file
/// The minimum of a sign-dependent weighted least-squares cost f(z) = sum_j (k_j(tau_j) tau_j)^2,
/// tau = a + B z, with k_j(tau) = k_positive_j for tau >= 0 and k_negative_j otherwise: convex,
/// continuously differentiable and piecewise quadratic (min_torque.h). Shared by the hard- and
/// soft-finger solvers, whose z has 3 and 3 to 6 entries.

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "grasp/core/types.h"

namespace grasp::core {

/// Newton's method with backtracking from z: on a piece (a fixed sign pattern) f is quadratic with
/// Hessian 2 B^T W B, so a full Newton step that keeps the pattern lands on that piece's
/// minimiser, where the continuous gradient vanishes: the global minimum. B must have full column
/// rank.
template <typename MatrixB, typename VectorZ>
VectorZ MinimizePiecewiseQuadratic(const MatrixB& B, const JointTorques& a,
                                   const JointWeights& k_positive, const JointWeights& k_negative,
                                   VectorZ z) {
  const auto weights_squared = [&](const JointTorques& tau) {
    JointWeights w2;
    for (int j = 0; j < kNumJoints; ++j) {
      const double k = tau[j] >= 0.0 ? k_positive[j] : k_negative[j];
      w2[j] = k * k;
    }
    return w2;
  };
  const auto f = [&](const VectorZ& v) {
    const JointTorques tau = a + B * v;
    return tau.dot(weights_squared(tau).asDiagonal() * tau);
  };
  for (int iteration = 0; iteration < 200; ++iteration) {
    const JointTorques tau = a + B * z;
    const JointWeights w2 = weights_squared(tau);
    const auto H = (B.transpose() * w2.asDiagonal() * B).eval();
    const VectorZ g = B.transpose() * (w2.asDiagonal() * tau);
    const VectorZ step = -H.ldlt().solve(g);
    const VectorZ z_full = z + step;
    if (weights_squared(a + B * z_full) == w2) return z_full;  // the piece's own minimiser
    const double f0 = f(z);
    double s = 1.0;
    VectorZ z_next = z_full;
    while (s > 1e-20 && !(f(z_next) <= f0 + 1e-4 * s * 2.0 * g.dot(step))) {
      s *= 0.5;
      z_next = z + s * step;
    }
    if (s <= 1e-20 || (z_next - z).norm() <= 1e-15 * (1.0 + z.norm())) return z;
    z = z_next;
  }
  return z;
}

}  // namespace grasp::core
