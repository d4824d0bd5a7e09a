#include "grasp/core/statics/grasp_matrix.h"

#include <gtest/gtest.h>

#include <random>

#include "grasp/core/grasp_error.h"
#include "grasp/core/statics/contact_plane.h"
#include "grasp/core/statics/external_wrench.h"
#include "grasp/core/test/test_grasps.h"

namespace grasp::core {
namespace {

TEST(GraspMatrix, IsForceSumAndMomentAboutOrigin) {
  const TripodContacts contacts = ExampleContacts();
  const GraspMatrix G = ComputeGraspMatrix(contacts);
  ContactForces t;
  t << 1, 2, 3, -4, 5, 0.5, 0.25, -1, 2;
  Vector3 force = Vector3::Zero();
  Vector3 moment = Vector3::Zero();
  for (int i = 0; i < 3; ++i) {
    force += t.segment<3>(3 * i);
    moment += contacts[i].p_OC.cross(t.segment<3>(3 * i));
  }
  const Wrench w = G * t;
  EXPECT_LT((w.head<3>() - force).norm(), 1e-12);
  EXPECT_LT((w.tail<3>() - moment).norm(), 1e-12);
}

TEST(GraspMatrix, NullSpaceBasisIsOrthonormalAndInternal) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const TripodContacts contacts = test::RandomContacts(rng);
    const GraspMatrix G = ComputeGraspMatrix(contacts);
    const InternalForceBasis E = ComputeInternalForceBasis(contacts);
    EXPECT_LT((G * E).norm(), 1e-9) << "trial " << trial;
    EXPECT_LT((E.transpose() * E - Matrix3::Identity()).norm(), 1e-12);
    // Internal forces lie in the contact plane (paper 2.3, property 2).
    const ContactPlane plane = ComputeContactPlane(contacts);
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT((plane.normal.transpose() * E.block<3, 3>(3 * i, 0)).norm(), 1e-12);
    }
  }
}

TEST(GraspMatrix, ManipulatingForcesBalanceTheWrenchAndAreOrthogonalToInternalForces) {
  std::mt19937 rng(11);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const TripodContacts contacts = test::RandomContacts(rng);
    const GraspMatrix G = ComputeGraspMatrix(contacts);
    Wrench w;
    for (int k = 0; k < 6; ++k) w[k] = gauss(rng);
    const ContactForces t_v = ComputeManipulatingForces(G, w);
    EXPECT_LT((G * t_v + w).norm(), 1e-9) << "trial " << trial;
    EXPECT_LT((ComputeInternalForceBasis(contacts).transpose() * t_v).norm(), 1e-9);
    // The general solution t_v + E y balances w for any y.
    const ContactForces t = t_v + ComputeInternalForceBasis(contacts) * Vector3(gauss(rng), 1, -2);
    EXPECT_LT((G * t + w).norm(), 1e-9);
  }
}

TEST(GraspMatrix, GravityIsBalancedByAnUpwardPush) {
  const TripodContacts contacts = ExampleContacts();
  const ContactForces t_v =
      ComputeManipulatingForces(ComputeGraspMatrix(contacts), GravityWrench(2.0));
  double up = 0.0;
  for (int i = 0; i < 3; ++i) up += t_v[3 * i + 2];
  EXPECT_NEAR(up, 2.0, 1e-12);
}

TEST(GraspMatrix, CoincidentContactsAreAnError) {
  TripodContacts contacts = ExampleContacts();
  contacts[2].p_OC = contacts[1].p_OC + Vector3(1e-8, 0, 0);
  try {
    ComputeGraspMatrix(contacts);
    FAIL() << "expected GraspError";
  } catch (const GraspError& e) {
    EXPECT_EQ(e.field(), "contacts");
    EXPECT_NE(std::string(e.what()).find("contacts[1] and contacts[2] coincide"), std::string::npos)
        << e.what();
  }
}

TEST(GraspMatrix, CollinearContactsAreAnError) {
  TripodContacts contacts = ExampleContacts();
  contacts[0].p_OC = Vector3(0.0, 0.0, 0.0);
  contacts[1].p_OC = Vector3(0.01, 0.02, 0.0);
  contacts[2].p_OC = Vector3(0.02, 0.04, 1e-13);
  EXPECT_THROW(ComputeGraspMatrix(contacts), GraspError);
  EXPECT_THROW(ComputeInternalForceBasis(contacts), GraspError);
  try {
    ComputeInternalForceBasis(contacts);
  } catch (const GraspError& e) {
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos) << e.what();
  }
}

TEST(GraspMatrix, ManipulatingForcesDoNotDependOnTheOrigin) {
  // Moving O moves every p_OC and the wrench's torque; t_v (minimum norm) must not change.
  const TripodContacts contacts = ExampleContacts();
  const Wrench w = GravityWrench(2.0, Vector3(0.01, -0.005, 0.02));
  const ContactForces t_v = ComputeManipulatingForces(ComputeGraspMatrix(contacts), w);
  const Vector3 shift(0.3, -0.2, 0.1);
  TripodContacts moved = contacts;
  for (auto& c : moved) c.p_OC -= shift;
  Wrench w_moved = w;
  w_moved.tail<3>() = w.tail<3>() + (-shift).cross(w.head<3>());
  const ContactForces t_moved = ComputeManipulatingForces(ComputeGraspMatrix(moved), w_moved);
  EXPECT_LT((t_v - t_moved).norm(), 1e-9);
}

}  // namespace
}  // namespace grasp::core
