#include "grasp/core/models/min_torque_sensitivity.h"

#include <Eigen/Eigenvalues>

#include "grasp/core/grasp_error.h"

namespace grasp::core {
namespace {

using Matrix12x3 = Eigen::Matrix<double, kNumJoints, 3>;

// Where a symmetric positive definite matrix is too close to singular to invert.
constexpr double kMaxCondition = 1e12;
// A finger's internal force this small, relative to the grip force, is at the kink.
constexpr double kKinkRelative = 1e-9;

}  // namespace

std::optional<InternalForceWeightJacobian> MinTorqueWeightSensitivity(
    const MinTorqueProblem& problem, const InternalForceCoordinates& y,
    std::optional<double> grip_force_n) {
  if (problem.sign_dependent) {
    throw GraspError("weights_negative",
                     "the weight sensitivity is defined for one K for both torque signs");
  }
  const Matrix12x3 M = problem.J.transpose() * problem.E;
  const JointTorques tau = M * y + problem.J.transpose() * problem.t_v;
  const JointWeights d = problem.k.array().square();
  // Right-hand sides: minus the derivative of the cost's gradient at fixed y, per log-weight.
  InternalForceWeightJacobian rhs;
  for (int j = 0; j < kNumJoints; ++j) rhs.col(j) = -4.0 * d[j] * tau[j] * M.row(j).transpose();
  Matrix3 H = 2.0 * M.transpose() * d.asDiagonal() * M;

  if (!grip_force_n) {
    const Eigen::SelfAdjointEigenSolver<Matrix3> eig(H);
    const Vector3 lambda = eig.eigenvalues();
    if (!(lambda[0] > lambda[2] / kMaxCondition)) return std::nullopt;
    return InternalForceWeightJacobian(eig.eigenvectors() * lambda.cwiseInverse().asDiagonal() *
                                       eig.eigenvectors().transpose() * rhs);
  }

  Vector3 grad_g = Vector3::Zero();
  Matrix3 hess_g = Matrix3::Zero();
  for (int i = 0; i < kNumFingers; ++i) {
    const Matrix3 Q = problem.E.middleRows<3>(3 * i);
    const Vector3 f = Q * y;
    const double norm = f.norm();
    if (!(norm > kKinkRelative * *grip_force_n)) return std::nullopt;
    const Vector3 u = f / norm;
    grad_g += Q.transpose() * u;
    hess_g += (Q.transpose() * Q - Q.transpose() * u * u.transpose() * Q) / norm;
  }
  const Vector3 grad_c = 2.0 * M.transpose() * (d.asDiagonal() * tau);
  const double mu = -grad_c.dot(grad_g) / grad_g.squaredNorm();
  H += mu * hess_g;
  // T: an orthonormal basis of the tangent plane, the two columns orthogonal to grad g.
  const Eigen::HouseholderQR<Vector3> qr(grad_g);
  const Eigen::Matrix<double, 3, 2> T = Matrix3(qr.householderQ()).rightCols<2>();
  const Eigen::Matrix2d reduced = T.transpose() * H * T;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(reduced);
  const Vector2 lambda = eig.eigenvalues();
  if (!(lambda[0] > 0.0) || !(lambda[0] > lambda[1] / kMaxCondition)) return std::nullopt;
  const Eigen::Matrix2d reduced_inverse =
      eig.eigenvectors() * lambda.cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
  return InternalForceWeightJacobian(T * reduced_inverse * T.transpose() * rhs);
}

}  // namespace grasp::core
