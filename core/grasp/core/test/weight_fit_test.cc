// Fitting K to observed forces: on forces the model itself generated with a known K, the fit must
// find weights whose predictions match them; no run may end worse than its start.
#include "grasp/core/weight_fit.h"

#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "grasp/core/external_wrench.h"
#include "grasp/core/grasp_error.h"

namespace grasp {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Variations of the example grasp: the thumb and the middle finger moved around in the contact
// plane, the object's weight, and a grip force on every third condition.
std::vector<GraspCondition> Conditions(int n) {
  std::vector<GraspCondition> conditions;
  for (int i = 0; i < n; ++i) {
    GraspCondition c;
    const double phase = 2.0 * std::numbers::pi * i / n;
    c.contacts[0].p_OC += Vector3(0.003 * std::cos(phase), 0.003 * std::sin(phase), 0.0);
    c.contacts[2].p_OC += Vector3(0.003 * std::sin(2 * phase), 0.003 * std::cos(phase), 0.0);
    c.w_ext = GravityWrench(1.0 + 0.1 * i, Vector3(0.002 * std::sin(phase), 0.0, 0.0));
    if (i % 3 == 0) c.grip_force_n = 4.0 + i;
    conditions.push_back(c);
  }
  return conditions;
}

std::vector<WeightFitSample> SamplesGeneratedWith(const JointWeights& k, int n) {
  std::vector<WeightFitSample> samples;
  for (GraspCondition c : Conditions(n)) {
    c.weights = k;
    const Prediction p = PredictGrasp(c);
    c.weights = PresetWeights(WeightPreset::kBiomechanical);  // ignored by the fit
    samples.push_back(MakeWeightFitSample(c, p.solution.forces));
  }
  return samples;
}

JointWeights KnownWeights(WeightPreset around = WeightPreset::kHeuristic, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 0.7);
  JointWeights k = PresetWeights(around);
  for (int j = 0; j < kNumJoints; ++j) k[j] *= std::exp(g(rng));
  return k;
}

TEST(FitWeights, MeanAngularErrorIsZeroAtTheGeneratingWeightsAndAtAnyMultiple) {
  const JointWeights k = KnownWeights();
  const auto samples = SamplesGeneratedWith(k, 9);
  EXPECT_LT(MeanAngularError(samples, k, AngularErrorMode::kInPlane), 1e-7);
  EXPECT_LT(MeanAngularError(samples, 3.7 * k, AngularErrorMode::k3d), 1e-7);
  EXPECT_GT(MeanAngularError(samples, PresetWeights(WeightPreset::kBiomechanical),
                             AngularErrorMode::kInPlane), 1.0 * kDeg);
}

class FitWeightsRecovery : public ::testing::TestWithParam<std::pair<WeightPreset, unsigned>> {};

TEST_P(FitWeightsRecovery, RecoversThePredictionsOfAKnownK) {
  // Each of Kh's or Kb's weights multiplied by a random factor (log-normal, sd 0.7).
  const JointWeights truth = KnownWeights(GetParam().first, GetParam().second);
  const auto samples = SamplesGeneratedWith(truth, 15);
  const WeightFitResult fit = FitWeights(samples);
  EXPECT_LT(fit.mean_error_rad, 0.1 * kDeg) << fit.weights.transpose();
  ASSERT_EQ(fit.runs.size(), 3u);
  EXPECT_EQ(fit.runs[0].name, "Kb");
  EXPECT_EQ(fit.runs[1].name, "Kh");
  EXPECT_EQ(fit.runs[2].name, "uniform");
  int evaluations = 0;
  for (const WeightFitRun& run : fit.runs) {
    EXPECT_LE(run.final_error_rad, run.initial_error_rad) << run.name;
    EXPECT_GT(run.initial_error_rad, 0.5 * kDeg) << run.name;
    // With every weight free the scale stays that of the start.
    EXPECT_NEAR(run.fitted.array().log().sum(), run.initial.array().log().sum(), 1e-9) << run.name;
    evaluations += run.evaluations;
  }
  EXPECT_EQ(fit.evaluations, evaluations);
  EXPECT_DOUBLE_EQ(fit.mean_error_rad, fit.runs[fit.best_run].final_error_rad);
  // Its predictions on new conditions match the truth's too (it found K, not a coincidence).
  const auto fresh = SamplesGeneratedWith(truth, 7);
  EXPECT_LT(MeanAngularError(fresh, fit.weights, AngularErrorMode::kInPlane), 0.2 * kDeg);
  // The report per finger is the summary of those errors.
  EXPECT_EQ(fit.summary.overall.count(), 3 * 15);
  EXPECT_NEAR(*fit.summary.overall.mean_rad(), fit.mean_error_rad, 1e-15);
}

INSTANTIATE_TEST_SUITE_P(AroundEitherPreset, FitWeightsRecovery,
                         ::testing::Values(std::pair{WeightPreset::kHeuristic, 7u},
                                           std::pair{WeightPreset::kBiomechanical, 8u}),
                         [](const auto& instance) {
                           return std::string(instance.param.first == WeightPreset::kHeuristic ? "Kh" : "Kb") + "Seed" +
                                  std::to_string(instance.param.second);
                         });

TEST(FitWeights, IsDeterministic) {
  const auto samples = SamplesGeneratedWith(KnownWeights(), 6);
  WeightFitOptions options;
  options.max_evaluations_per_start = 300;
  const WeightFitResult a = FitWeights(samples, options);
  const WeightFitResult b = FitWeights(samples, options);
  EXPECT_EQ(a.weights, b.weights);
  EXPECT_EQ(a.evaluations, b.evaluations);
}

TEST(FitWeights, OnlyTheFreeWeightsMove) {
  // The truth differs from Kb in the index finger's weights only; fit those four alone.
  JointWeights truth = PresetWeights(WeightPreset::kBiomechanical);
  truth.segment<4>(4) = Eigen::Vector4d(2.0, 0.2, 4.0, 1.5);
  const auto samples = SamplesGeneratedWith(truth, 12);
  WeightFitOptions options;
  options.free.fill(false);
  for (int j = 4; j < 8; ++j) options.free[j] = true;
  const WeightFitResult fit = FitWeights(samples, options);
  for (int j = 0; j < kNumJoints; ++j) {
    if (!options.free[j]) {
      EXPECT_EQ(fit.weights[j], options.base[j]) << j;
    }
  }
  EXPECT_LT(fit.mean_error_rad, 0.1 * kDeg) << fit.weights.transpose();
  const auto fresh = SamplesGeneratedWith(truth, 7);
  EXPECT_LT(MeanAngularError(fresh, fit.weights, AngularErrorMode::kInPlane), 0.2 * kDeg);
}

TEST(FitWeights, NeverWorseThanItsStartEvenWithATinyBudget) {
  const auto samples = SamplesGeneratedWith(KnownWeights(), 6);
  WeightFitOptions options;
  options.max_evaluations_per_start = 5;
  options.extra_starts.push_back({"mine", JointWeights::Constant(2.0)});
  const WeightFitResult fit = FitWeights(samples, options);
  ASSERT_EQ(fit.runs.size(), 4u);
  for (const WeightFitRun& run : fit.runs) {
    EXPECT_LE(run.final_error_rad, run.initial_error_rad) << run.name;
    EXPECT_EQ(run.status, SolverStatus::kIterationLimit) << run.name;
    EXPECT_LE(run.evaluations, 6) << run.name;
  }
}

TEST(FitWeights, StopsWhenAsked) {
  const auto samples = SamplesGeneratedWith(KnownWeights(), 6);
  WeightFitOptions options;
  int polls = 0;
  options.should_stop = [&] { return ++polls > 20; };
  const WeightFitResult fit = FitWeights(samples, options);
  EXPECT_TRUE(fit.stopped);
  EXPECT_EQ(fit.runs.size(), 1u);
  EXPECT_LE(fit.evaluations, 22);
}

TEST(FitWeights, ParallelEvaluationGivesTheSameFit) {
  const auto samples = SamplesGeneratedWith(KnownWeights(), 6);
  WeightFitOptions options;
  options.max_evaluations_per_start = 200;
  const WeightFitResult serial = FitWeights(samples, options);
  options.parallel_for = [](int count, const std::function<void(int)>& body) {
    for (int i = count - 1; i >= 0; --i) body(i);  // another order: the result must not care
  };
  const WeightFitResult reordered = FitWeights(samples, options);
  EXPECT_EQ(serial.weights, reordered.weights);
  EXPECT_EQ(serial.mean_error_rad, reordered.mean_error_rad);
}

TEST(FitWeights, RejectsWhatItCannotFit) {
  auto samples = SamplesGeneratedWith(KnownWeights(), 3);
  WeightFitOptions options;
  options.free.fill(false);
  EXPECT_THROW(FitWeights(samples, options), GraspError);
  EXPECT_THROW(FitWeights({}), GraspError);
  samples[1].condition.model = GraspModel::kVirtualFinger;
  try {
    FitWeights(samples);
    FAIL();
  } catch (const IndexedGraspError& e) {
    EXPECT_EQ(e.field(), "samples[1].condition.model");
    EXPECT_EQ(e.index(), 1);
    EXPECT_EQ(e.item_field(), "condition.model");
  }
  samples[1].condition.model = GraspModel::kMinimumTorque;
  samples[2].condition.w_ext.setZero();
  samples[2].condition.grip_force_n.reset();
  try {
    FitWeights(samples);
    FAIL();
  } catch (const IndexedGraspError& e) {
    EXPECT_EQ(e.field(), "samples[2]");
    EXPECT_EQ(e.index(), 2);
    EXPECT_EQ(e.item_field(), "");
  }
}

}  // namespace
}  // namespace grasp
