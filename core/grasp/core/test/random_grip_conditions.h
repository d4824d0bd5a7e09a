#pragma once
// Seeded random conditions at a grip force and an independent check of the grip-force search: a
// dense sample of directions (Gaussian, in the caller's own unknowns, torques scaled by a contact
// length) refined by a compass search on the sphere, using only the public cost and grip-force
// functions. Shared by the fast gtest suite and the optimised full check
// (grip_force_search_check.cc).

#include <Eigen/Core>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "grasp/core/hand/default_hand.h"
#include "grasp/core/hand/hand_model.h"
#include "grasp/core/models/joint_weights.h"
#include "grasp/core/models/min_torque.h"
#include "grasp/core/models/soft_finger.h"
#include "grasp/core/statics/external_wrench.h"
#include "grasp/core/statics/grip_force.h"

namespace grasp::core::test {

/// One random condition: contacts at the fingertips of a random posture of the default hand
/// (triangle sides 30 - 80 mm), normals in the contact plane or tilted out of it, weights Kb, Kh or
/// random (a third of the random ones sign-dependent), no load or a random one, grip 1 - 20 N.
struct RandomGripCondition {
  TripodContacts contacts;
  HandPosture posture;
  HandJacobian J;
  JointWeights k;
  JointWeights k_negative;
  Wrench w_ext{Wrench::Zero()};
  double grip_force_n{1.0};
};

inline RandomGripCondition MakeRandomGripCondition(unsigned seed, int soft_fingers = 0) {
  static const HandModel hand = DefaultHandModel();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  RandomGripCondition c;
  for (;;) {
    c.posture.X_OP = DefaultPalmPose();
    for (Finger f : kAllFingers) {
      for (int j = 0; j < kJointsPerFinger; ++j) {
        const JointLimit& l = hand.finger(f).limits[j];
        c.posture.q[kJointsPerFinger * FingerIndex(f) + j] =
            l.lower_rad + unit(rng) * (l.upper_rad - l.lower_rad);
      }
    }
    const auto tips = ComputeFingertipPositions(hand, c.posture);
    bool sides_ok = true;
    for (int i = 0; i < 3; ++i) {
      const double side = (tips[(i + 1) % 3] - tips[i]).norm();
      sides_ok = sides_ok && side >= 0.030 && side <= 0.080;
    }
    const Vector3 normal = (tips[1] - tips[0]).cross(tips[2] - tips[0]);
    if (!sides_ok || normal.norm() < 0.3 * 0.030 * 0.030) continue;  // no sliver triangles
    const Vector3 plane_normal = normal.normalized();
    const Vector3 centroid = (tips[0] + tips[1] + tips[2]) / 3.0;
    const bool tilted = unit(rng) < 0.5;
    for (int i = 0; i < 3; ++i) {
      Contact& contact = c.contacts[i];
      contact.p_OC = tips[i];
      // Facing the centroid, turned in the plane by up to 30 deg and, when tilted, out of it by up
      // to 40 deg.
      const Vector3 inward = (centroid - tips[i]).normalized();
      const double in_plane = (unit(rng) - 0.5) * 1.05,
                   out_of_plane = tilted ? (unit(rng) - 0.5) * 1.4 : 0.0;
      const Vector3 turned =
          std::cos(in_plane) * inward + std::sin(in_plane) * plane_normal.cross(inward);
      contact.n_O =
          (std::cos(out_of_plane) * turned + std::sin(out_of_plane) * plane_normal).normalized();
      contact.friction_coefficient = 0.5 + unit(rng);
      if (i < soft_fingers) {
        contact.model = ContactModel::kSoftFinger;
        contact.torsional_friction_m = 0.002 + 0.006 * unit(rng);
      }
    }
    break;
  }
  c.J = ComputeHandJacobian(hand, c.posture, c.contacts);
  const int weights = static_cast<int>(seed % 3);
  c.k = weights == 0   ? PresetWeights(WeightPreset::kBiomechanical)
        : weights == 1 ? PresetWeights(WeightPreset::kHeuristic)
                       : JointWeights::Zero();
  c.k_negative = c.k;
  if (weights == 2) {
    for (int j = 0; j < kNumJoints; ++j) c.k[j] = std::exp(3.0 * (unit(rng) - 0.5));
    c.k_negative = c.k;
    if (unit(rng) < 1.0 / 3.0) {
      for (int j = 0; j < kNumJoints; ++j)
        c.k_negative[j] = c.k[j] * std::exp(2.0 * (unit(rng) - 0.5));
    }
  }
  if (unit(rng) < 0.5) {
    const Vector3 offset(0.01 * gauss(rng), 0.01 * gauss(rng), 0.01 * gauss(rng));
    c.w_ext = GravityWrench(0.5 + 4.5 * unit(rng), offset);
    c.w_ext.tail<3>() += 0.02 * Vector3(gauss(rng), gauss(rng), gauss(rng));  // and a torque, N m
  }
  c.grip_force_n = 1.0 + 19.0 * unit(rng);
  return c;
}

inline MinTorqueProblem HardProblem(const RandomGripCondition& c, double weight_scale = 1.0) {
  return MakeMinTorqueProblem(c.contacts, c.J, weight_scale * c.k, weight_scale * c.k_negative,
                              c.w_ext);
}

inline SoftFingerProblem SoftProblem(const RandomGripCondition& c) {
  return MakeSoftFingerProblem(c.contacts, DefaultHandModel(), c.posture, c.J, c.k, c.k_negative,
                               c.w_ext);
}

/// A direction of the check's search (n <= 6 entries, no heap allocation).
using DenseVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;

/// The lowest cost(d) over `samples` Gaussian directions d of R^n, then a compass search on the
/// sphere from the best `starts` mutually distinct samples until the step is below 1e-11 rad.
/// cost(d) must be the cost at the surface point in direction d. Returns the best direction too.
template <typename Cost>
double DenseSurfaceMinimum(int n, const Cost& cost, int samples, int starts, unsigned seed,
                           DenseVector* best_direction = nullptr) {
  using Square = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<DenseVector> directions(samples);
  std::vector<double> values(samples);
  for (int s = 0; s < samples; ++s) {
    DenseVector d(n);
    for (int k = 0; k < n; ++k) d[k] = gauss(rng);
    directions[s] = d.normalized();
    values[s] = cost(directions[s]);
  }
  std::vector<int> order(samples);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return values[a] < values[b]; });
  double best = values[order.front()];
  if (best_direction != nullptr) *best_direction = directions[order.front()];
  for (int k = 0; k < std::min(starts, samples); ++k) {
    DenseVector d = directions[order[k]];
    double value = values[order[k]];
    for (double step = 0.05; step > 1e-11;) {
      const Eigen::HouseholderQR<DenseVector> qr(d);
      const Square U = Square(qr.householderQ()).rightCols(n - 1);
      bool moved = false;
      for (int j = 0; j < n - 1 && !moved; ++j) {
        for (double sign : {1.0, -1.0}) {
          const DenseVector trial = (d + sign * step * U.col(j)).normalized();
          const double v = cost(trial);
          if (v < value) {
            // A pattern move: the step repeated, doubling, while it improves, so that a long
            // narrow valley (an unknown that moves no internal force) is followed in few steps.
            DenseVector delta = trial - d;
            d = trial;
            value = v;
            for (;;) {
              delta *= 2.0;
              const DenseVector further = (d + delta).normalized();
              const double w = cost(further);
              if (!(w < value)) break;
              d = further;
              value = w;
            }
            moved = true;
            break;
          }
        }
      }
      if (!moved) step *= 0.5;
    }
    if (value < best) {
      best = value;
      if (best_direction != nullptr) *best_direction = d;
    }
  }
  return best;
}

/// The dense check of a hard-finger problem at grip force c.
inline double DenseHardMinimum(const MinTorqueProblem& p, double c, int samples, unsigned seed) {
  return DenseSurfaceMinimum(
      3,
      [&](const DenseVector& d) {
        const double g = GripForce(p.E, Vector3(d));
        return g > 0.0 ? MinTorqueCost(p, (c / g) * Vector3(d))
                       : std::numeric_limits<double>::infinity();
      },
      samples, 6, seed);
}

/// The dense check of a soft-finger problem: normal torques sampled in units of 20 mm x force.
/// The torques and internal forces are affine in z; their maps are read off the public functions
/// once (tau(e_k) - tau(0), forces(e_k) - forces(0)), so that the search evaluates them without
/// allocating, and the best point's cost is then checked against SoftFingerCost itself.
inline double DenseSoftMinimum(const SoftFingerProblem& p, double c, int samples, unsigned seed) {
  const int n = p.dimension();
  using Map12 = Eigen::Matrix<double, kNumJoints, Eigen::Dynamic, 0, kNumJoints, 6>;
  using Map9 =
      Eigen::Matrix<double, kNumForceComponents, Eigen::Dynamic, 0, kNumForceComponents, 6>;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  const JointTorques tau0 = SoftFingerJointTorques(p, zero);
  const ContactForces t0 = SoftFingerForces(p, zero);
  Map12 B(kNumJoints, n);
  Map9 Phi(kNumForceComponents, n);
  for (int k = 0; k < n; ++k) {
    const Eigen::VectorXd e = Eigen::VectorXd::Unit(n, k);
    B.col(k) = SoftFingerJointTorques(p, e) - tau0;
    Phi.col(k) = SoftFingerForces(p, e) - t0;
  }
  DenseVector scale = DenseVector::Ones(n);
  scale.tail(n - 3).setConstant(0.02);
  const auto surface_point = [&](const DenseVector& d, double* grip) {
    const DenseVector z = scale.cwiseProduct(d);
    const ContactForces f = Phi * z;
    *grip = f.segment<3>(0).norm() + f.segment<3>(3).norm() + f.segment<3>(6).norm();
    return DenseVector((c / *grip) * z);
  };
  const auto cost = [&](const DenseVector& d) {
    double g = 0.0;
    const DenseVector z = surface_point(d, &g);
    if (!(g > 0.0)) return std::numeric_limits<double>::infinity();
    const double value = WeightedTorques(p.hard, tau0 + B * z).norm();
    return std::isfinite(value) ? value : std::numeric_limits<double>::infinity();
  };
  DenseVector best_direction;
  const double best = DenseSurfaceMinimum(n, cost, samples, 8, seed, &best_direction);
  // The maps are the public functions' own: the same cost and grip force there.
  double g = 0.0;
  const Eigen::VectorXd z = surface_point(best_direction, &g);
  const double public_cost = SoftFingerCost(p, z), public_grip = SoftFingerGripForce(p, z);
  if (!(std::abs(public_cost - best) <= 1e-12 * best) ||
      !(std::abs(public_grip - c) <= 1e-12 * c)) {
    throw std::logic_error("dense soft check: its cost " + std::to_string(best) +
                           " or grip force differs from the public "
                           "functions' (" +
                           std::to_string(public_cost) + ", " + std::to_string(public_grip) +
                           " N)");
  }
  return best;
}

}  // namespace grasp::core::test
