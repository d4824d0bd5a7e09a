#include "grasp/core/models/soft_finger.h"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "grasp/core/analysis/force_focus.h"
#include "grasp/core/grasp_error.h"
#include "grasp/core/solvers/grip_force_search.h"
#include "grasp/core/solvers/piecewise_quadratic.h"
#include "grasp/core/statics/grasp_matrix.h"

namespace grasp::core {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// The problem on the grip-force surface in z = (y, m): the hard-finger one with a column per
// soft contact, B += [J^T T + W], Phi += [T].
GripForceSurface SoftFingerSurface(const SoftFingerProblem& p) {
  GripForceSurface surface = MinTorqueSurface(p.hard);
  const int n = p.dimension();
  surface.B.conservativeResize(Eigen::NoChange, n);
  surface.B.rightCols(n - 3) = p.hard.J.transpose() * p.T + p.W;
  surface.Phi.conservativeResize(Eigen::NoChange, n);
  surface.Phi.rightCols(n - 3) = p.T;
  return surface;
}

VectorXd Unconstrained(const SoftFingerProblem& p, const GripForceSurface& r) {
  const MatrixXd A = r.k_positive.asDiagonal() * r.B;
  const Eigen::JacobiSVD<MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const VectorXd s = svd.singularValues();
  if (!(s[s.size() - 1] > 1e-12 * s[0])) {
    throw GraspError("", Describe("K [J^T E, J^T T + W] has rank below ", p.dimension(),
                                  " (singular values ", s.transpose(),
                                  "): an internal force or normal torque costs no joint torque, so "
                                  "the minimum-torque solution is not unique"));
  }
  VectorXd z = svd.solve(-(r.k_positive.asDiagonal() * r.a));
  if (r.sign_dependent)
    z = MinimizePiecewiseQuadratic(MatrixXd(r.B), r.a, r.k_positive, r.k_negative, z);
  return z;
}

}  // namespace

bool HasSoftContacts(const TripodContacts& contacts) {
  return std::any_of(contacts.begin(), contacts.end(),
                     [](const Contact& c) { return c.model == ContactModel::kSoftFinger; });
}

SoftFingerProblem MakeSoftFingerProblem(const TripodContacts& contacts, const HandModel& hand,
                                        const HandPosture& posture, const HandJacobian& J,
                                        const JointWeights& k, const JointWeights& k_negative,
                                        const Wrench& w_ext) {
  SoftFingerProblem p;
  p.hard = MakeMinTorqueProblem(contacts, J, k, k_negative, w_ext);
  p.contacts = contacts;
  for (int i = 0; i < kNumFingers; ++i) {
    if (contacts[i].model == ContactModel::kSoftFinger) p.soft.push_back(i);
  }
  if (p.soft.empty()) throw GraspError("contacts", "no soft-finger contact");
  const int s = static_cast<int>(p.soft.size());
  const GraspMatrix G = ComputeGraspMatrix(contacts);
  const auto kinematics = ComputeHandKinematics(hand, posture);
  p.T.resize(kNumForceComponents, s);
  p.W = MatrixXd::Zero(kNumJoints, s);
  for (int k_soft = 0; k_soft < s; ++k_soft) {
    const int i = p.soft[k_soft];
    Wrench unit_torque = Wrench::Zero();
    unit_torque.tail<3>() = contacts[i].n_O;
    p.T.col(k_soft) = ComputeManipulatingForces(G, unit_torque);  // -G^+ [0; n_i]
    for (int j = 0; j < kJointsPerFinger; ++j) {
      p.W(kJointsPerFinger * i + j, k_soft) = kinematics[i].axis_O[j].dot(contacts[i].n_O);
    }
  }
  return p;
}

ContactForces SoftFingerForces(const SoftFingerProblem& p, const VectorXd& z) {
  return p.hard.t_v + p.hard.E * z.head<3>() + p.T * z.tail(z.size() - 3);
}

JointTorques SoftFingerJointTorques(const SoftFingerProblem& p, const VectorXd& z) {
  return p.hard.J.transpose() * SoftFingerForces(p, z) + p.W * z.tail(z.size() - 3);
}

double SoftFingerCost(const SoftFingerProblem& p, const VectorXd& z) {
  return WeightedTorques(p.hard, SoftFingerJointTorques(p, z)).norm();
}

double SoftFingerGripForce(const SoftFingerProblem& p, const VectorXd& z) {
  const ContactForces internal = p.hard.E * z.head<3>() + p.T * z.tail(z.size() - 3);
  double g = 0.0;
  for (int i = 0; i < kNumFingers; ++i) g += internal.segment<3>(3 * i).norm();
  return g;
}

SoftFingerSolution SolveSoftFingerMinTorque(const SoftFingerProblem& p,
                                            std::optional<double> grip_force_n,
                                            const GripForceSearchOptions& options) {
  const GripForceSurface surface = SoftFingerSurface(p);
  SoftFingerSolution solution;
  const VectorXd z_free = Unconstrained(p, surface);  // also the rank check
  if (!grip_force_n) {
    solution.z = z_free;
    solution.report.status = SolverStatus::kConverged;
    solution.report.message = surface.sign_dependent
                                  ? "closed form per sign pattern (Newton on the pieces)"
                                  : "closed form (least squares)";
    return solution;
  }
  // The hard-finger solution (m = 0) as a hint: soft fingers can always do what hard ones do.
  const GripForceSolution hard = SolveMinTorqueAtGripForce(p.hard, *grip_force_n, options);
  SurfaceVector hint = SurfaceVector::Zero(p.dimension());
  hint.head<3>() = hard.y;
  const GripForceSearchResult found =
      SearchGripForceSurface(surface, *grip_force_n, options, {hint});
  solution.z = found.z;
  solution.report = found.report;
  solution.report.evaluations += hard.report.evaluations;
  solution.report.message = Describe("soft fingers (", p.soft.size(), "): ", found.report.message);
  return solution;
}

GraspSolution DescribeSoftFingerSolution(const SoftFingerProblem& p, const VectorXd& z) {
  GraspSolution s;
  const int count = static_cast<int>(p.soft.size());
  s.y = z.head<3>();
  s.manipulating_forces = p.hard.t_v;
  s.internal_forces = p.hard.E * s.y + p.T * z.tail(count);
  s.forces = s.manipulating_forces + s.internal_forces;
  s.joint_torques = SoftFingerJointTorques(p, z);
  s.cost = WeightedTorques(p.hard, s.joint_torques).norm();
  s.grip_force_n = SoftFingerGripForce(p, z);
  s.focus = ComputeForceFocus(p.contacts, s.forces);
  for (int k = 0; k < count; ++k) s.normal_torques_nm[p.soft[k]] = z[3 + k];
  s.stable = true;
  for (int i = 0; i < kNumFingers; ++i) {
    s.constraints[i] = EvaluateContactConstraints(p.contacts[i], s.forces.segment<3>(3 * i),
                                                  s.normal_torques_nm[i]);
    s.stable = s.stable && s.constraints[i].unilateral_holds && s.constraints[i].friction_holds &&
               s.constraints[i].torsional_holds;
  }
  return s;
}

}  // namespace grasp::core
