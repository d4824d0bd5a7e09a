// The one grip-force search: every seeded random condition converges, is never costlier than an
// independent dense check, and does not depend on the overall scale of K; soft fingers reach the
// global minimum (issue 22's example among them). The full runs (100,000 hard and 1,000 soft
// conditions) are grip_force_search_check.cc, built optimised and run by the test command (ctest
// grip_force_search_full_check).
#include "grasp/core/solvers/grip_force_search.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "grasp/core/grasp_error.h"
#include "grasp/core/models/joint_weights.h"
#include "grasp/core/models/predict_grasp.h"
#include "grasp/core/statics/external_wrench.h"
#include "grasp/core/test/random_grip_conditions.h"

namespace grasp::core {
namespace {

constexpr double kRelative = 1e-9;

double RelativeForceDifference(const MinTorqueProblem& p, const Vector3& y, const Vector3& y_ref) {
  const ContactForces t = p.t_v + p.E * y, t_ref = p.t_v + p.E * y_ref;
  return (t - t_ref).norm() / t_ref.norm();
}

TEST(GripForceSearch, RandomHardConditionsConvergeAndBeatADenseCheck) {
  for (unsigned seed = 0; seed < 60; ++seed) {
    const test::RandomGripCondition c = test::MakeRandomGripCondition(seed);
    const MinTorqueProblem p = test::HardProblem(c);
    const GripForceSolution s = SolveMinTorqueAtGripForce(p, c.grip_force_n);
    ASSERT_EQ(s.report.status, SolverStatus::kConverged)
        << "seed " << seed << ": " << s.report.message;
    EXPECT_LE(s.grip_force_error_n, 1e-9 * c.grip_force_n);
    const double dense = test::DenseHardMinimum(p, c.grip_force_n, 1000, seed);
    EXPECT_LE(MinTorqueCost(p, s.y), dense * (1.0 + kRelative)) << "seed " << seed;
  }
}

// Seeds whose optimum lies in one of several basins that meet around a kink point (one finger's
// internal force zero) within one spacing of the coarse sample: before the rings around the kink
// points (SearchAroundKink), each ended 0.1 - 2% above the dense check, in the neighbouring basin.
TEST(GripForceSearch, FindsTheCheaperOfTheBasinsAroundAKink) {
  for (unsigned seed : {5662u, 6095u, 8593u, 14654u, 15263u, 16473u, 26780u}) {
    const test::RandomGripCondition c = test::MakeRandomGripCondition(seed);
    const MinTorqueProblem p = test::HardProblem(c);
    const GripForceSolution s = SolveMinTorqueAtGripForce(p, c.grip_force_n);
    ASSERT_EQ(s.report.status, SolverStatus::kConverged)
        << "seed " << seed << ": " << s.report.message;
    const double dense = test::DenseHardMinimum(p, c.grip_force_n, 1000, seed);
    EXPECT_LE(MinTorqueCost(p, s.y), dense * (1.0 + kRelative)) << "seed " << seed;
  }
}

TEST(GripForceSearch, TheOverallScaleOfKDoesNotChangeTheForces) {
  for (unsigned seed = 100; seed < 160; ++seed) {
    const test::RandomGripCondition c = test::MakeRandomGripCondition(seed);
    const MinTorqueProblem p = test::HardProblem(c);
    const Vector3 y = SolveMinTorqueAtGripForce(p, c.grip_force_n).y;
    for (double scale : {1e-3, 1e6}) {
      const GripForceSolution scaled =
          SolveMinTorqueAtGripForce(test::HardProblem(c, scale), c.grip_force_n);
      EXPECT_EQ(scaled.report.status, SolverStatus::kConverged) << scaled.report.message;
      EXPECT_LE(RelativeForceDifference(p, scaled.y, y), kRelative)
          << "seed " << seed << " K x " << scale;
    }
  }
}

TEST(GripForceSearch, RandomSoftConditionsConvergeAndBeatADenseCheck) {
  for (unsigned seed = 0; seed < 12; ++seed) {
    const int soft = 1 + static_cast<int>(seed % 3);
    const test::RandomGripCondition c = test::MakeRandomGripCondition(1000 + seed, soft);
    const SoftFingerProblem p = test::SoftProblem(c);
    const SoftFingerSolution s = SolveSoftFingerMinTorque(p, c.grip_force_n);
    ASSERT_EQ(s.report.status, SolverStatus::kConverged)
        << "seed " << seed << ": " << s.report.message;
    EXPECT_NEAR(SoftFingerGripForce(p, s.z), c.grip_force_n, 1e-9 * c.grip_force_n);
    const double dense = test::DenseSoftMinimum(p, c.grip_force_n, 500 << soft, seed);
    EXPECT_LE(SoftFingerCost(p, s.z), dense * (1.0 + kRelative)) << "seed " << seed << ", " << soft;
  }
}

// Issue 22: the central layout, thumb facing the virtual finger, C surfaces, all three fingers
// soft, Kb, 2 N weight, 5 N grip came back at 0.054984 N m where 0.049751 N m is feasible.
TEST(GripForceSearch, SoftFingersOnTheCentralLayoutReachTheCheaperMinimum) {
  GraspCondition condition;
  condition.contacts[0].p_OC = Vector3(0.0, -0.035, 0.0);
  condition.contacts[0].n_O = Vector3(0.0, 1.0, 0.0);
  condition.contacts[1].p_OC = Vector3(-0.021, 0.02, 0.0);
  condition.contacts[1].n_O = Vector3(0.7241379310344828, -0.6896551724137931, 0.0);
  condition.contacts[2].p_OC = Vector3(0.021, 0.02, 0.0);
  condition.contacts[2].n_O = Vector3(-0.7241379310344827, -0.6896551724137933, 0.0);
  for (Contact& contact : condition.contacts) {
    contact.friction_coefficient = 1.0;
    contact.model = ContactModel::kSoftFinger;
    contact.torsional_friction_m = 0.005;
  }
  condition.weights = PresetWeights(WeightPreset::kBiomechanical);
  condition.w_ext = GravityWrench(2.0);
  condition.grip_force_n = 5.0;
  const Prediction prediction = PredictGrasp(condition);
  EXPECT_EQ(prediction.solution.status, SolverStatus::kConverged)
      << prediction.solution.solver_message;
  EXPECT_NEAR(prediction.solution.grip_force_n, 5.0, 5e-9);
  EXPECT_LE(prediction.solution.cost, 0.049751 * (1.0 + 1e-5))
      << prediction.solution.solver_message;
  const SoftFingerProblem p =
      MakeSoftFingerProblem(condition.contacts, condition.hand, prediction.posture, prediction.J,
                            condition.weights, condition.weights, condition.w_ext);
  EXPECT_LE(prediction.solution.cost, test::DenseSoftMinimum(p, 5.0, 20000, 7) * (1.0 + kRelative));
}

TEST(GripForceSearch, RejectsANonPositiveGripForceAndMismatchedSizes) {
  const MinTorqueProblem p = test::HardProblem(test::MakeRandomGripCondition(3));
  const GripForceSurface surface = MinTorqueSurface(p);
  for (double c : {0.0, -1.0, std::nan("")})
    EXPECT_THROW(SearchGripForceSurface(surface, c), GraspError);
  EXPECT_THROW(SearchGripForceSurface(surface, 1.0, {}, {SurfaceVector::Ones(4)}), GraspError);
  GripForceSurface wrong = surface;
  wrong.B.conservativeResize(Eigen::NoChange, 4);
  wrong.B.col(3).setOnes();
  EXPECT_THROW(SearchGripForceSurface(wrong, 1.0), GraspError);
}

TEST(SurfaceSearchPieces, SamplesAreUnitStartsSeparatedChartsOrthonormal) {
  for (int n = 2; n <= kMaxSurfaceDimension; ++n) {
    const std::vector<SurfaceVector> sample = surface_search::SampleSphere(n, 64);
    ASSERT_EQ(sample.size(), 64u);
    std::vector<double> value;
    for (const SurfaceVector& d : sample) {
      EXPECT_NEAR(d.norm(), 1.0, 1e-15);
      value.push_back(d[0]);
      const Eigen::MatrixXd U = surface_search::ChartBasis(d);
      ASSERT_EQ(U.cols(), n - 1);
      EXPECT_LT((U.transpose() * U - Eigen::MatrixXd::Identity(n - 1, n - 1)).norm(), 1e-14);
      EXPECT_LT((U.transpose() * d).norm(), 1e-14);
    }
    const std::vector<SurfaceVector> starts = surface_search::SeparatedBest(sample, value, 5, 0.4);
    ASSERT_FALSE(starts.empty());
    for (size_t a = 0; a < starts.size(); ++a) {
      for (size_t b = a + 1; b < starts.size(); ++b)
        EXPECT_LT(starts[a].dot(starts[b]), std::cos(0.4));
    }
    // The first start is the lowest value.
    const auto lowest = std::min_element(value.begin(), value.end()) - value.begin();
    EXPECT_LT((starts.front() - sample[lowest]).norm(), 1e-15);
  }
}

}  // namespace
}  // namespace grasp::core
