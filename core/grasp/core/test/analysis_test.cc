// The reported quantities: constraints, force focus, angular error, the valid-focus map.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>

#include "grasp/core/analysis/angular_error.h"
#include "grasp/core/analysis/contact_constraints.h"
#include "grasp/core/analysis/force_focus.h"
#include "grasp/core/analysis/valid_focus_map.h"
#include "grasp/core/grasp_error.h"
#include "grasp/core/hand/default_hand.h"
#include "grasp/core/models/grasp_solution.h"
#include "grasp/core/models/min_torque.h"
#include "grasp/core/statics/contact_plane.h"
#include "grasp/core/statics/grasp_matrix.h"

namespace grasp::core {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(ContactConstraints, PushInsideTheConeHoldsBoth) {
  Contact c;
  c.n_O = Vector3::UnitY();
  c.friction_coefficient = 0.5;
  const auto r = EvaluateContactConstraints(c, Vector3(0.4, 1.0, 0.0));
  EXPECT_DOUBLE_EQ(r.normal_force_n, 1.0);
  EXPECT_DOUBLE_EQ(r.tangential_force_n, 0.4);
  EXPECT_NEAR(r.friction_margin_n, 0.1, 1e-15);
  EXPECT_NEAR(r.friction_angle_margin_rad.value(), std::atan(0.5) - std::atan(0.4), 1e-15);
  EXPECT_TRUE(r.unilateral_holds);
  EXPECT_TRUE(r.friction_holds);
}

TEST(ContactConstraints, OutsideTheConeOrPullingFails) {
  Contact c;
  c.n_O = Vector3::UnitY();
  c.friction_coefficient = 0.5;
  auto r = EvaluateContactConstraints(c, Vector3(0.6, 1.0, 0.0));
  EXPECT_TRUE(r.unilateral_holds);
  EXPECT_FALSE(r.friction_holds);
  EXPECT_LT(r.friction_angle_margin_rad.value(), 0.0);
  r = EvaluateContactConstraints(c, Vector3(0.0, -1.0, 0.0));
  EXPECT_FALSE(r.unilateral_holds);
  EXPECT_FALSE(r.friction_holds);
  EXPECT_NEAR(r.friction_angle_margin_rad.value(), std::atan(0.5) - kPi, 1e-15);
}

TEST(ContactConstraints, AVanishingForceIsZeroWithoutPushConeOrMargin) {
  Contact c;
  c.n_O = Vector3::UnitY();
  c.friction_coefficient = 0.5;
  // 2e-10 N along the normal: inside the cone by its direction only.
  for (const Vector3& F :
       {Vector3(0.0, 2e-10, 0.0), Vector3(0.0, 0.0, 0.0), Vector3(1e-9, -5e-9, 0.0)}) {
    const auto r = EvaluateContactConstraints(c, F);
    EXPECT_FALSE(r.unilateral_holds) << F.transpose();
    EXPECT_FALSE(r.friction_holds) << F.transpose();
    EXPECT_FALSE(r.friction_angle_margin_rad.has_value()) << F.transpose();
    EXPECT_EQ(r.normal_force_n, 0.0);
    EXPECT_EQ(r.tangential_force_n, 0.0);
    EXPECT_EQ(r.friction_margin_n, 0.0);
  }
  // Just above the threshold the force counts, with its direction.
  const auto r = EvaluateContactConstraints(c, Vector3(0.0, 2.0 * kNegligibleForceN, 0.0));
  EXPECT_TRUE(r.unilateral_holds);
  EXPECT_TRUE(r.friction_holds);
  EXPECT_NEAR(r.friction_angle_margin_rad.value(), std::atan(0.5), 1e-15);
}

TEST(ContactConstraints, AGraspWithAFingerCarryingNoForceIsNotStable) {
  // No load, no internal force: every force is zero, so no finger pushes.
  const TripodContacts contacts = ExampleContacts();
  const MinTorqueProblem problem = MakeMinTorqueProblem(contacts, HandJacobian::Identity(),
                                                        JointWeights::Ones(), Wrench::Zero());
  const GraspSolution s = DescribeSolution(contacts, problem, Vector3(1e-12, -1e-12, 1e-12));
  EXPECT_FALSE(s.stable);
  for (const ContactConstraintReport& r : s.constraints)
    EXPECT_FALSE(r.friction_angle_margin_rad.has_value());
}

TEST(ForceFocus, ConcurrentLinesMeetAtTheirCommonPoint) {
  const TripodContacts contacts = ExampleContacts();
  const Vector3 focus(0.004, 0.002, 0.0);
  ContactForces t;
  for (int i = 0; i < 3; ++i)
    t.segment<3>(3 * i) = (i + 1.0) * (focus - contacts[i].p_OC) + Vector3(0, 0, 0.3);
  const ForceFocus f = ComputeForceFocus(contacts, t);
  ASSERT_TRUE(f.defined);
  EXPECT_LT((f.p_OF - focus).norm(), 1e-12);
  EXPECT_LT(f.residual_m, 1e-12);
  EXPECT_EQ(f.lines_used, 3);
}

TEST(ForceFocus, NonConcurrentLinesHaveAResidualAndParallelLinesNoFocus) {
  const TripodContacts contacts = ExampleContacts();
  ContactForces t;
  t << 0, 1, 0, 1, 0, 0, 0, -1, 0.2;
  const ForceFocus f = ComputeForceFocus(contacts, t);
  ASSERT_TRUE(f.defined);
  EXPECT_GT(f.residual_m, 1e-4);
  t << 0, 1, 0, 0, -1, 0, 0, 2, 0;
  EXPECT_FALSE(ComputeForceFocus(contacts, t).defined);
  t.setZero();
  EXPECT_FALSE(ComputeForceFocus(contacts, t).defined);
}

TEST(AngularError, ZeroForEqualAndPiForOppositeForces) {
  const ContactPlane plane = ComputeContactPlane(ExampleContacts());
  ContactForces a;
  a << 1, 2, 0.5, -1, 0.3, 2, 0.1, -0.2, 1;
  for (AngularErrorMode mode : {AngularErrorMode::kInPlane, AngularErrorMode::k3d}) {
    const FingerAngularErrors same = ComputeAngularErrors(plane, a, 2.5 * a, mode);
    const FingerAngularErrors opposite = ComputeAngularErrors(plane, a, -a, mode);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(*same[i], 0.0);
      EXPECT_EQ(*opposite[i], kPi);
    }
  }
}

TEST(AngularError, InPlaneIgnoresTheNormalComponent) {
  const ContactPlane plane = ComputeContactPlane(ExampleContacts());  // z = 0 plane
  ContactForces observed, predicted;
  observed << 1, 0, 0, 0, 1, 0, 1, 1, 0;
  predicted << 1, 0, 5, 1, 0, 0, 1, 1, -3;
  const FingerAngularErrors in_plane = ComputeAngularErrors(plane, observed, predicted);
  EXPECT_NEAR(*in_plane[0], 0.0, 1e-15);
  EXPECT_NEAR(*in_plane[1], kPi / 2, 1e-15);
  EXPECT_NEAR(*in_plane[2], 0.0, 1e-15);
  const FingerAngularErrors full =
      ComputeAngularErrors(plane, observed, predicted, AngularErrorMode::k3d);
  EXPECT_NEAR(*full[0], std::atan(5.0), 1e-15);
  // A vertical-only force has no in-plane direction.
  predicted << 0, 0, 1, 1, 0, 0, 1, 1, 0;
  EXPECT_FALSE(ComputeAngularErrors(plane, observed, predicted)[0].has_value());
}

TEST(AngularResidual, IsTheErrorWithItsSignAndItsGradientIsTheFiniteDifferences) {
  // A tilted contact plane, random forces: |value| is ComputeAngularErrors' error, and the
  // gradient matches central differences in each component of the predicted force.
  TripodContacts contacts = ExampleContacts();
  contacts[1].p_OC.z() += 0.01;
  const ContactPlane plane = ComputeContactPlane(contacts);
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const Vector3 observed(g(rng), g(rng), g(rng)), predicted(g(rng), g(rng), g(rng));
    ContactForces o = ContactForces::Zero(), p = ContactForces::Zero();
    o.head<3>() = observed;
    p.head<3>() = predicted;
    for (AngularErrorMode mode : {AngularErrorMode::kInPlane, AngularErrorMode::k3d}) {
      const std::optional<AngularResidual> r =
          ComputeAngularResidual(plane, observed, predicted, mode);
      ASSERT_TRUE(r.has_value());
      EXPECT_NEAR(std::abs(r->value_rad), *ComputeAngularErrors(plane, o, p, mode)[0], 1e-14);
      const double h = 1e-6;
      for (int k = 0; k < 3; ++k) {
        Vector3 plus = predicted, minus = predicted;
        plus[k] += h;
        minus[k] -= h;
        const double fd = (ComputeAngularResidual(plane, observed, plus, mode)->value_rad -
                           ComputeAngularResidual(plane, observed, minus, mode)->value_rad) /
                          (2 * h);
        EXPECT_NEAR(r->gradient[k], fd, 1e-7) << "trial " << trial << " component " << k;
      }
    }
    // In plane the sign says which way: turning the predicted force counterclockwise about the
    // plane's normal raises it.
    const Vector3 turned = Eigen::AngleAxisd(0.01, plane.normal) * predicted;
    EXPECT_GT(
        ComputeAngularResidual(plane, observed, turned, AngularErrorMode::kInPlane)->value_rad,
        ComputeAngularResidual(plane, observed, predicted, AngularErrorMode::kInPlane)->value_rad);
  }
  EXPECT_FALSE(
      ComputeAngularResidual(plane, Vector3::Zero(), Vector3::UnitX(), AngularErrorMode::kInPlane)
          .has_value());
}

TEST(AngularError, SummaryIsMeanAndSampleStandardDeviation) {
  std::vector<FingerAngularErrors> errors = {
      {0.1, 0.2, std::nullopt}, {0.3, 0.4, 0.5}, {0.5, std::nullopt, 0.7}};
  const AngularErrorSummary s = SummariseAngularErrors(errors);
  EXPECT_EQ(s.per_finger[0].count(), 3);
  EXPECT_NEAR(*s.per_finger[0].mean_rad(), 0.3, 1e-15);
  EXPECT_NEAR(*s.per_finger[0].sd_rad(), 0.2, 1e-15);
  EXPECT_EQ(s.per_finger[1].count(), 2);
  EXPECT_NEAR(*s.per_finger[2].mean_rad(), 0.6, 1e-15);
  EXPECT_EQ(s.overall.count(), 7);
  EXPECT_NEAR(*s.overall.mean_rad(), (0.1 + 0.2 + 0.3 + 0.4 + 0.5 + 0.5 + 0.7) / 7, 1e-15);
}

// Internal forces with focus p: F_i = s lambda_i (p - r_i), closing the triangle.
ContactForces InternalForcesWithFocus(const TripodContacts& c, const ContactPlane& plane,
                                      const Vector3& p, double s) {
  std::array<Vector2, 3> u;
  for (int i = 0; i < 3; ++i) u[i] = plane.InPlane(p - c[i].p_OC).normalized();
  auto cross = [](const Vector2& a, const Vector2& b) { return a.x() * b.y() - a.y() * b.x(); };
  const double lambda[3] = {cross(u[1], u[2]), cross(u[2], u[0]), cross(u[0], u[1])};
  ContactForces t;
  for (int i = 0; i < 3; ++i) {
    t.segment<3>(3 * i) = s * lambda[i] * (u[i].x() * plane.x_axis + u[i].y() * plane.y_axis);
  }
  return t;
}

TEST(ValidFocusMap, ClassificationAgreesWithTheConstraintsOfTheForcesItImplies) {
  TripodContacts contacts = ExampleContacts();
  contacts[1].n_O = Vector3(0.3, -1.0, 0.0).normalized();  // a less symmetric layout
  FocusGrid grid;
  grid.u_count = 60;
  grid.v_count = 60;
  const ValidFocusMap map = ComputeValidFocusMap(contacts, grid);
  const GraspMatrix G = ComputeGraspMatrix(contacts);
  int counts[4] = {0, 0, 0, 0};
  for (int iv = 0; iv < grid.v_count; ++iv) {
    for (int iu = 0; iu < grid.u_count; ++iu) {
      const Vector3 p = map.plane.PointAt(grid.CellCentre(iu, iv));
      const FocusValidity v = map.at(iu, iv);
      ++counts[static_cast<int>(v)];
      bool any_unilateral = false, friction = false;
      for (double s : {1.0, -1.0}) {
        const ContactForces t = InternalForcesWithFocus(contacts, map.plane, p, s);
        ASSERT_LT((G * t).norm(), 1e-12);  // the forces really are internal
        bool all_push = true, all_cone = true;
        for (int i = 0; i < 3; ++i) {
          const auto r = EvaluateContactConstraints(contacts[i], t.segment<3>(3 * i));
          all_push = all_push && r.normal_force_n > 1e-12;  // a zero force does not push
          const double a = std::abs(r.normal_force_n);
          all_cone =
              all_cone && r.tangential_force_n <= contacts[i].friction_coefficient * a + 1e-12;
        }
        any_unilateral = any_unilateral || all_push;
        friction = all_cone;  // sign-free
      }
      const FocusValidity expected = any_unilateral && friction ? FocusValidity::kBoth
                                     : friction                 ? FocusValidity::kFrictionOnly
                                     : any_unilateral           ? FocusValidity::kUnilateralOnly
                                                                : FocusValidity::kNeither;
      EXPECT_EQ(v, expected) << "cell " << iu << ", " << iv;
    }
  }
  // The layout of the example has a non-empty valid region and every class present.
  for (int k = 0; k < 4; ++k) EXPECT_GT(counts[k], 0) << "class " << k;
}

TEST(ValidFocusMap, TheCentreOfASymmetricGraspWithInwardNormalsIsValid) {
  TripodContacts contacts;
  for (int i = 0; i < 3; ++i) {
    const double a = 2 * kPi * i / 3;
    contacts[i].p_OC = 0.03 * Vector3(std::cos(a), std::sin(a), 0);
    contacts[i].n_O = -Vector3(std::cos(a), std::sin(a), 0);
    contacts[i].friction_coefficient = 0.3;
  }
  const ContactPlane plane = ComputeContactPlane(contacts);
  EXPECT_EQ(ClassifyFocus(contacts, plane, Vector3(0.001, -0.001, 0)), FocusValidity::kBoth);
  EXPECT_EQ(ClassifyFocus(contacts, plane, contacts[0].p_OC), FocusValidity::kNeither);
}

TEST(ValidFocusMap, BadGridIsAnError) {
  FocusGrid grid;
  grid.u_min_m = 1.0;
  EXPECT_THROW(ComputeValidFocusMap(ExampleContacts(), grid), GraspError);
  grid = FocusGrid{};
  grid.v_count = 0;
  EXPECT_THROW(ComputeValidFocusMap(ExampleContacts(), grid), GraspError);
}

}  // namespace
}  // namespace grasp::core
