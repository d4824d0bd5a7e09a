// Soft-finger contacts: equilibrium of the extended grasp matrix, the rotational Jacobian by finite
// differences, the minimum against sampling, soft never costlier than hard, and the torsional
// report.
#include "grasp/core/models/soft_finger.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "grasp/core/grasp_error.h"
#include "grasp/core/hand/default_hand.h"
#include "grasp/core/hand/inverse_kinematics.h"
#include "grasp/core/models/predict_grasp.h"
#include "grasp/core/statics/external_wrench.h"

namespace grasp::core {
namespace {

using Eigen::VectorXd;

struct Example {
  TripodContacts contacts{ExampleContacts()};
  HandModel hand{DefaultHandModel()};
  HandPosture posture;
  HandJacobian J;
  explicit Example(std::initializer_list<int> soft) {
    for (int i : soft) {
      contacts[i].model = ContactModel::kSoftFinger;
      contacts[i].torsional_friction_m = 0.005;
    }
    posture = SolveHandInverseKinematics(hand, DefaultPalmPose(), contacts, DefaultThumbIpAngle());
    J = ComputeHandJacobian(hand, posture, contacts);
  }
  SoftFingerProblem Problem(const Wrench& w, WeightPreset preset = WeightPreset::kHeuristic) const {
    const JointWeights k = PresetWeights(preset);
    return MakeSoftFingerProblem(contacts, hand, posture, J, k, k, w);
  }
};

const Wrench kLoad = GravityWrench(2.0, Vector3(0.004, -0.003, 0.01));

TEST(SoftFinger, EveryZBalancesTheLoadWithTheNormalTorques) {
  const Example e({0, 1, 2});
  const SoftFingerProblem p = e.Problem(kLoad);
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 2.0);
  for (int trial = 0; trial < 50; ++trial) {
    VectorXd z(6);
    for (int k = 0; k < 6; ++k) z[k] = (k < 3 ? 1.0 : 0.01) * g(rng);
    const ContactForces t = SoftFingerForces(p, z);
    Vector3 force = Vector3::Zero(), torque = Vector3::Zero();
    for (int i = 0; i < 3; ++i) {
      force += t.segment<3>(3 * i);
      torque += e.contacts[i].p_OC.cross(t.segment<3>(3 * i)) + z[3 + i] * e.contacts[i].n_O;
    }
    EXPECT_LT((force + kLoad.head<3>()).norm(), 1e-12);
    EXPECT_LT((torque + kLoad.tail<3>()).norm(), 1e-12);
  }
}

TEST(SoftFinger, NormalTorqueJointTorquesAreTheRotationalJacobianByFiniteDifferences) {
  // Virtual work: a joint rate qdot_j turns the distal phalanx at omega = d(R)/dq_j; the torque
  // m n does work m n . omega, so W_ji = n_i . omega_j.
  const Example e({0, 1, 2});
  const SoftFingerProblem p = e.Problem(kLoad);
  const double h = 1e-6;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 4; ++j) {
      HandPosture plus = e.posture, minus = e.posture;
      plus.q[4 * i + j] += h;
      minus.q[4 * i + j] -= h;
      const Matrix3 Rp = ComputeHandKinematics(e.hand, plus)[i].X_OT.linear();
      const Matrix3 Rm = ComputeHandKinematics(e.hand, minus)[i].X_OT.linear();
      const Matrix3 R = ComputeHandKinematics(e.hand, e.posture)[i].X_OT.linear();
      const Matrix3 S = (Rp - Rm) / (2 * h) * R.transpose();  // [omega]x
      const Vector3 omega(S(2, 1), S(0, 2), S(1, 0));
      EXPECT_NEAR(p.W(4 * i + j, i), omega.dot(e.contacts[i].n_O), 1e-7) << i << " " << j;
      for (int other = 0; other < 3; ++other) {
        if (other != i) {
          EXPECT_EQ(p.W(4 * other + j, i), 0.0);
        }
      }
    }
  }
}

TEST(SoftFinger, UnconstrainedMinimumBeatsPerturbationsAndIsNeverCostlierThanHard) {
  for (std::initializer_list<int> soft : {std::initializer_list<int>{0}, {1, 2}, {0, 1, 2}}) {
    const Example e(soft);
    const SoftFingerProblem p = e.Problem(kLoad);
    const SoftFingerSolution s = SolveSoftFingerMinTorque(p, std::nullopt);
    const double best = SoftFingerCost(p, s.z);
    std::mt19937 rng(9);
    std::normal_distribution<double> g(0.0, 1.0);
    for (int trial = 0; trial < 2000; ++trial) {
      const double scale = std::pow(10.0, -6.0 + 6.0 * trial / 2000.0);
      VectorXd dz(p.dimension());
      for (int k = 0; k < dz.size(); ++k) dz[k] = scale * g(rng) * (k < 3 ? 1.0 : 0.01);
      EXPECT_GE(SoftFingerCost(p, s.z + dz), best - 1e-15);
    }
    const double hard = MinTorqueCost(p.hard, SolveMinTorqueUnconstrained(p.hard));
    EXPECT_LE(best, hard + 1e-15);
    // With m = 0 the soft problem is the hard one.
    VectorXd z0 = VectorXd::Zero(p.dimension());
    z0.head<3>() = SolveMinTorqueUnconstrained(p.hard);
    EXPECT_NEAR(SoftFingerCost(p, z0), hard, 1e-14);
  }
}

TEST(SoftFinger, AtGripForceBeatsRandomDirectionsAndTheHardSolution) {
  const Example e({0, 1, 2});
  for (const Wrench& w : {Wrench::Zero().eval(), kLoad}) {
    const SoftFingerProblem p = e.Problem(w);
    const double c = 5.0;
    const SoftFingerSolution s = SolveSoftFingerMinTorque(p, c);
    ASSERT_EQ(s.report.status, SolverStatus::kConverged) << s.report.message;
    EXPECT_NEAR(SoftFingerGripForce(p, s.z), c, 1e-9 * c);
    const double best = SoftFingerCost(p, s.z);
    EXPECT_LE(best, MinTorqueCost(p.hard, SolveMinTorqueAtGripForce(p.hard, c).y) + 1e-12);
    std::mt19937 rng(17);
    std::normal_distribution<double> g(0.0, 1.0);
    double sampled = INFINITY;
    for (int trial = 0; trial < 200000; ++trial) {
      VectorXd d(6);
      for (int k = 0; k < 6; ++k) d[k] = g(rng);
      sampled = std::min(sampled, SoftFingerCost(p, (c / SoftFingerGripForce(p, d)) * d));
    }
    EXPECT_LE(best, sampled + 1e-12);
  }
}

TEST(SoftFinger, PredictGraspReportsTheNormalTorquesAndTheTorsionalLimit) {
  GraspCondition condition;
  condition.w_ext = kLoad;
  condition.grip_force_n = 5.0;
  for (Contact& c : condition.contacts) {
    c.model = ContactModel::kSoftFinger;
    c.torsional_friction_m = 0.002;
  }
  const Prediction p = PredictGrasp(condition);
  bool any_torque = false;
  for (int i = 0; i < 3; ++i) {
    const ContactConstraintReport& r = p.solution.constraints[i];
    EXPECT_EQ(r.normal_torque_nm, p.solution.normal_torques_nm[i]);
    EXPECT_NEAR(r.torsional_margin_nm, 0.002 * r.normal_force_n - std::abs(r.normal_torque_nm),
                1e-15);
    EXPECT_EQ(r.torsional_holds, r.normal_force_n > 0.0 && r.torsional_margin_nm >= 0.0);
    any_torque = any_torque || std::abs(p.solution.normal_torques_nm[i]) > 1e-6;
  }
  EXPECT_TRUE(any_torque);
  // A hard contact transmits none and is always within its (absent) torsional limit.
  GraspCondition hard;
  hard.w_ext = kLoad;
  const Prediction q = PredictGrasp(hard);
  for (const auto& r : q.solution.constraints) {
    EXPECT_EQ(r.normal_torque_nm, 0.0);
    EXPECT_TRUE(r.torsional_holds);
  }
  // Only minimum torque models soft fingers; a bad torsional coefficient is named.
  condition.model = GraspModel::kVirtualFinger;
  EXPECT_THROW(PredictGrasp(condition), GraspError);
  condition.model = GraspModel::kMinimumTorque;
  condition.contacts[2].torsional_friction_m = -1.0;
  try {
    PredictGrasp(condition);
    FAIL();
  } catch (const GraspError& error) {
    EXPECT_EQ(error.field(), "contacts[2].torsional_friction_m");
  }
}

}  // namespace
}  // namespace grasp::core
