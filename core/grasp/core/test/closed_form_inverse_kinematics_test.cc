#include "grasp/core/hand/closed_form_inverse_kinematics.h"

#include <gtest/gtest.h>

#include <numbers>
#include <optional>
#include <random>
#include <string>

#include "grasp/core/hand/default_hand.h"
#include "grasp/core/hand/inverse_kinematics.h"

namespace grasp::core {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// SolveFingerInverseKinematics without the closed form: its damped least squares alone.
InverseKinematicsOptions DampedLeastSquaresOnly() {
  InverseKinematicsOptions options;
  options.closed_form = false;
  return options;
}

// The damped least squares, or nothing where it throws.
std::optional<Vector4> DampedLeastSquares(const HandModel& hand, Finger finger,
                                          const RigidTransform& X_OP, const Vector3& p_OC,
                                          double thumb_ip_rad) {
  try {
    return SolveFingerInverseKinematics(hand, finger, X_OP, p_OC, thumb_ip_rad,
                                        DampedLeastSquaresOnly());
  } catch (const UnreachableContactError&) {
    return std::nullopt;
  }
}

// SolveFingerInverseKinematics as it runs by default: the closed form, then damped least squares.
Vector4 Solve(const HandModel& hand, Finger finger, const RigidTransform& X_OP, const Vector3& p_OC,
              double thumb_ip_rad) {
  return SolveFingerInverseKinematics(hand, finger, X_OP, p_OC, thumb_ip_rad);
}

double FingertipMiss(const HandModel& hand, Finger finger, const RigidTransform& X_OP,
                     const Vector4& q, const Vector3& p_OC) {
  return (ComputeFingerKinematics(hand.finger(finger), X_OP, q).X_OT.translation() - p_OC).norm();
}

void ExpectPostureRules(const HandModel& hand, Finger finger, const Vector4& q,
                        double thumb_ip_rad) {
  for (int j = 0; j < kJointsPerFinger; ++j) {
    EXPECT_TRUE(hand.finger(finger).limits[j].Contains(q[j]))
        << FingerName(finger) << " joint " << j + 1 << " = " << q[j];
  }
  if (finger == Finger::kThumb) {
    EXPECT_EQ(q[3], thumb_ip_rad);
  } else {
    EXPECT_EQ(q[3], hand.dip_pip_ratio * q[2]);
  }
}

// Fingertips of random postures within the limits that obey the rules, with random palm poses and
// thumb IP angles: reachable by construction.
struct ReachableTarget {
  Finger finger;
  RigidTransform X_OP;
  Vector3 p_OC;
  double thumb_ip_rad;
};

std::vector<ReachableTarget> ReachableTargets(const HandModel& hand, int hands, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<ReachableTarget> targets;
  for (int i = 0; i < hands; ++i) {
    RigidTransform X_OP = DefaultPalmPose();
    const Vector3 axis = Vector3(gauss(rng), gauss(rng), gauss(rng)).normalized();
    X_OP.linear() = Eigen::AngleAxisd(0.3 * gauss(rng), axis).toRotationMatrix() * X_OP.linear();
    X_OP.translation() += 0.01 * Vector3(gauss(rng), gauss(rng), gauss(rng));
    const JointLimit& ip = hand.finger(Finger::kThumb).limits[3];
    const double thumb_ip = ip.lower_rad + unit(rng) * (ip.upper_rad - ip.lower_rad);
    for (Finger f : kAllFingers) {
      const FingerModel& model = hand.finger(f);
      Vector4 q;
      for (int j = 0; j < 3; ++j) {
        const JointLimit& l = model.limits[j];
        q[j] = l.lower_rad + unit(rng) * (l.upper_rad - l.lower_rad);
      }
      if (f == Finger::kThumb) {
        q[3] = thumb_ip;
      } else {
        q[2] = std::min(q[2], model.limits[3].upper_rad / hand.dip_pip_ratio);
        q[3] = hand.dip_pip_ratio * q[2];
      }
      targets.push_back(
          {f, X_OP, ComputeFingerKinematics(model, X_OP, q).X_OT.translation(), thumb_ip});
    }
  }
  return targets;
}

// The acceptance check of issue #20 item 1: on 2,000 layouts jittered by +-12 mm around the example
// (as in docs/performance.md), the closed form gives today's posture wherever both succeed, and
// with the fallback no contact today reaches is lost.
TEST(ClosedFormInverseKinematics, SamePosturesAsDampedLeastSquaresOnJitteredLayouts) {
  const HandModel hand = DefaultHandModel();
  const RigidTransform X_OP = DefaultPalmPose();
  const TripodContacts example = ExampleContacts();
  std::mt19937 rng(2020);
  std::uniform_real_distribution<double> jitter(-0.012, 0.012);
  int today_solved = 0, closed_form_solved = 0, both = 0;
  for (int layout = 0; layout < 2000; ++layout) {
    for (Finger f : kAllFingers) {
      Vector3 p_OC = example[FingerIndex(f)].p_OC;
      for (int k = 0; k < 3; ++k) p_OC[k] += jitter(rng);
      const std::optional<Vector4> today =
          DampedLeastSquares(hand, f, X_OP, p_OC, DefaultThumbIpAngle());
      const std::optional<Vector4> closed =
          SolveFingerInverseKinematicsClosedForm(hand, f, X_OP, p_OC, DefaultThumbIpAngle());
      today_solved += today.has_value();
      closed_form_solved += closed.has_value();
      if (closed) {
        EXPECT_LE(FingertipMiss(hand, f, X_OP, *closed, p_OC), 1e-12);
        ExpectPostureRules(hand, f, *closed, DefaultThumbIpAngle());
      }
      if (today && closed) {
        ++both;
        EXPECT_LE((*today - *closed).cwiseAbs().maxCoeff(), 1e-9)
            << FingerName(f) << " layout " << layout << "\n today " << today->transpose()
            << "\n closed form " << closed->transpose();
      }
      if (today) {
        const Vector4 fast = Solve(hand, f, X_OP, p_OC, DefaultThumbIpAngle());
        EXPECT_LE((*today - fast).cwiseAbs().maxCoeff(), 1e-9) << FingerName(f) << " " << layout;
      } else {
        EXPECT_THROW(Solve(hand, f, X_OP, p_OC, DefaultThumbIpAngle()), UnreachableContactError);
      }
    }
  }
  // The closed form is the fast path for nearly every reachable contact, not just a correct
  // fallback: 99.8% of them when this was written (the rest are ill-conditioned).
  EXPECT_GT(today_solved, 4000);
  EXPECT_GE(both, 0.98 * today_solved);
  EXPECT_EQ(both,
            closed_form_solved);  // no contact the closed form reaches is out of today's reach
}

TEST(ClosedFormInverseKinematics, PutsTheFingertipOnReachableContactsWithinTheLimits) {
  const HandModel hand = DefaultHandModel();
  int solved = 0, total = 0;
  for (const ReachableTarget& t : ReachableTargets(hand, 500, 7)) {
    ++total;
    const ClosedFormInverseKinematicsResult result =
        SolveFingerInverseKinematicsClosedFormWithStatus(hand, t.finger, t.X_OP, t.p_OC,
                                                         t.thumb_ip_rad);
    // Every target is reachable: the closed form never says otherwise.
    EXPECT_NE(result.status, ClosedFormStatus::kNoSolution) << FingerName(t.finger);
    EXPECT_NE(result.status, ClosedFormStatus::kNotApplicable);
    EXPECT_NE(result.status, ClosedFormStatus::kMissedTolerance);
    if (result.status != ClosedFormStatus::kSolved) continue;
    ++solved;
    EXPECT_LE(FingertipMiss(hand, t.finger, t.X_OP, result.q, t.p_OC), 1e-12);
    ExpectPostureRules(hand, t.finger, result.q, t.thumb_ip_rad);
    const std::optional<Vector4> today =
        DampedLeastSquares(hand, t.finger, t.X_OP, t.p_OC, t.thumb_ip_rad);
    if (today) {
      EXPECT_LE((*today - result.q).cwiseAbs().maxCoeff(), 1e-9) << FingerName(t.finger);
    }
  }
  // The rest (about 16%, most of them thumbs) have two postures within the limits or are
  // ill-conditioned: those are left to damped least squares.
  EXPECT_GT(solved, 0.8 * total);
}

// The one behaviour the closed form changes: reachable contacts (postures within the limits by
// construction) where none of the damped least squares' 27 starts converges, thumbs near their
// +-90 deg limits, were reported unreachable; the closed form solves them. About 2 in 1,000 random
// postures when this was written.
TEST(ClosedFormInverseKinematics, SolvesReachableContactsTheDampedLeastSquaresMissed) {
  const HandModel hand = DefaultHandModel();
  int missed = 0;
  for (const ReachableTarget& t : ReachableTargets(hand, 2000, 29)) {
    if (DampedLeastSquares(hand, t.finger, t.X_OP, t.p_OC, t.thumb_ip_rad)) continue;
    if (!SolveFingerInverseKinematicsClosedForm(hand, t.finger, t.X_OP, t.p_OC, t.thumb_ip_rad))
      continue;
    ++missed;
    const Vector4 q = Solve(hand, t.finger, t.X_OP, t.p_OC, t.thumb_ip_rad);
    EXPECT_LE(FingertipMiss(hand, t.finger, t.X_OP, q, t.p_OC), 1e-12);
    ExpectPostureRules(hand, t.finger, q, t.thumb_ip_rad);
  }
  EXPECT_GT(missed, 0) << "no reachable contact the damped least squares missed: nothing tested";
}

// Offsets the closed form handles: twists other than 90 deg, d and theta offsets, an out-of-plane
// offset of the planar chain, a base pose and another ratio.
TEST(ClosedFormInverseKinematics, HandlesGeneralOffsetsLikeDampedLeastSquares) {
  HandModel hand = DefaultHandModel();
  hand.dip_pip_ratio = 0.8;
  for (Finger f : {Finger::kIndex, Finger::kMiddle}) {
    FingerModel& m = hand.fingers[FingerIndex(f)];
    m.X_PB.translation() = Vector3(0.001, 0.002, -0.003);
    m.X_PB.linear() = Eigen::AngleAxisd(0.1, Vector3::UnitX()).toRotationMatrix();
    m.joint_rows[0] = DhRow{0.004, -70.0 * kDeg, 0.002, 3.0 * kDeg};
    m.joint_rows[1].d_m = 0.003;
    m.joint_rows[1].theta_rad = -5.0 * kDeg;
    m.joint_rows[2].theta_rad = 4.0 * kDeg;
    m.joint_rows[3] = DhRow{m.joint_rows[3].a_m, 0.3, -0.001, 2.0 * kDeg};
  }
  FingerModel& thumb = hand.fingers[FingerIndex(Finger::kThumb)];
  thumb.joint_rows[0] = DhRow{0.0, 80.0 * kDeg, 0.003, 10.0 * kDeg};
  thumb.joint_rows[1] = DhRow{thumb.joint_rows[1].a_m, 85.0 * kDeg, 0.002, -4.0 * kDeg};
  thumb.joint_rows[2] = DhRow{thumb.joint_rows[2].a_m, 0.1, -0.002, 6.0 * kDeg};
  thumb.joint_rows[3].d_m = 0.001;
  int solved = 0, compared = 0, total = 0;
  for (const ReachableTarget& t : ReachableTargets(hand, 300, 11)) {
    ++total;
    const std::optional<Vector4> closed =
        SolveFingerInverseKinematicsClosedForm(hand, t.finger, t.X_OP, t.p_OC, t.thumb_ip_rad);
    if (!closed) continue;
    ++solved;
    EXPECT_LE(FingertipMiss(hand, t.finger, t.X_OP, *closed, t.p_OC), 1e-12);
    ExpectPostureRules(hand, t.finger, *closed, t.thumb_ip_rad);
    if (const std::optional<Vector4> today =
            DampedLeastSquares(hand, t.finger, t.X_OP, t.p_OC, t.thumb_ip_rad)) {
      ++compared;
      EXPECT_LE((*today - *closed).cwiseAbs().maxCoeff(), 1e-9) << FingerName(t.finger);
    }
  }
  EXPECT_GT(solved, 0.75 * total);
  EXPECT_GT(compared, 0.95 * solved);
}

TEST(ClosedFormInverseKinematics, ANotApplicableHandFallsBackToDampedLeastSquares) {
  HandModel hand = DefaultHandModel();
  hand.fingers[FingerIndex(Finger::kThumb)].joint_rows[0].a_m = 0.005;      // axes 1, 2 do not meet
  hand.fingers[FingerIndex(Finger::kIndex)].joint_rows[1].alpha_rad = 0.2;  // not planar
  const RigidTransform X_OP = DefaultPalmPose();
  const TripodContacts contacts = ExampleContacts();
  for (Finger f : {Finger::kThumb, Finger::kIndex}) {
    const Vector3& p_OC = contacts[FingerIndex(f)].p_OC;
    const ClosedFormInverseKinematicsResult result =
        SolveFingerInverseKinematicsClosedFormWithStatus(hand, f, X_OP, p_OC,
                                                         DefaultThumbIpAngle());
    EXPECT_EQ(result.status, ClosedFormStatus::kNotApplicable) << FingerName(f);
    EXPECT_FALSE(
        SolveFingerInverseKinematicsClosedForm(hand, f, X_OP, p_OC, DefaultThumbIpAngle()));
    // The fallback is today's solver itself: the same posture to the last bit.
    EXPECT_EQ(Solve(hand, f, X_OP, p_OC, DefaultThumbIpAngle()),
              SolveFingerInverseKinematics(hand, f, X_OP, p_OC, DefaultThumbIpAngle(),
                                           DampedLeastSquaresOnly()));
  }
  // The middle finger still has the default structure.
  EXPECT_TRUE(SolveFingerInverseKinematicsClosedForm(hand, Finger::kMiddle, X_OP, contacts[2].p_OC,
                                                     DefaultThumbIpAngle()));
  const HandPosture fast = SolveHandInverseKinematics(hand, X_OP, contacts, DefaultThumbIpAngle());
  const HandPosture today = SolveHandInverseKinematics(hand, X_OP, contacts, DefaultThumbIpAngle(),
                                                       DampedLeastSquaresOnly());
  EXPECT_LE((fast.q - today.q).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(ClosedFormInverseKinematics, AnUnreachableContactGivesNoPostureAndTheFallbackReportsIt) {
  const HandModel hand = DefaultHandModel();
  const RigidTransform X_OP = DefaultPalmPose();
  const Vector3 far(0.0, 0.5, 0.0);  // half a metre beyond the fingertips
  for (Finger f : kAllFingers) {
    const ClosedFormInverseKinematicsResult result =
        SolveFingerInverseKinematicsClosedFormWithStatus(hand, f, X_OP, far, DefaultThumbIpAngle());
    EXPECT_EQ(result.status, ClosedFormStatus::kNoSolution) << FingerName(f);
    EXPECT_FALSE(SolveFingerInverseKinematicsClosedForm(hand, f, X_OP, far, DefaultThumbIpAngle()));
    try {
      Solve(hand, f, X_OP, far, DefaultThumbIpAngle());
      ADD_FAILURE() << "expected UnreachableContactError";
    } catch (const UnreachableContactError& e) {
      EXPECT_EQ(e.finger(), f);
      EXPECT_GT(e.miss_distance_m(), 0.3);
      EXPECT_NE(std::string(e.what()).find(std::string(FingerName(f)) + " cannot reach"),
                std::string::npos)
          << e.what();
    }
  }
  // Reachable only with 60 deg of MCP abduction, beyond the 25 deg limit.
  const Vector4 q(60.0 * kDeg, 30.0 * kDeg, 40.0 * kDeg, 2.0 / 3.0 * 40.0 * kDeg);
  const Vector3 target =
      ComputeFingerKinematics(hand.finger(Finger::kIndex), X_OP, q).X_OT.translation();
  EXPECT_EQ(
      SolveFingerInverseKinematicsClosedFormWithStatus(hand, Finger::kIndex, X_OP, target, 0.0)
          .status,
      ClosedFormStatus::kNoSolution);
  EXPECT_THROW(Solve(hand, Finger::kIndex, X_OP, target, 0.0), UnreachableContactError);
}

TEST(ClosedFormInverseKinematics, TwoPosturesWithinTheLimitsAreLeftToDampedLeastSquares) {
  // Thumb MCP nearly straight: the mirrored (elbow-down) MCP angle is inside its -30..90 deg range
  // too, so the closed form cannot tell which one today's solver picks.
  const HandModel hand = DefaultHandModel();
  const RigidTransform X_OP = DefaultPalmPose();
  const Vector4 q(0.2, 0.3, -0.05, DefaultThumbIpAngle());
  const Vector3 target =
      ComputeFingerKinematics(hand.finger(Finger::kThumb), X_OP, q).X_OT.translation();
  EXPECT_EQ(SolveFingerInverseKinematicsClosedFormWithStatus(hand, Finger::kThumb, X_OP, target,
                                                             DefaultThumbIpAngle())
                .status,
            ClosedFormStatus::kSeveralSolutions);
  EXPECT_EQ(Solve(hand, Finger::kThumb, X_OP, target, DefaultThumbIpAngle()),
            SolveFingerInverseKinematics(hand, Finger::kThumb, X_OP, target, DefaultThumbIpAngle(),
                                         DampedLeastSquaresOnly()));
}

TEST(ClosedFormInverseKinematics, ThumbIpOutsideItsLimitIsLeftToTheErrorOfDampedLeastSquares) {
  const HandModel hand = DefaultHandModel();
  const Vector3& p_OC = ExampleContacts()[0].p_OC;
  EXPECT_FALSE(
      SolveFingerInverseKinematicsClosedForm(hand, Finger::kThumb, DefaultPalmPose(), p_OC, 3.0));
  try {
    Solve(hand, Finger::kThumb, DefaultPalmPose(), p_OC, 3.0);
    FAIL();
  } catch (const GraspError& e) {
    EXPECT_EQ(e.field(), "thumb_ip_angle");
  }
}

TEST(ClosedFormInverseKinematics, TheExampleHandIsTodaysPosture) {
  const HandModel hand = DefaultHandModel();
  const TripodContacts contacts = ExampleContacts();
  for (Finger f : kAllFingers) {
    EXPECT_TRUE(SolveFingerInverseKinematicsClosedForm(
        hand, f, DefaultPalmPose(), contacts[FingerIndex(f)].p_OC, DefaultThumbIpAngle()))
        << FingerName(f);
  }
  const HandPosture fast =
      SolveHandInverseKinematics(hand, DefaultPalmPose(), contacts, DefaultThumbIpAngle());
  const HandPosture today = SolveHandInverseKinematics(
      hand, DefaultPalmPose(), contacts, DefaultThumbIpAngle(), DampedLeastSquaresOnly());
  EXPECT_LE((fast.q - today.q).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_TRUE(fast.X_OP.isApprox(today.X_OP));
}

}  // namespace
}  // namespace grasp::core
