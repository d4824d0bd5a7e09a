#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "grasp/core/hand/default_hand.h"
#include "grasp/core/hand/dh_row.h"
#include "grasp/core/hand/finger_model.h"
#include "grasp/core/hand/hand_model.h"

namespace grasp::core {
namespace {

RigidTransform RotZ(double a) { return RigidTransform(Eigen::AngleAxisd(a, Vector3::UnitZ())); }
RigidTransform RotX(double a) { return RigidTransform(Eigen::AngleAxisd(a, Vector3::UnitX())); }
RigidTransform Trans(const Vector3& v) { return RigidTransform(Eigen::Translation3d(v)); }

TEST(DhRow, IsRzTzTxRx) {
  const DhRow row{0.043, -std::numbers::pi / 2, 0.01, 0.2};
  const double q = 0.7;
  const RigidTransform expected = RotZ(0.2 + q) * Trans(Vector3(0, 0, 0.01)) *
                                  Trans(Vector3(0.043, 0, 0)) * RotX(-std::numbers::pi / 2);
  EXPECT_TRUE(DhTransform(row, q).isApprox(expected, 1e-14));
}

Vector4 RandomAngles(const FingerModel& f, std::mt19937& rng) {
  Vector4 q;
  for (int j = 0; j < 4; ++j) {
    std::uniform_real_distribution<double> d(f.limits[j].lower_rad, f.limits[j].upper_rad);
    q[j] = d(rng);
  }
  return q;
}

TEST(FingerKinematics, JacobianEqualsFiniteDifferencesOfTheFingertip) {
  const HandModel hand = DefaultHandModel();
  const RigidTransform X_OP = DefaultPalmPose();
  std::mt19937 rng(3);
  for (Finger f : kAllFingers) {
    for (int trial = 0; trial < 50; ++trial) {
      const Vector4 q = RandomAngles(hand.finger(f), rng);
      const FingerKinematics kin = ComputeFingerKinematics(hand.finger(f), X_OP, q);
      const auto J = ComputeFingerJacobian(kin, kin.X_OT.translation());
      constexpr double h = 1e-6;
      for (int j = 0; j < 4; ++j) {
        Vector4 qp = q, qm = q;
        qp[j] += h;
        qm[j] -= h;
        const Vector3 fd = (ComputeFingerKinematics(hand.finger(f), X_OP, qp).X_OT.translation() -
                            ComputeFingerKinematics(hand.finger(f), X_OP, qm).X_OT.translation()) /
                           (2 * h);
        EXPECT_LT((J.col(j) - fd).norm(), 1e-9) << FingerName(f) << " joint " << j;
      }
    }
  }
}

TEST(FingerKinematics, TableOneLayoutPutsJointsWhereTheRowsSay) {
  // With all joints at zero the long fingers are straight along their metacarpal direction.
  const HandModel hand = DefaultHandModel();
  const FingerModel& middle = hand.finger(Finger::kMiddle);
  const FingerKinematics kin =
      ComputeFingerKinematics(middle, RigidTransform::Identity(), Vector4::Zero());
  EXPECT_LT((kin.p_OJ[0] - Vector3(0.0807, 0, 0)).norm(), 1e-12);  // MCP at mcm on P's x
  const double length = 0.0807 + 0.0495 + 0.0319 + 0.0200;
  EXPECT_LT((kin.X_OT.translation() - Vector3(length, 0, 0)).norm(), 1e-12);
  // MCP ab/adduction turns about the palm normal; flexion about the radial axis.
  EXPECT_LT((kin.axis_O[0] - Vector3::UnitZ()).norm(), 1e-12);
  EXPECT_LT((kin.axis_O[1] - Vector3::UnitY()).norm(), 1e-12);
  // Positive flexion bends the finger to the palmar side (-z of P).
  Vector4 q = Vector4::Zero();
  q[1] = 0.3;
  EXPECT_LT(ComputeFingerKinematics(middle, RigidTransform::Identity(), q).X_OT.translation().z(),
            0);
}

TEST(HandJacobian, IsBlockDiagonalWithEachFingersJacobianAtItsContact) {
  const HandModel hand = DefaultHandModel();
  HandPosture posture;
  posture.X_OP = DefaultPalmPose();
  posture.q << 0.1, 0.5, 0.9, 0.3, 0.1, 0.4, 0.6, 0.4, -0.1, 0.3, 0.8, 0.5;
  const TripodContacts contacts = ExampleContacts();
  const HandJacobian J = ComputeHandJacobian(hand, posture, contacts);
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      if (k != i) {
        EXPECT_EQ((J.block<3, 4>(3 * i, 4 * k).norm()), 0.0);
      }
    }
    const auto kin =
        ComputeFingerKinematics(hand.fingers[i], posture.X_OP, posture.finger_q(kAllFingers[i]));
    const Eigen::Matrix<double, 3, 4> block = J.block<3, 4>(3 * i, 4 * i);
    EXPECT_TRUE(block.isApprox(ComputeFingerJacobian(kin, contacts[i].p_OC)));
  }
}

TEST(HandJacobian, TransposeMapsForcesToTorquesByVirtualWork) {
  // tau . q_dot = t . (J q_dot): the torques J^T t do the same work as the forces.
  const HandModel hand = DefaultHandModel();
  HandPosture posture;
  posture.X_OP = DefaultPalmPose();
  posture.q.setConstant(0.4);
  const HandJacobian J = ComputeHandJacobian(hand, posture, ExampleContacts());
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 1);
  ContactForces t;
  JointAngles qdot;
  for (int i = 0; i < 9; ++i) t[i] = g(rng);
  for (int i = 0; i < 12; ++i) qdot[i] = g(rng);
  EXPECT_NEAR((J.transpose() * t).dot(qdot), t.dot(J * qdot), 1e-12);
}

// The joint positions are the skeleton of a rigid hand: every segment keeps its length whatever
// the posture, joint 1 sits at the finger's base whatever the angles, the last point is the
// fingertip, and each joint's point lies on the axis it turns about (moving only joint j keeps
// the points up to j still).
TEST(JointPositions, AreARigidChainFromTheBaseToTheFingertip) {
  const HandModel hand = DefaultHandModel();
  HandPosture rest;
  rest.X_OP = DefaultPalmPose();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-0.3, 1.2);
  const auto at_rest = ComputeJointPositions(hand, rest);
  for (int trial = 0; trial < 20; ++trial) {
    HandPosture posture = rest;
    for (int j = 0; j < kNumJoints; ++j) posture.q[j] = angle(rng);
    const auto points = ComputeJointPositions(hand, posture);
    const auto tips = ComputeFingertipPositions(hand, posture);
    for (int f = 0; f < kNumFingers; ++f) {
      EXPECT_LT((points[f][0] - at_rest[f][0]).norm(), 1e-12) << "finger " << f;
      EXPECT_LT((points[f][kJointsPerFinger] - tips[f]).norm(), 1e-12) << "finger " << f;
      for (int k = 0; k < kJointsPerFinger; ++k) {
        EXPECT_NEAR((points[f][k + 1] - points[f][k]).norm(),
                    (at_rest[f][k + 1] - at_rest[f][k]).norm(), 1e-12)
            << "finger " << f << " segment " << k;
      }
      for (int j = 0; j < kJointsPerFinger; ++j) {
        HandPosture moved = posture;
        moved.q[4 * f + j] += 0.2;
        const auto after = ComputeJointPositions(hand, moved);
        for (int k = 0; k <= j; ++k) {
          EXPECT_LT((after[f][k] - points[f][k]).norm(), 1e-12)
              << "finger " << f << " joint " << j << " point " << k;
        }
      }
    }
  }
}

}  // namespace
}  // namespace grasp::core
