#include "grasp/core/soft_finger.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include <Eigen/QR>
#include <Eigen/SVD>
#include <nlopt.h>

#include "grasp/core/force_focus.h"
#include "grasp/core/grasp_error.h"
#include "grasp/core/grasp_matrix.h"
#include "grasp/core/nlopt_status.h"
#include "grasp/core/piecewise_quadratic.h"

namespace grasp {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// The problem in z: tau = a + B z, internal forces Phi z, and the grip-force surface at c.
struct Reduced {
  MatrixXd B;       // 12 x n
  JointTorques a;   // 12
  MatrixXd Phi;     // 9 x n
  JointWeights kp, kn;
  bool piecewise{false};
  double c{0.0};
  long evaluations{0};

  double Grip(const VectorXd& d) const {
    const ContactForces f = Phi * d;
    double g = 0.0;
    for (int i = 0; i < kNumFingers; ++i) g += f.segment<3>(3 * i).norm();
    return g;
  }
  double CostSquared(const VectorXd& z, VectorXd* grad_z) const {
    const JointTorques tau = a + B * z;
    JointTorques w2tau;
    for (int j = 0; j < kNumJoints; ++j) {
      const double k = (!piecewise || tau[j] >= 0.0) ? kp[j] : kn[j];
      w2tau[j] = k * k * tau[j];
    }
    if (grad_z != nullptr) *grad_z = 2.0 * (B.transpose() * w2tau);
    return tau.dot(w2tau);
  }
  // Cost squared at the surface point in direction d and its gradient with respect to d.
  double Evaluate(const VectorXd& d, VectorXd* gradient) {
    ++evaluations;
    const ContactForces f = Phi * d;
    double g = 0.0;
    VectorXd grad_g = VectorXd::Zero(d.size());
    for (int i = 0; i < kNumFingers; ++i) {
      const double ni = f.segment<3>(3 * i).norm();
      g += ni;
      if (ni > 1e-300) grad_g += Phi.middleRows<3>(3 * i).transpose() * (f.segment<3>(3 * i) / ni);
    }
    const VectorXd z = (c / g) * d;
    if (gradient == nullptr) return CostSquared(z, nullptr);
    VectorXd grad_z;
    const double value = CostSquared(z, &grad_z);
    *gradient = (c / g) * (grad_z - grad_g * (d.dot(grad_z) / g));
    return value;
  }
};

struct Chart {
  Reduced* problem;
  VectorXd d0;
  MatrixXd U;  // n x (n - 1), orthonormal, orthogonal to d0
};

double ChartObjective(unsigned n, const double* u, double* grad, void* data) {
  auto* chart = static_cast<Chart*>(data);
  const VectorXd d = chart->d0 + chart->U * Eigen::Map<const VectorXd>(u, n);
  VectorXd grad_d;
  const double value = chart->problem->Evaluate(d, grad != nullptr ? &grad_d : nullptr);
  if (grad != nullptr) Eigen::Map<VectorXd>(grad, n) = chart->U.transpose() * grad_d;
  return value;
}

MatrixXd ComplementBasis(const VectorXd& d) {
  const Eigen::HouseholderQR<MatrixXd> qr(d);
  const MatrixXd Q = qr.householderQ() * MatrixXd::Identity(d.size(), d.size());
  return Q.rightCols(d.size() - 1);
}

Reduced MakeReduced(const SoftFingerProblem& p) {
  const int n = p.dimension();
  Reduced r;
  r.B.resize(kNumJoints, n);
  r.B.leftCols<3>() = p.hard.J.transpose() * p.hard.E;
  r.B.rightCols(n - 3) = p.hard.J.transpose() * p.T + p.W;
  r.a = p.hard.J.transpose() * p.hard.t_v;
  r.Phi.resize(kNumForceComponents, n);
  r.Phi.leftCols<3>() = p.hard.E;
  r.Phi.rightCols(n - 3) = p.T;
  r.kp = p.hard.k;
  r.kn = p.hard.k_negative;
  r.piecewise = p.hard.sign_dependent;
  return r;
}

VectorXd Unconstrained(const SoftFingerProblem& p, const Reduced& r) {
  const MatrixXd A = r.kp.asDiagonal() * r.B;
  const Eigen::JacobiSVD<MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const VectorXd s = svd.singularValues();
  if (!(s[s.size() - 1] > 1e-12 * s[0])) {
    throw GraspError("", Describe("K [J^T E, J^T T + W] has rank below ", p.dimension(), " (singular values ",
                                  s.transpose(), "): an internal force or normal torque costs no joint torque, so "
                                  "the minimum-torque solution is not unique"));
  }
  VectorXd z = svd.solve(-(r.kp.asDiagonal() * r.a));
  if (r.piecewise) z = MinimizePiecewiseQuadratic(r.B, r.a, r.kp, r.kn, z);
  return z;
}

}  // namespace

bool HasSoftContacts(const TripodContacts& contacts) {
  return std::any_of(contacts.begin(), contacts.end(),
                     [](const Contact& c) { return c.model == ContactModel::kSoftFinger; });
}

SoftFingerProblem MakeSoftFingerProblem(const TripodContacts& contacts, const HandModel& hand,
                                        const HandPosture& posture, const HandJacobian& J,
                                        const JointWeights& k, const JointWeights& k_negative, const Wrench& w_ext) {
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

SoftFingerSolution SolveSoftFingerMinTorque(const SoftFingerProblem& p, std::optional<double> grip_force_n,
                                            const GripForceSearchOptions& options) {
  Reduced r = MakeReduced(p);
  const int n = p.dimension();
  SoftFingerSolution solution;
  const VectorXd z_free = Unconstrained(p, r);
  if (!grip_force_n) {
    solution.z = z_free;
    solution.status = SolverStatus::kConverged;
    solution.message = r.piecewise ? "closed form per sign pattern (Newton on the pieces)" : "closed form (least squares)";
    return solution;
  }
  const double c = *grip_force_n;
  if (!std::isfinite(c) || c <= 0.0) throw GraspError("grip_force", Describe("must be finite and > 0 N, got ", c));
  r.c = c;

  // Directions: a seeded sample of the sphere (more per extra dimension), the unconstrained
  // optimum's, and the hard-finger solution's (m = 0).
  std::vector<VectorXd> directions;
  const int count = std::max(options.coarse_directions, 8) << (n - 3);
  std::mt19937 rng(20261214);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int i = 0; i < count; ++i) {
    VectorXd d(n);
    for (int k = 0; k < n; ++k) d[k] = gauss(rng);
    directions.push_back(d.normalized());
  }
  if (z_free.norm() > 0.0) directions.push_back(z_free.normalized());
  VectorXd hard(n);
  hard.setZero();
  hard.head<3>() = SolveMinTorqueAtGripForce(p.hard, c, options).y;
  if (hard.norm() > 0.0) directions.push_back(hard.normalized());
  std::vector<double> values(directions.size());
  for (size_t i = 0; i < directions.size(); ++i) values[i] = r.Evaluate(directions[i], nullptr);
  std::vector<size_t> order(directions.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t x, size_t y) { return values[x] < values[y]; });
  std::vector<VectorXd> starts;
  const double min_cos = std::cos(options.start_separation_rad);
  for (size_t i : order) {
    if (static_cast<int>(starts.size()) >= std::max(options.refine_starts, 1)) break;
    if (std::all_of(starts.begin(), starts.end(), [&](const VectorXd& s) { return s.dot(directions[i]) < min_cos; })) {
      starts.push_back(directions[i]);
    }
  }
  VectorXd best_d = starts.front();
  double best_value = values[order.front()];
  nlopt_result best_result = NLOPT_FAILURE;
  bool have_refined = false;
  for (const VectorXd& start : starts) {
    Chart chart{&r, start, ComplementBasis(start)};
    nlopt_opt opt = nlopt_create(NLOPT_LD_LBFGS, n - 1);
    nlopt_set_min_objective(opt, ChartObjective, &chart);
    nlopt_set_xtol_rel(opt, options.xtol_rel);
    nlopt_set_xtol_abs1(opt, options.xtol_rel);
    nlopt_set_ftol_rel(opt, 1e-15);
    nlopt_set_maxeval(opt, options.max_evaluations_per_start);
    std::vector<double> u(n - 1, 0.0);
    double value = 0.0;
    const nlopt_result result = nlopt_optimize(opt, u.data(), &value);
    nlopt_destroy(opt);
    const VectorXd d = chart.d0 + chart.U * Eigen::Map<const VectorXd>(u.data(), n - 1);
    const double checked = r.Evaluate(d, nullptr);  // a failed run may leave value unset
    if (!have_refined || checked < best_value) {
      best_d = d;
      best_value = checked;
      best_result = result;
      have_refined = true;
    }
  }
  VectorXd z = (c / r.Grip(best_d)) * best_d;
  if (p.hard.t_v.isZero(0.0) && !r.piecewise) {  // C(z) = C(-z): the squeezing one
    const ContactForces t = SoftFingerForces(p, z);
    const Vector3 centroid = (p.contacts[0].p_OC + p.contacts[1].p_OC + p.contacts[2].p_OC) / 3.0;
    double squeeze = 0.0;
    for (int i = 0; i < kNumFingers; ++i) squeeze += t.segment<3>(3 * i).dot(centroid - p.contacts[i].p_OC);
    if (squeeze < 0.0) z = -z;
  }
  solution.z = z;
  solution.evaluations = static_cast<int>(r.evaluations);
  solution.status = SolverStatusOf(best_result);
  solution.message = Describe("soft fingers (", p.soft.size(), "): NLopt L-BFGS result ", static_cast<int>(best_result),
                              " after ", starts.size(), " refinements of ", directions.size(), " directions");
  const double error = std::abs(SoftFingerGripForce(p, z) - c);
  if (!(error <= 1e-9 * c)) {
    solution.status = SolverStatus::kFailure;
    solution.message = Describe("grip force constraint violated by ", error, " N (", solution.message, ")");
  }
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
    s.constraints[i] = EvaluateContactConstraints(p.contacts[i], s.forces.segment<3>(3 * i), s.normal_torques_nm[i]);
    s.stable = s.stable && s.constraints[i].unilateral_holds && s.constraints[i].friction_holds &&
               s.constraints[i].torsional_holds;
  }
  return s;
}

}  // namespace grasp
