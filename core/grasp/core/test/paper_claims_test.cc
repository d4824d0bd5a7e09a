// The paper's claims (sections 3 and 4) that hold for the reconstructed experiment
// (data/paper-experiment.json, made by scripts/make-paper-batch; docs/paper-reproduction.md),
// computed through the core, so that a change in the model that breaks one fails here. The
// layout below is the same reconstruction: every number is an assumption listed there. Where the
// paper compares with observations, the virtual-finger model stands in for them (there are no
// public measurements), as in the reproduction.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "grasp/core/analysis/angular_error.h"
#include "grasp/core/hand/hand_model.h"
#include "grasp/core/hand/inverse_kinematics.h"
#include "grasp/core/models/predict_grasp.h"
#include "grasp/core/statics/contact_plane.h"
#include "grasp/core/statics/external_wrench.h"

namespace grasp::core {
namespace {

constexpr double kGripN = 5.0;
constexpr double kWeightN = 2.0;

Vector3 At(double angle) { return {std::cos(angle), std::sin(angle), 0.0}; }

// Index and middle orientations: A faces the thumb (-y), C faces O's origin, B halfway.
Vector3 FingerNormal(const Vector3& p, char orientation) {
  const double facing_thumb = -M_PI / 2, to_centre = std::atan2(-p.y(), -p.x());
  const double t = orientation == 'A' ? 0.0 : orientation == 'B' ? 0.5 : 1.0;
  return At(facing_thumb + t * std::remainder(to_centre - facing_thumb, 2 * M_PI));
}

struct Configuration {
  std::string id;
  TripodContacts contacts;
};

// The 27 configurations of Fig. 7's first three panels (thumb surface turned -20, 0, +20 deg).
std::vector<Configuration> CentralConfigurations() {
  std::vector<Configuration> out;
  const Vector3 thumb(0, -0.035, 0), index(-0.021, 0.02, 0), middle(0.021, 0.02, 0);
  for (int turn : {-20, 0, 20}) {
    for (char i : {'A', 'B', 'C'}) {
      for (char m : {'A', 'B', 'C'}) {
        Configuration c{std::to_string(turn) + "deg-" + i + m, {}};
        c.contacts[0] = {thumb, At(M_PI / 2 + turn * M_PI / 180), 1.0};
        c.contacts[1] = {index, FingerNormal(index, i), 1.0};
        c.contacts[2] = {middle, FingerNormal(middle, m), 1.0};
        out.push_back(c);
      }
    }
  }
  return out;
}

// Panels 4 and 5, near distance only: thumb at x = -5, 0, +5 mm facing the virtual finger.
std::vector<Configuration> LateralConfigurations(double offset_m) {
  std::vector<Configuration> out;
  const Vector3 index(-0.021, 0.02, 0), middle(0.021, 0.02, 0), V(0, 0.02, 0);
  for (double x : {-offset_m, 0.0, offset_m}) {
    for (const char* pair : {"AA", "CC", "AC"}) {
      Configuration c{std::string("thumb") + std::to_string(x) + "-" + pair, {}};
      const Vector3 thumb(x, -0.035, 0);
      c.contacts[0] = {thumb, (V - thumb).normalized(), 1.0};
      c.contacts[1] = {index, FingerNormal(index, pair[0]), 1.0};
      c.contacts[2] = {middle, FingerNormal(middle, pair[1]), 1.0};
      out.push_back(c);
    }
  }
  return out;
}

GraspCondition ConditionFor(const Configuration& c, WeightPreset k, bool gravity,
                            std::optional<double> grip) {
  GraspCondition condition;
  condition.contacts = c.contacts;
  condition.weights = PresetWeights(k);
  condition.w_ext = gravity ? GravityWrench(kWeightN) : Wrench::Zero();
  condition.grip_force_n = grip;
  return condition;
}

// The paper's average posture: one posture and J for the mean contact positions.
struct Average {
  HandPosture posture;
  HandJacobian J;
};
Average AveragePostureOf(const std::vector<Configuration>& configurations) {
  TripodContacts mean = configurations.front().contacts;
  for (int f = 0; f < 3; ++f) {
    mean[f].p_OC.setZero();
    for (const auto& c : configurations)
      mean[f].p_OC += c.contacts[f].p_OC / double(configurations.size());
  }
  Average a;
  a.posture = SolveHandInverseKinematics(DefaultHandModel(), DefaultPalmPose(), mean,
                                         DefaultThumbIpAngle());
  a.J = ComputeHandJacobian(DefaultHandModel(), a.posture, mean);
  return a;
}

TEST(PaperClaims, OneWithGravityAndAFreeGripForceThePredictionsAreUnstable) {
  for (const auto& c : CentralConfigurations()) {
    for (WeightPreset k : {WeightPreset::kBiomechanical, WeightPreset::kHeuristic}) {
      const GraspSolution s = PredictGrasp(ConditionFor(c, k, true, std::nullopt)).solution;
      EXPECT_FALSE(s.stable) << c.id;
      EXPECT_GT(s.forces.norm(), 0.5 * kWeightN) << c.id << ": the forces do carry the weight";
    }
  }
}

TEST(PaperClaims, TwoWithTheAveragePostureOnlyTheContactPositionsMatter) {
  const auto configurations = CentralConfigurations();  // one set of positions, 27 orientations
  const Average average = AveragePostureOf(configurations);
  const ContactForces first =
      PredictGraspWithJacobian(
          ConditionFor(configurations[0], WeightPreset::kHeuristic, true, kGripN), average.posture,
          average.J)
          .solution.forces;
  for (const auto& c : configurations) {
    const ContactForces t =
        PredictGraspWithJacobian(ConditionFor(c, WeightPreset::kHeuristic, true, kGripN),
                                 average.posture, average.J)
            .solution.forces;
    EXPECT_EQ(t, first) << c.id;
  }
  // ...while moving the thumb changes them.
  const auto lateral = LateralConfigurations(0.005);
  const Average lateral_average = AveragePostureOf(lateral);
  const ContactForces left =
      PredictGraspWithJacobian(ConditionFor(lateral[0], WeightPreset::kHeuristic, true, kGripN),
                               lateral_average.posture, lateral_average.J)
          .solution.forces;
  const ContactForces right =
      PredictGraspWithJacobian(ConditionFor(lateral[6], WeightPreset::kHeuristic, true, kGripN),
                               lateral_average.posture, lateral_average.J)
          .solution.forces;
  EXPECT_GT((left - right).norm(), 0.1);
}

TEST(PaperClaims, ThreeAsTheGripForceGrowsGravityMattersLessAndLess) {
  double previous = M_PI;
  for (double grip : {2.0, 5.0, 10.0, 20.0, 40.0}) {
    double worst = 0.0;
    for (const auto& c : CentralConfigurations()) {
      const ContactForces with =
          PredictGrasp(ConditionFor(c, WeightPreset::kHeuristic, true, grip)).solution.forces;
      const ContactForces without =
          PredictGrasp(ConditionFor(c, WeightPreset::kHeuristic, false, grip)).solution.forces;
      const FingerAngularErrors e =
          ComputeAngularErrors(ComputeContactPlane(c.contacts), with, without);
      for (const auto& angle : e) worst = std::max(worst, angle.value_or(M_PI));
    }
    EXPECT_LT(worst, previous) << "grip " << grip;
    previous = worst;
    if (grip >= 10.0) {
      EXPECT_LT(worst, 1.0 * M_PI / 180)
          << "grip " << grip << " N: still " << worst * 180 / M_PI << " deg";
    }
  }
}

TEST(PaperClaims, FourWithoutGravityKhIsStableWithTheThumbBetweenTheFingers) {
  // Holds for the 27 central configurations and lateral thumb offsets up to 8 mm; it fails from
  // about 10 mm on at mu = 1 (docs/paper-reproduction.md), so that is not claimed here.
  auto configurations = CentralConfigurations();
  for (const auto& c : LateralConfigurations(0.008)) configurations.push_back(c);
  for (const auto& c : configurations) {
    const GraspSolution s =
        PredictGrasp(ConditionFor(c, WeightPreset::kHeuristic, false, kGripN)).solution;
    EXPECT_TRUE(s.stable) << c.id;
    const Vector3 thumb = s.forces.segment<3>(0);
    const Vector3 to_index = c.contacts[1].p_OC - c.contacts[0].p_OC,
                  to_middle = c.contacts[2].p_OC - c.contacts[0].p_OC;
    EXPECT_GT(to_index.cross(thumb).z() * to_index.cross(to_middle).z(), 0.0) << c.id;
    EXPECT_GT(thumb.cross(to_middle).z() * to_index.cross(to_middle).z(), 0.0) << c.id;
  }
}

TEST(PaperClaims, FivePerConditionPosturesMoveTheFocusAlongTheThumbForce) {
  const auto lateral = LateralConfigurations(0.015);
  const Average average = AveragePostureOf(lateral);
  int moved = 0;
  for (const auto& c : lateral) {
    const GraspCondition condition = ConditionFor(c, WeightPreset::kHeuristic, false, kGripN);
    const GraspSolution own = PredictGrasp(condition).solution;
    const GraspSolution shared =
        PredictGraspWithJacobian(condition, average.posture, average.J).solution;
    ASSERT_TRUE(own.focus.defined && shared.focus.defined);
    const Vector3 d = own.focus.p_OF - shared.focus.p_OF;
    if (d.norm() < 5e-4) continue;
    ++moved;
    const Vector3 thumb = own.forces.segment<3>(0);
    EXPECT_GT(std::abs(d.dot(thumb)) / (d.norm() * thumb.norm()), 0.95) << c.id;
  }
  EXPECT_GE(moved, 6);
}

TEST(PaperClaims, SixKhWithoutGravityIsClosestToTheStandIn) {
  // The stand-in for the observations: the virtual-finger model with the object's weight.
  const auto configurations = CentralConfigurations();
  std::vector<ContactForces> stand_in;
  for (const auto& c : configurations) {
    GraspCondition vf = ConditionFor(c, WeightPreset::kHeuristic, true, kGripN);
    vf.model = GraspModel::kVirtualFinger;
    stand_in.push_back(PredictGrasp(vf).solution.forces);
  }
  double best = M_PI, kh_no_gravity = M_PI;
  for (bool gravity : {true, false}) {
    for (WeightPreset k : {WeightPreset::kBiomechanical, WeightPreset::kHeuristic}) {
      std::vector<FingerAngularErrors> errors;
      for (size_t i = 0; i < configurations.size(); ++i) {
        const ContactForces t =
            PredictGrasp(ConditionFor(configurations[i], k, gravity, kGripN)).solution.forces;
        errors.push_back(
            ComputeAngularErrors(ComputeContactPlane(configurations[i].contacts), stand_in[i], t));
      }
      const double mean = *SummariseAngularErrors(errors).overall.mean_rad();
      best = std::min(best, mean);
      if (!gravity && k == WeightPreset::kHeuristic) kh_no_gravity = mean;
    }
  }
  EXPECT_EQ(kh_no_gravity, best);
}

}  // namespace
}  // namespace grasp::core
