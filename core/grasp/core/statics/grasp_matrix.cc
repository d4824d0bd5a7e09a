#include "grasp/core/statics/grasp_matrix.h"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>

#include "grasp/core/grasp_error.h"

namespace grasp::core {
namespace {

Matrix3 CrossProductMatrix(const Vector3& r) {
  Matrix3 s;
  s << 0.0, -r.z(), r.y(), r.z(), 0.0, -r.x(), -r.y(), r.x(), 0.0;
  return s;
}

}  // namespace

void CheckContactLayout(const TripodContacts& contacts) {
  double longest = 0.0;
  for (int i = 0; i < kNumFingers; ++i) {
    for (int j = i + 1; j < kNumFingers; ++j) {
      const double distance = (contacts[j].p_OC - contacts[i].p_OC).norm();
      if (distance < kMinContactSeparation) {
        throw GraspError("contacts",
                         Describe("contacts[", i, "] and contacts[", j, "] coincide (", distance,
                                  " m apart, minimum ", kMinContactSeparation, " m)"));
      }
      longest = std::max(longest, distance);
    }
  }
  const Vector3 e1 = contacts[1].p_OC - contacts[0].p_OC;
  const Vector3 e2 = contacts[2].p_OC - contacts[0].p_OC;
  const double shape = e1.cross(e2).norm() / (longest * longest);
  if (shape < kMinContactTriangleShape) {
    throw GraspError(
        "contacts",
        Describe("the three contact points are collinear (2*area/longest^2 = ", shape, ", minimum ",
                 kMinContactTriangleShape, "): the grasp matrix is rank-deficient"));
  }
}

GraspMatrix ComputeGraspMatrix(const TripodContacts& contacts) {
  CheckContactLayout(contacts);
  GraspMatrix G;
  for (int i = 0; i < kNumFingers; ++i) {
    G.block<3, 3>(0, 3 * i) = Matrix3::Identity();
    G.block<3, 3>(3, 3 * i) = CrossProductMatrix(contacts[i].p_OC);
  }
  return G;
}

InternalForceBasis ComputeInternalForceBasis(const TripodContacts& contacts) {
  CheckContactLayout(contacts);
  // Edge force (i, j): +u on contact i and -u on contact j, u the unit vector from i to j (a
  // squeeze along the edge). It sums to zero and its moment (p_i - p_j) x u vanishes, so it lies in
  // ker G; the three are independent for a non-degenerate triangle.
  constexpr std::array<std::array<int, 2>, 3> kEdges = {{{0, 1}, {1, 2}, {2, 0}}};
  InternalForceBasis edges = InternalForceBasis::Zero();
  for (int k = 0; k < 3; ++k) {
    const int i = kEdges[k][0];
    const int j = kEdges[k][1];
    const Vector3 u = (contacts[j].p_OC - contacts[i].p_OC).normalized();
    edges.block<3, 1>(3 * i, k) = u;
    edges.block<3, 1>(3 * j, k) = -u;
  }
  Eigen::HouseholderQR<InternalForceBasis> qr(edges);
  InternalForceBasis E = qr.householderQ() * InternalForceBasis::Identity();
  return E;
}

ContactForces ComputeManipulatingForces(const GraspMatrix& G, const Wrench& w_ext) {
  // G^+ = G^T (G G^T)^-1 for a full-row-rank G.
  const Eigen::Matrix<double, 6, 6> gram = G * G.transpose();
  const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(gram);
  if (llt.info() != Eigen::Success) {
    throw GraspError("contacts",
                     "the grasp matrix is rank-deficient (G G^T not positive definite)");
  }
  return -G.transpose() * llt.solve(w_ext);
}

}  // namespace grasp::core
