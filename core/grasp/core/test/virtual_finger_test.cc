#include "grasp/core/models/virtual_finger.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>

#include "grasp/core/analysis/contact_constraints.h"
#include "grasp/core/analysis/force_focus.h"
#include "grasp/core/grasp_error.h"
#include "grasp/core/models/predict_grasp.h"
#include "grasp/core/statics/external_wrench.h"
#include "grasp/core/statics/grasp_matrix.h"
#include "grasp/core/test/test_grasps.h"

namespace grasp::core {
namespace {

double AngleBetween(const Vector3& a, const Vector3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// The example layout with the index and middle surfaces turned by `turn_rad` about the vertical,
// mirror-symmetrically (positive: their normals more parallel to each other, like condition A).
TripodContacts TurnedFingerSurfaces(double turn_rad) {
  TripodContacts contacts = ExampleContacts();
  for (int i : {1, 2}) {
    const double sign = i == 1 ? 1.0 : -1.0;
    contacts[i].n_O = Eigen::AngleAxisd(sign * turn_rad, Vector3::UnitZ()) * contacts[i].n_O;
  }
  return contacts;
}

MinTorqueProblem ProblemFor(const TripodContacts& contacts, const Wrench& w = Wrench::Zero()) {
  // J and K do not enter the virtual-finger model.
  return MakeMinTorqueProblem(contacts, HandJacobian::Identity(), JointWeights::Ones(), w);
}

TEST(InternalForcesWithFocus, AreInternalMeetAtTheFocusAndSumToTheGripForce) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> coord(-0.05, 0.05);
  for (int trial = 0; trial < 50; ++trial) {
    const TripodContacts contacts = test::RandomContacts(rng);
    const Vector3 F = (contacts[0].p_OC + contacts[1].p_OC + contacts[2].p_OC) / 3.0 +
                      coord(rng) * (contacts[1].p_OC - contacts[0].p_OC) +
                      coord(rng) * (contacts[2].p_OC - contacts[0].p_OC);
    const ContactForces h = InternalForcesWithFocus(contacts, F, 7.0);
    ASSERT_FALSE(h.isZero(0.0));
    EXPECT_LT((ComputeGraspMatrix(contacts) * h).norm(), 1e-9) << "not internal";
    double grip = 0.0;
    for (int i = 0; i < 3; ++i) grip += h.segment<3>(3 * i).norm();
    EXPECT_NEAR(grip, 7.0, 1e-9);
    const ForceFocus focus = ComputeForceFocus(contacts, h);
    ASSERT_TRUE(focus.defined);
    EXPECT_LT(focus.residual_m, 1e-9);
    EXPECT_LT((focus.p_OF - F).norm(), 1e-9);  // F is in the plane of the contacts
    EXPECT_GT(h.segment<3>(0).dot(F - contacts[0].p_OC), 0.0)
        << "the thumb's force points towards F";
  }
}

TEST(VirtualFinger, TheThumbForcePointsAtTheVirtualFinger) {
  for (double turn : {-0.3, 0.0, 0.3, 0.6}) {
    const TripodContacts contacts = TurnedFingerSurfaces(turn);
    const VirtualFingerSolution s = SolveVirtualFinger(contacts, ProblemFor(contacts), 5.0);
    const MinTorqueProblem problem = ProblemFor(contacts);
    const ContactForces t = problem.t_v + problem.E * s.y;
    const Vector3 V = 0.5 * (contacts[1].p_OC + contacts[2].p_OC);
    EXPECT_LT(AngleBetween(t.segment<3>(0), V - contacts[0].p_OC), 1e-9) << "turn " << turn;
  }
}

// The smallest friction angle margin of t, or -10 when a force is zero (no margin).
double SmallestMargin(const TripodContacts& contacts, const ContactForces& t) {
  double margin = 10.0;
  for (int i = 0; i < 3; ++i) {
    const std::optional<double> m =
        EvaluateContactConstraints(contacts[i], t.segment<3>(3 * i)).friction_angle_margin_rad;
    if (!m) return -10.0;
    margin = std::min(margin, *m);
  }
  return margin;
}

// Independently of InternalForcesOnThumbLine: the internal forces with the focus at s on the line
// (the general focus construction, turned so that the thumb presses towards V), or at infinity
// (s infinite: thumb g/2 along the line, index and middle g/4 each against it, from the balance of
// forces and moments of parallel forces with V midway between the fingers).
ContactForces ThumbLineForcesByHand(const TripodContacts& contacts, double s, double grip_force_n) {
  const Vector3 p_T = contacts[0].p_OC, V = 0.5 * (contacts[1].p_OC + contacts[2].p_OC);
  if (std::isinf(s)) {
    const Vector3 d = (V - p_T).normalized();
    ContactForces h;
    h << 0.5 * grip_force_n * d, -0.25 * grip_force_n * d, -0.25 * grip_force_n * d;
    return h;
  }
  return (s < 0.0 ? -1.0 : 1.0) *
         InternalForcesWithFocus(contacts, p_T + s * (V - p_T), grip_force_n);
}

TEST(InternalForcesOnThumbLine, AgreeWithTheFocusConstructionOnTheWholeLineAndAtInfinity) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> angle(-1.5, 1.5);
  for (int trial = 0; trial < 40; ++trial) {
    const TripodContacts contacts = test::RandomContacts(rng);
    const Vector3 p_T = contacts[0].p_OC, V = 0.5 * (contacts[1].p_OC + contacts[2].p_OC);
    const double u = angle(rng);
    const ContactForces h = InternalForcesOnThumbLine(contacts, u, 3.0);
    EXPECT_LT((h - ThumbLineForcesByHand(contacts, std::tan(u), 3.0)).norm(), 1e-9) << "u " << u;
    EXPECT_GT(h.segment<3>(0).dot(V - p_T), 0.0) << "the thumb presses towards V";
    // At infinity (both ends of the line) and pi-periodic.
    const ContactForces parallel =
        ThumbLineForcesByHand(contacts, std::numeric_limits<double>::infinity(), 3.0);
    EXPECT_LT((InternalForcesOnThumbLine(contacts, std::numbers::pi / 2, 3.0) - parallel).norm(),
              1e-9);
    EXPECT_LT((InternalForcesOnThumbLine(contacts, -std::numbers::pi / 2, 3.0) - parallel).norm(),
              1e-9);
    EXPECT_LT((InternalForcesOnThumbLine(contacts, u + std::numbers::pi, 3.0) - h).norm(), 1e-9);
    // At the thumb (s = 0) too: internal, of the grip force, continuous.
    const ContactForces at_thumb = InternalForcesOnThumbLine(contacts, 0.0, 3.0);
    EXPECT_LT((ComputeGraspMatrix(contacts) * at_thumb).norm(), 1e-12);
    double grip = 0.0;
    for (int i = 0; i < 3; ++i) grip += at_thumb.segment<3>(3 * i).norm();
    EXPECT_NEAR(grip, 3.0, 1e-12);
    EXPECT_LT((InternalForcesOnThumbLine(contacts, 1e-7, 3.0) - at_thumb).norm(), 1e-5);
    EXPECT_LT((InternalForcesOnThumbLine(contacts, -1e-7, 3.0) - at_thumb).norm(), 1e-5);
    // At V (s = 1) the thumb's force would vanish: none.
    EXPECT_TRUE(InternalForcesOnThumbLine(contacts, std::numbers::pi / 4, 3.0).isZero(0.0));
  }
}

TEST(VirtualFinger, TheFocusIsTheMostStableOnTheWholeLineByDenseSampling) {
  std::mt19937 rng(5);
  int behind_the_thumb = 0, beyond_four = 0;
  for (int trial = 0; trial < 8; ++trial) {
    const TripodContacts contacts =
        trial < 6 ? TurnedFingerSurfaces(-0.5 + 0.2 * trial) : test::RandomContacts(rng);
    const MinTorqueProblem problem =
        ProblemFor(contacts, trial % 2 ? GravityWrench(2.0) : Wrench::Zero());
    const VirtualFingerSolution s = SolveVirtualFinger(contacts, problem, 6.0);
    // The whole line by s = tan(u), u in (-pi/2, pi/2], off the solver's grid, and infinity.
    double densest =
        SmallestMargin(contacts, problem.t_v + ThumbLineForcesByHand(contacts, INFINITY, 6.0));
    constexpr int kSamples = 60000;
    for (int k = 0; k < kSamples; ++k) {
      const double u = -std::numbers::pi / 2 + std::numbers::pi * (k + 0.37) / kSamples;
      const ContactForces h = ThumbLineForcesByHand(contacts, std::tan(u), 6.0);
      if (h.isZero(0.0)) continue;
      densest = std::max(densest, SmallestMargin(contacts, problem.t_v + h));
    }
    EXPECT_GE(s.min_margin_rad, densest - 1e-9) << "trial " << trial;
    // The reported margin is the margin of the forces it returns, and s is where they meet.
    const ContactForces t = problem.t_v + problem.E * s.y;
    EXPECT_NEAR(SmallestMargin(contacts, t), s.min_margin_rad, 1e-12)
        << "trial " << trial << " u " << s.u_rad;
    ASSERT_EQ(s.s.has_value(), s.p_OF.has_value());
    if (s.s) {
      // (The construction by hand loses accuracy as 1 / |1 - s| near V, where the thumb's force
      // vanishes.)
      EXPECT_LT((problem.E * s.y - ThumbLineForcesByHand(contacts, *s.s, 6.0)).norm(),
                1e-9 * (1.0 + 1e-6 / std::abs(1.0 - *s.s)));
      behind_the_thumb += *s.s < 0.0;
      beyond_four += *s.s > 4.0 ? 1 : 0;
    }
  }
  EXPECT_GT(behind_the_thumb, 0) << "the old search domain (0, 4] would have sufficed ("
                                 << beyond_four << " beyond 4)";
}

// Index and middle surfaces tilted 10 deg towards each other from facing the thumb, mu 1, no
// load (issue 22): their normals meet on the thumb's line behind the thumb, at s = -1.165, where
// every force lies along its normal: margin atan(1).
TEST(VirtualFinger, FindsTheFocusBehindTheThumbWhereEveryForceIsNormal) {
  TripodContacts contacts = ExampleContacts();
  const double tilt = 10.0 * std::numbers::pi / 180.0;
  contacts[0].n_O = Vector3::UnitY();
  contacts[1].n_O = Vector3(std::sin(tilt), -std::cos(tilt), 0.0);
  contacts[2].n_O = Vector3(-std::sin(tilt), -std::cos(tilt), 0.0);
  for (Contact& c : contacts) c.friction_coefficient = 1.0;
  const VirtualFingerSolution s = SolveVirtualFinger(contacts, ProblemFor(contacts), 5.0);
  // Where the index normal's line meets the thumb's line x = 0, in mm: y = 20 - 21 / tan(10 deg).
  const double y_meet_mm = 20.0 - 21.0 / std::tan(tilt);
  const double s_expected = (y_meet_mm + 35.0) / 55.0;
  EXPECT_NEAR(s_expected, -1.165, 5e-4);
  EXPECT_NEAR(s.min_margin_rad, std::numbers::pi / 4, 1e-9);
  ASSERT_TRUE(s.s.has_value());
  EXPECT_NEAR(*s.s, s_expected, 1e-6);
}

// Every surface facing along the thumb's line: only parallel forces lie along every normal.
TEST(VirtualFinger, ReportsParallelForcesWhenTheFocusIsAtInfinity) {
  TripodContacts contacts = ExampleContacts();
  contacts[0].n_O = Vector3::UnitY();
  contacts[1].n_O = -Vector3::UnitY();
  contacts[2].n_O = -Vector3::UnitY();
  const VirtualFingerSolution s = SolveVirtualFinger(contacts, ProblemFor(contacts), 5.0);
  EXPECT_FALSE(s.s.has_value());
  EXPECT_FALSE(s.p_OF.has_value());
  EXPECT_NEAR(s.u_rad, std::numbers::pi / 2, 1e-15);
  EXPECT_NEAR(s.min_margin_rad, std::atan(contacts[0].friction_coefficient), 1e-12);
  GraspCondition condition;
  condition.contacts = contacts;
  condition.model = GraspModel::kVirtualFinger;
  condition.grip_force_n = 5.0;
  EXPECT_NE(PredictGrasp(condition).solution.solver_message.find("parallel"), std::string::npos);
}

TEST(VirtualFinger, SeesTheSurfaceOrientationsWhereMinimumTorqueDoesNot) {
  // Turning the finger surfaces turns the finger forces (towards their normals), not the thumb's.
  const TripodContacts facing = TurnedFingerSurfaces(0.0), parallel = TurnedFingerSurfaces(0.5);
  const VirtualFingerSolution a = SolveVirtualFinger(facing, ProblemFor(facing), 5.0);
  const VirtualFingerSolution b = SolveVirtualFinger(parallel, ProblemFor(parallel), 5.0);
  const ContactForces ta = ProblemFor(facing).E * a.y, tb = ProblemFor(parallel).E * b.y;
  EXPECT_LT(AngleBetween(ta.segment<3>(0), tb.segment<3>(0)), 1e-9);
  EXPECT_GT(AngleBetween(ta.segment<3>(3), tb.segment<3>(3)), 0.05);
  EXPECT_NE(a.u_rad, b.u_rad);
  // Mirror-symmetric layout, mirror-symmetric forces.
  EXPECT_NEAR(tb[3], -tb[6], 1e-9);
  EXPECT_NEAR(tb[4], tb[7], 1e-9);
}

TEST(VirtualFinger, WithoutLoadTheForcesScaleWithTheGripForce) {
  const TripodContacts contacts = TurnedFingerSurfaces(0.2);
  const VirtualFingerSolution a = SolveVirtualFinger(contacts, ProblemFor(contacts), 2.0);
  const VirtualFingerSolution b = SolveVirtualFinger(contacts, ProblemFor(contacts), 8.0);
  EXPECT_NEAR(a.u_rad, b.u_rad, 1e-9);
  EXPECT_LT((4.0 * a.y - b.y).norm(), 1e-9);
}

TEST(VirtualFinger, IsAModelOfPredictGraspThatNeedsAGripForce) {
  GraspCondition condition;
  condition.model = GraspModel::kVirtualFinger;
  try {
    (void)PredictGrasp(condition);
    FAIL() << "no grip force accepted";
  } catch (const GraspError& e) {
    EXPECT_EQ(e.field(), "grip_force");
  }
  condition.grip_force_n = 5.0;
  condition.w_ext = GravityWrench(2.0);
  const Prediction p = PredictGrasp(condition);
  EXPECT_LT((ComputeGraspMatrix(condition.contacts) * p.solution.forces + condition.w_ext).norm(),
            1e-9);
  EXPECT_NEAR(p.solution.grip_force_n, 5.0, 1e-9);
  EXPECT_NE(p.solution.solver_message.find("virtual finger"), std::string::npos);
  EXPECT_LT((p.solution.joint_torques - p.J.transpose() * p.solution.forces).norm(), 1e-12);
  EXPECT_THROW((void)SolveVirtualFinger(condition.contacts, ProblemFor(condition.contacts), 0.0),
               GraspError);
}

}  // namespace
}  // namespace grasp::core
