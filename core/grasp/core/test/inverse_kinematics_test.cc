#include "grasp/core/hand/inverse_kinematics.h"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "grasp/core/hand/default_hand.h"

namespace grasp::core {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

void ExpectInsideLimits(const HandModel& hand, const HandPosture& posture) {
  for (Finger f : kAllFingers) {
    for (int j = 0; j < 4; ++j) {
      const double q = posture.q[4 * FingerIndex(f) + j];
      EXPECT_TRUE(hand.finger(f).limits[j].Contains(q))
          << FingerName(f) << " joint " << j << " = " << q;
    }
  }
}

TEST(InverseKinematics, ReachesTheExampleContactsWithinLimits) {
  const HandModel hand = DefaultHandModel();
  const TripodContacts contacts = ExampleContacts();
  const HandPosture posture =
      SolveHandInverseKinematics(hand, DefaultPalmPose(), contacts, DefaultThumbIpAngle());
  const auto tips = ComputeFingertipPositions(hand, posture);
  for (int i = 0; i < 3; ++i) EXPECT_LT((tips[i] - contacts[i].p_OC).norm(), 1e-9);
  ExpectInsideLimits(hand, posture);
  // The rules of the paper's 4.1: DIP = 2/3 PIP for index and middle, thumb IP as given.
  EXPECT_NEAR(posture.q[7], 2.0 / 3.0 * posture.q[6], 1e-15);
  EXPECT_NEAR(posture.q[11], 2.0 / 3.0 * posture.q[10], 1e-15);
  EXPECT_EQ(posture.q[3], DefaultThumbIpAngle());
}

TEST(InverseKinematics, RecoversRandomReachableTargets) {
  // Targets made by forward kinematics of random in-limit postures that obey the rules.
  const HandModel hand = DefaultHandModel();
  const RigidTransform X_OP = DefaultPalmPose();
  std::mt19937 rng(17);
  int solved = 0;
  for (int trial = 0; trial < 60; ++trial) {
    for (Finger f : kAllFingers) {
      const FingerModel& model = hand.finger(f);
      Vector4 q;
      for (int j = 0; j < 3; ++j) {
        std::uniform_real_distribution<double> d(model.limits[j].lower_rad,
                                                 model.limits[j].upper_rad);
        q[j] = d(rng);
      }
      q[3] = f == Finger::kThumb ? 20.0 * kDeg : hand.dip_pip_ratio * q[2];
      const Vector3 target = ComputeFingerKinematics(model, X_OP, q).X_OT.translation();
      const Vector4 solution = SolveFingerInverseKinematics(hand, f, X_OP, target, 20.0 * kDeg);
      const Vector3 reached = ComputeFingerKinematics(model, X_OP, solution).X_OT.translation();
      EXPECT_LT((reached - target).norm(), 1e-9) << FingerName(f) << " trial " << trial;
      for (int j = 0; j < 4; ++j) EXPECT_TRUE(model.limits[j].Contains(solution[j]));
      ++solved;
    }
  }
  EXPECT_EQ(solved, 180);
}

TEST(InverseKinematics, UnreachableContactNamesTheFingerAndTheMissDistance) {
  const HandModel hand = DefaultHandModel();
  TripodContacts contacts = ExampleContacts();
  contacts[2].p_OC = Vector3(0.0, 0.5, 0.0);  // half a metre beyond the middle fingertip
  try {
    SolveHandInverseKinematics(hand, DefaultPalmPose(), contacts, DefaultThumbIpAngle());
    FAIL() << "expected UnreachableContactError";
  } catch (const UnreachableContactError& e) {
    EXPECT_EQ(e.finger(), Finger::kMiddle);
    EXPECT_EQ(e.field(), "contacts[2]");
    // The middle finger is ~0.18 m long from the wrist; the target is ~0.6 m from the wrist.
    EXPECT_GT(e.miss_distance_m(), 0.35);
    EXPECT_LT(e.miss_distance_m(), 0.5);
    EXPECT_NE(std::string(e.what()).find("middle cannot reach"), std::string::npos) << e.what();
  }
}

// The error says which way to move the palm: shifted by palm_shift_O (as long as the miss), the
// palm brings the finger onto the contact it could not reach.
TEST(InverseKinematics, ThePalmShiftAnUnreachableContactSuggestsReachesIt) {
  const HandModel hand = DefaultHandModel();
  for (const Vector3& offset :
       {Vector3(0.0, 0.04, 0.0), Vector3(0.03, 0.0, -0.02), Vector3(0.0, -0.02, 0.05)}) {
    const Vector3 target = ExampleContacts()[1].p_OC + offset;
    try {
      SolveFingerInverseKinematics(hand, Finger::kIndex, DefaultPalmPose(), target, 0.0);
      ADD_FAILURE() << "reachable at offset " << offset.transpose();
      continue;
    } catch (const UnreachableContactError& e) {
      ASSERT_TRUE(e.palm_shift_O().has_value());
      EXPECT_NEAR(e.palm_shift_O()->norm(), e.miss_distance_m(), 1e-15);
      EXPECT_NE(std::string(e.what()).find("; move the palm by ("), std::string::npos) << e.what();
      RigidTransform shifted = DefaultPalmPose();
      shifted.translation() += *e.palm_shift_O();
      const Vector4 q = SolveFingerInverseKinematics(hand, Finger::kIndex, shifted, target, 0.0);
      EXPECT_LT(
          (ComputeFingerKinematics(hand.finger(Finger::kIndex), shifted, q).X_OT.translation() -
           target)
              .norm(),
          1e-9);
    }
  }
}

TEST(InverseKinematics, ContactReachableOnlyOutsideTheLimitsIsUnreachable) {
  // A target made with 60 deg of MCP abduction, beyond the 25 deg limit.
  const HandModel hand = DefaultHandModel();
  const Vector4 q(60.0 * kDeg, 30.0 * kDeg, 40.0 * kDeg, 2.0 / 3.0 * 40.0 * kDeg);
  const Vector3 target =
      ComputeFingerKinematics(hand.finger(Finger::kIndex), DefaultPalmPose(), q).X_OT.translation();
  EXPECT_THROW(SolveFingerInverseKinematics(hand, Finger::kIndex, DefaultPalmPose(), target, 0.0),
               UnreachableContactError);
  HandModel unlimited = hand;
  unlimited.fingers[1].limits[0] = {-std::numbers::pi / 2, std::numbers::pi / 2};
  const Vector4 solution =
      SolveFingerInverseKinematics(unlimited, Finger::kIndex, DefaultPalmPose(), target, 0.0);
  EXPECT_LT((ComputeFingerKinematics(unlimited.finger(Finger::kIndex), DefaultPalmPose(), solution)
                 .X_OT.translation() -
             target)
                .norm(),
            1e-9);
}

TEST(InverseKinematics, ThumbIpOutsideItsLimitIsAnError) {
  const HandModel hand = DefaultHandModel();
  try {
    SolveHandInverseKinematics(hand, DefaultPalmPose(), ExampleContacts(), 3.0);
    FAIL();
  } catch (const GraspError& e) {
    EXPECT_EQ(e.field(), "thumb_ip_angle");
  }
}

}  // namespace
}  // namespace grasp::core
