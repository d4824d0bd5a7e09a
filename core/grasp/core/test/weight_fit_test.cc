// Fitting K to observed forces: on forces the model itself generated with a known K, the fit must
// find weights whose predictions match them; no run may end worse than its start.
#include "grasp/core/experiment/weight_fit.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <thread>

#include "grasp/core/grasp_error.h"
#include "grasp/core/statics/contact_plane.h"
#include "grasp/core/statics/external_wrench.h"

namespace grasp::core {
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

// The mean angular error of predicting the samples with weights k by the core's prediction path,
// as EvaluateConditions does: PredictGraspWithJacobian at the sample's posture and J.
double PredictionError(const std::vector<WeightFitSample>& samples, const JointWeights& k) {
  double sum = 0.0;
  int count = 0;
  for (const WeightFitSample& sample : samples) {
    GraspCondition c = sample.condition;
    c.weights = k;
    c.weights_negative.reset();
    const Prediction p = PredictGraspWithJacobian(c, sample.posture, sample.J);
    for (const std::optional<double>& e :
         ComputeAngularErrors(ComputeContactPlane(c.contacts), sample.observed, p.solution.forces,
                              AngularErrorMode::kInPlane)) {
      if (e) {
        sum += *e;
        ++count;
      }
    }
  }
  return sum / count;
}

// Every run: inside its bounds, its errors those of its predictions, and where it says converged
// no single weight's change by e^+-h (h = 1e-2 .. 1e-6) lowers the error of the predictions.
void ExpectHonestRuns(const std::vector<WeightFitSample>& samples, const WeightFitOptions& options,
                      const WeightFitResult& fit) {
  const bool all_free =
      std::all_of(options.free.begin(), options.free.end(), [](bool f) { return f; });
  for (const WeightFitRun& run : fit.runs) {
    const Eigen::ArrayXd z = (run.fitted.array() / run.initial.array()).log();
    EXPECT_LE(z.abs().maxCoeff(), options.max_log_change + 1e-12)
        << run.name << ": " << z.transpose();
    EXPECT_NEAR(run.initial_error_rad, PredictionError(samples, run.initial), 1e-12) << run.name;
    EXPECT_NEAR(run.final_error_rad, PredictionError(samples, run.fitted), 1e-12) << run.name;
    if (run.status != SolverStatus::kConverged) continue;
    for (int j = 0; j < kNumJoints; ++j) {
      if (!options.free[j]) continue;
      for (double h : {1e-2, 1e-3, 1e-4, 1e-5, 1e-6}) {
        for (double sign : {1.0, -1.0}) {
          JointWeights k = run.fitted;
          k[j] *= std::exp(sign * h);
          if (all_free)
            k *= std::exp((run.initial.array().log().sum() - k.array().log().sum()) / kNumJoints);
          if (((k.array() / run.initial.array()).log().abs() > options.max_log_change).any())
            continue;
          EXPECT_GE(PredictionError(samples, k), run.final_error_rad - 1e-12)
              << run.name << " converged, but weight " << j << " times e^" << sign * h
              << " is better";
        }
      }
    }
  }
}

TEST(FitWeights, MeanAngularErrorIsZeroAtTheGeneratingWeightsAndAtAnyMultiple) {
  const JointWeights k = KnownWeights();
  const auto samples = SamplesGeneratedWith(k, 9);
  EXPECT_LT(MeanAngularError(samples, k, AngularErrorMode::kInPlane), 1e-7);
  EXPECT_LT(MeanAngularError(samples, 3.7 * k, AngularErrorMode::k3d), 1e-7);
  EXPECT_GT(MeanAngularError(samples, PresetWeights(WeightPreset::kBiomechanical),
                             AngularErrorMode::kInPlane),
            1.0 * kDeg);
}

class FitWeightsRecovery : public ::testing::TestWithParam<std::pair<WeightPreset, unsigned>> {};

TEST_P(FitWeightsRecovery, RecoversThePredictionsOfAKnownK) {
  // Each of Kh's or Kb's weights multiplied by a random factor (log-normal, sd 0.7).
  const JointWeights truth = KnownWeights(GetParam().first, GetParam().second);
  const auto samples = SamplesGeneratedWith(truth, 15);
  // The default budget. (The derivative-free search alone, before the descent by derivatives,
  // needed 6,000 evaluations per start to reach 0.0045 deg on Kb-seed-8.)
  const WeightFitOptions options;
  const WeightFitResult fit = FitWeights(samples, options);
  EXPECT_LT(fit.mean_error_rad, 0.01 * kDeg) << fit.weights.transpose();
  // By derivatives: the best run converged without the derivative-free search, in a few hundred
  // evaluations.
  const WeightFitRun& best = fit.runs[fit.best_run];
  EXPECT_EQ(best.status, SolverStatus::kConverged);
  EXPECT_FALSE(best.derivative_free_search);
  EXPECT_LT(best.evaluations, 1500);
  ExpectHonestRuns(samples, options, fit);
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
  EXPECT_LT(MeanAngularError(fresh, fit.weights, AngularErrorMode::kInPlane), 0.02 * kDeg);
  // The report per finger is the summary of those errors.
  EXPECT_EQ(fit.summary.overall.count(), 3 * 15);
  EXPECT_NEAR(*fit.summary.overall.mean_rad(), fit.mean_error_rad, 1e-15);
}

INSTANTIATE_TEST_SUITE_P(AroundEitherPreset, FitWeightsRecovery,
                         ::testing::Values(std::pair{WeightPreset::kHeuristic, 7u},
                                           std::pair{WeightPreset::kBiomechanical, 8u}),
                         [](const auto& instance) {
                           return std::string(instance.param.first == WeightPreset::kHeuristic
                                                  ? "Kh"
                                                  : "Kb") +
                                  "Seed" + std::to_string(instance.param.second);
                         });

TEST(FitWeights, EveryRunStaysInItsBoundsAndReportsTheErrorOfItsPredictions) {
  // Bounds of a factor 3 around each start, far tighter than the truth's distance: they bind.
  const auto samples = SamplesGeneratedWith(KnownWeights(WeightPreset::kHeuristic, 3), 10);
  WeightFitOptions options;
  options.max_log_change = std::log(3.0);
  options.max_evaluations_per_start = 2000;
  const WeightFitResult fit = FitWeights(samples, options);
  ExpectHonestRuns(samples, options, fit);
  int at_a_bound = 0;
  for (const WeightFitRun& run : fit.runs) {
    at_a_bound += (run.fitted.array() / run.initial.array()).log().abs().maxCoeff() >
                  options.max_log_change - 1e-9;
    EXPECT_NEAR(run.fitted.array().log().sum(), run.initial.array().log().sum(), 1e-9) << run.name;
  }
  EXPECT_GT(at_a_bound, 0) << "the bounds never bound: the test tests nothing";
}

TEST(FitWeights, ConvergedRunsAreCoordinateWiseOptimal) {
  // Six free weights, the truth within reach: the runs converge (on noisy forces they tend to
  // spend the default budget first and say so); check each converged one independently.
  JointWeights truth = PresetWeights(WeightPreset::kBiomechanical);
  WeightFitOptions options;  // default bounds
  options.free.fill(false);
  for (int j : {0, 2, 5, 6, 9, 11}) {
    options.free[j] = true;
    truth[j] *= 1.0 + 0.15 * j;
  }
  const auto samples = SamplesGeneratedWith(truth, 9);
  const WeightFitResult fit = FitWeights(samples, options);
  ExpectHonestRuns(samples, options, fit);
  int converged = 0;
  for (const WeightFitRun& run : fit.runs) converged += run.status == SolverStatus::kConverged;
  EXPECT_GT(converged, 0);
}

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

// Forces generated with `truth`, each finger's direction then turned about the contact plane's
// normal by a seeded Gaussian angle (sd `noise_rad`).
std::vector<WeightFitSample> NoisySamples(const JointWeights& truth, int n, double noise_rad,
                                          unsigned seed) {
  std::vector<WeightFitSample> samples = SamplesGeneratedWith(truth, n);
  std::mt19937 rng(seed);
  std::normal_distribution<double> angle(0.0, noise_rad);
  for (WeightFitSample& s : samples) {
    const Vector3 normal = ComputeContactPlane(s.condition.contacts).normal;
    for (int f = 0; f < kNumFingers; ++f) {
      s.observed.segment<3>(3 * f) =
          Eigen::AngleAxisd(angle(rng), normal) * s.observed.segment<3>(3 * f);
    }
  }
  return samples;
}

TEST(FitWeights, StandardErrorsCoverTheTruthAndGrowWithTheNoise) {
  // Five free weights, all determined by these conditions (the others fixed at the truth's, Kb),
  // 40 conditions, directions turned by 1 deg and by 3 deg of noise. (With the middle finger's
  // second weight free too, or another seed, a weight can wander to its bound along a valley the
  // data hardly see: its standard error is then infinite, and the others', being local, no longer
  // cover the truth.)
  const std::array<int, 5> free = {0, 2, 5, 6, 11};
  JointWeights truth = PresetWeights(WeightPreset::kBiomechanical);
  WeightFitOptions options;
  options.free.fill(false);
  for (int j : free) {
    options.free[j] = true;
    truth[j] *= 1.0 + 0.15 * j;
  }
  std::array<JointWeights, 2> se;
  for (int level = 0; level < 2; ++level) {
    const double noise = (level == 0 ? 1.0 : 3.0) * kDeg;
    const auto samples = NoisySamples(truth, 40, noise, 11);
    const WeightFitResult fit = FitWeights(samples, options);
    // The fit explains the forces about as well as the truth does, a little better (it adapts to
    // the noise).
    EXPECT_LT(fit.mean_error_rad, MeanAngularError(samples, truth, AngularErrorMode::kInPlane));
    ASSERT_TRUE(fit.log_weight_standard_errors.has_value());
    se[level] = *fit.log_weight_standard_errors;
    for (int j = 0; j < kNumJoints; ++j) {
      if (!options.free[j]) {
        EXPECT_EQ(se[level][j], 0.0) << j;
        continue;
      }
      EXPECT_GT(se[level][j], 0.0) << j;
      EXPECT_TRUE(std::isfinite(se[level][j])) << j;
      // Within 3 standard errors of the truth: fails if the errors are too small by a large
      // factor.
      EXPECT_LT(std::abs(std::log(fit.weights[j] / truth[j])), 3.0 * se[level][j])
          << "joint " << j << " noise " << noise / kDeg << " deg: fitted " << fit.weights[j]
          << ", truth " << truth[j] << ", se " << se[level][j];
    }
  }
  // Three times the noise, larger standard errors, roughly in proportion (the fitted point moves
  // too, so not exactly).
  for (int j : free) {
    EXPECT_GT(se[1][j] / se[0][j], 1.5) << j;
    EXPECT_LT(se[1][j] / se[0][j], 4.5) << j;
  }
}

TEST(FitWeights, AWeightTheDataDoNotDetermineHasAnInfiniteStandardError) {
  // The thumb's first weight wanders to its bound on these noisy forces (seed 12): its joint's
  // torque no longer matters there.
  JointWeights truth = PresetWeights(WeightPreset::kBiomechanical);
  WeightFitOptions options;
  options.free.fill(false);
  for (int j : {0, 2, 5, 6, 11}) {
    options.free[j] = true;
    truth[j] *= 1.0 + 0.15 * j;
  }
  const WeightFitResult fit = FitWeights(NoisySamples(truth, 40, 1.0 * kDeg, 12), options);
  ASSERT_TRUE(fit.log_weight_standard_errors.has_value());
  EXPECT_NEAR(std::abs(std::log(fit.weights[0] / fit.runs[fit.best_run].initial[0])),
              options.max_log_change, 1e-9);
  EXPECT_TRUE(std::isinf((*fit.log_weight_standard_errors)[0]));
  for (int j : {2, 5, 6, 11}) EXPECT_TRUE(std::isfinite((*fit.log_weight_standard_errors)[j])) << j;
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
  ASSERT_EQ(fit.runs.size(), 1u);  // the later starts do not run
  EXPECT_EQ(fit.runs[0].status, SolverStatus::kFailure);
  EXPECT_LE(fit.evaluations, 22);
}

void ExpectSameFit(const WeightFitResult& a, const WeightFitResult& b) {
  EXPECT_EQ(a.weights, b.weights);
  EXPECT_EQ(a.mean_error_rad, b.mean_error_rad);
  EXPECT_EQ(a.evaluations, b.evaluations);
  ASSERT_EQ(a.runs.size(), b.runs.size());
  for (size_t r = 0; r < a.runs.size(); ++r) {
    EXPECT_EQ(a.runs[r].fitted, b.runs[r].fitted) << a.runs[r].name;
    EXPECT_EQ(a.runs[r].evaluations, b.runs[r].evaluations) << a.runs[r].name;
    EXPECT_EQ(a.runs[r].status, b.runs[r].status) << a.runs[r].name;
  }
}

TEST(FitWeights, ParallelEvaluationGivesTheSameFit) {
  // Noisy forces, so that the derivative-free search (PRAXIS draws random numbers) runs too.
  const auto samples = NoisySamples(KnownWeights(), 6, 5.0 * kDeg, 3);
  WeightFitOptions options;
  options.max_evaluations_per_start = 200;
  options.stall_evaluations = 30;  // so that the stall rule runs too
  const WeightFitResult serial = FitWeights(samples, options);
  EXPECT_TRUE(std::any_of(serial.runs.begin(), serial.runs.end(),
                          [](const WeightFitRun& run) { return run.derivative_free_search; }));
  options.parallel_for = [](int count, const std::function<void(int)>& body) {
    for (int i = count - 1; i >= 0; --i) body(i);  // another order: the result must not care
  };
  ExpectSameFit(serial, FitWeights(samples, options));
  options.parallel_for = [](int count, const std::function<void(int)>& body) {
    std::vector<std::thread> threads;  // every sample on a thread of its own, all at once
    for (int i = 0; i < count; ++i) threads.emplace_back(body, i);
    for (std::thread& t : threads) t.join();
  };
  ExpectSameFit(serial, FitWeights(samples, options));
}

TEST(FitWeights, AStalledSearchEndsBeforeTheFullOneAndStillTakesTheCoordinateCheck) {
  // Noisy forces: the derivative-free search runs and, against the discontinuities of the mean
  // error, keeps finding small gains far apart.
  const auto samples = NoisySamples(KnownWeights(), 8, 10.0 * kDeg, 5);
  WeightFitOptions options;
  options.max_evaluations_per_start = 1500;
  options.stall_evaluations = 0;  // no stall rule: each start runs to its budget or its check
  const WeightFitResult full = FitWeights(samples, options);
  options.stall_evaluations = options.max_evaluations_per_start;  // a rule that cannot bite
  ExpectSameFit(full, FitWeights(samples, options));
  options.stall_evaluations = 60;
  options.stall_tolerance_rad = 1e-4;
  const WeightFitResult fit = FitWeights(samples, options);
  ExpectHonestRuns(samples, options, fit);  // a converged run's check holds, re-checked
  int stalled = 0;
  for (size_t r = 0; r < fit.runs.size(); ++r) {
    const WeightFitRun& run = fit.runs[r];
    EXPECT_FALSE(full.runs[r].stalled) << run.name;
    EXPECT_LE(run.final_error_rad, run.initial_error_rad) << run.name;
    if (run.evaluations == full.runs[r].evaluations) {  // the rule never bit: the same search
      EXPECT_EQ(run.fitted, full.runs[r].fitted) << run.name;
      EXPECT_FALSE(run.stalled) << run.name;
      continue;
    }
    // It ended on the rule, before the full search did, in the derivative-free search: stalled,
    // or converged where the coordinate check it still took held.
    EXPECT_LT(run.evaluations, full.runs[r].evaluations) << run.name;
    EXPECT_TRUE(run.derivative_free_search) << run.name;
    EXPECT_EQ(run.status, run.stalled ? SolverStatus::kIterationLimit : SolverStatus::kConverged)
        << run.name;
    EXPECT_LE(run.evaluations, options.max_evaluations_per_start) << run.name;
    stalled += run.stalled ? 1 : 0;
  }
  EXPECT_GT(stalled, 0) << "no search stalled: the test tests nothing";
}

TEST(FitWeights, TheStallRuleLeavesTheDescentByDerivativesAlone) {
  // On the model's own forces the best start converges by derivatives before the derivative-free
  // search would run: the tightest rule changes nothing there.
  const auto samples = SamplesGeneratedWith(KnownWeights(), 8);
  WeightFitOptions options;
  options.stall_evaluations = 0;
  const WeightFitResult full = FitWeights(samples, options);
  options.stall_evaluations = 1;
  const WeightFitResult tight = FitWeights(samples, options);
  for (size_t r = 0; r < full.runs.size(); ++r) {
    if (full.runs[r].derivative_free_search) continue;
    EXPECT_EQ(tight.runs[r].fitted, full.runs[r].fitted) << full.runs[r].name;
    EXPECT_EQ(tight.runs[r].evaluations, full.runs[r].evaluations) << full.runs[r].name;
  }
  const WeightFitRun& best = full.runs[full.best_run];
  ASSERT_FALSE(best.derivative_free_search) << "the test tests nothing";
  EXPECT_EQ(tight.weights, full.weights);
}

TEST(FitWeights, RejectsWhatItCannotFit) {
  auto samples = SamplesGeneratedWith(KnownWeights(), 3);
  WeightFitOptions options;
  options.free.fill(false);
  EXPECT_THROW(FitWeights(samples, options), GraspError);
  EXPECT_THROW(FitWeights({}), GraspError);
  options = {};
  options.stall_evaluations = -1;
  EXPECT_THROW(FitWeights(samples, options), GraspError);
  options = {};
  options.stall_tolerance_rad = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(FitWeights(samples, options), GraspError);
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
}  // namespace grasp::core
