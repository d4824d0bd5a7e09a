#include "grasp/core/virtual_finger.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "grasp/core/contact_constraints.h"
#include "grasp/core/external_wrench.h"
#include "grasp/core/force_focus.h"
#include "grasp/core/grasp_error.h"
#include "grasp/core/grasp_matrix.h"
#include "grasp/core/predict_grasp.h"
#include "grasp/core/test/test_grasps.h"

namespace grasp {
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
    EXPECT_GT(h.segment<3>(0).dot(F - contacts[0].p_OC), 0.0) << "the thumb's force points towards F";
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
    EXPECT_GT(s.s, 0.0);
  }
}

TEST(VirtualFinger, TheFocusIsTheMostStableOnTheLineByDenseSampling) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 6; ++trial) {
    const TripodContacts contacts = TurnedFingerSurfaces(-0.5 + 0.2 * trial);
    const MinTorqueProblem problem = ProblemFor(contacts, trial % 2 ? GravityWrench(2.0) : Wrench::Zero());
    const VirtualFingerSolution s = SolveVirtualFinger(contacts, problem, 6.0);
    const Vector3 p_T = contacts[0].p_OC, V = 0.5 * (contacts[1].p_OC + contacts[2].p_OC);
    double densest = -10.0;
    for (int k = 1; k <= 40000; ++k) {
      const double sk = 4.0 * k / 40000.0;
      const ContactForces h = InternalForcesWithFocus(contacts, p_T + sk * (V - p_T), 6.0);
      if (h.isZero(0.0)) continue;
      const ContactForces t = problem.t_v + h;
      double margin = 10.0;
      for (int i = 0; i < 3; ++i) {
        margin = std::min(margin, EvaluateContactConstraints(contacts[i], t.segment<3>(3 * i)).friction_angle_margin_rad.value_or(-10.0));
      }
      densest = std::max(densest, margin);
    }
    EXPECT_GE(s.min_margin_rad, densest - 1e-6) << "trial " << trial;
    // The reported margin is the margin of the forces it returns.
    const ContactForces t = problem.t_v + problem.E * s.y;
    double margin = 10.0;
    for (int i = 0; i < 3; ++i) {
      margin = std::min(margin, EvaluateContactConstraints(contacts[i], t.segment<3>(3 * i)).friction_angle_margin_rad.value_or(-10.0));
    }
    EXPECT_NEAR(margin, s.min_margin_rad, 1e-12);
  }
}

TEST(VirtualFinger, SeesTheSurfaceOrientationsWhereMinimumTorqueDoesNot) {
  // Turning the finger surfaces turns the finger forces (towards their normals), not the thumb's.
  const TripodContacts facing = TurnedFingerSurfaces(0.0), parallel = TurnedFingerSurfaces(0.5);
  const VirtualFingerSolution a = SolveVirtualFinger(facing, ProblemFor(facing), 5.0);
  const VirtualFingerSolution b = SolveVirtualFinger(parallel, ProblemFor(parallel), 5.0);
  const ContactForces ta = ProblemFor(facing).E * a.y, tb = ProblemFor(parallel).E * b.y;
  EXPECT_LT(AngleBetween(ta.segment<3>(0), tb.segment<3>(0)), 1e-9);
  EXPECT_GT(AngleBetween(ta.segment<3>(3), tb.segment<3>(3)), 0.05);
  EXPECT_NE(a.s, b.s);
  // Mirror-symmetric layout, mirror-symmetric forces.
  EXPECT_NEAR(tb[3], -tb[6], 1e-9);
  EXPECT_NEAR(tb[4], tb[7], 1e-9);
}

TEST(VirtualFinger, WithoutLoadTheForcesScaleWithTheGripForce) {
  const TripodContacts contacts = TurnedFingerSurfaces(0.2);
  const VirtualFingerSolution a = SolveVirtualFinger(contacts, ProblemFor(contacts), 2.0);
  const VirtualFingerSolution b = SolveVirtualFinger(contacts, ProblemFor(contacts), 8.0);
  EXPECT_NEAR(a.s, b.s, 1e-9);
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
  EXPECT_LT((ComputeGraspMatrix(condition.contacts) * p.solution.forces + condition.w_ext).norm(), 1e-9);
  EXPECT_NEAR(p.solution.grip_force_n, 5.0, 1e-9);
  EXPECT_NE(p.solution.solver_message.find("virtual finger"), std::string::npos);
  EXPECT_LT((p.solution.joint_torques - p.J.transpose() * p.solution.forces).norm(), 1e-12);
  EXPECT_THROW((void)SolveVirtualFinger(condition.contacts, ProblemFor(condition.contacts), 0.0), GraspError);
}

}  // namespace
}  // namespace grasp
