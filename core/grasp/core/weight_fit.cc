#include "grasp/core/weight_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <nlopt.h>

#include "grasp/core/contact_plane.h"
#include "grasp/core/grasp_error.h"
#include "grasp/core/nlopt_status.h"
#include "grasp/core/soft_finger.h"

namespace grasp {
namespace {

using Matrix12x3 = Eigen::Matrix<double, kNumJoints, 3>;

// What a sample's predictions need, computed once: K changes only the solve.
struct PreparedSample {
  ContactPlane plane;
  MinTorqueProblem problem;
  Matrix12x3 B;    // J^T E
  JointTorques a;  // J^T t_v
  std::optional<double> grip_force_n;
  GripForceSearchOptions search;
  ContactForces observed;
};

PreparedSample Prepare(const WeightFitSample& sample) {
  const GraspCondition& c = sample.condition;
  PreparedSample p;
  p.plane = ComputeContactPlane(c.contacts);
  p.problem = MakeMinTorqueProblem(c.contacts, sample.J, JointWeights::Ones(), c.w_ext);
  p.B = sample.J.transpose() * p.problem.E;
  p.a = sample.J.transpose() * p.problem.t_v;
  p.grip_force_n = c.grip_force_n;
  p.search = c.search;
  p.observed = sample.observed;
  return p;
}

InternalForceCoordinates Solve(const PreparedSample& s, const JointWeights& k) {
  if (s.grip_force_n) {
    MinTorqueProblem problem = s.problem;
    problem.k = k;
    problem.k_negative = k;
    return SolveMinTorqueAtGripForce(problem, *s.grip_force_n, s.search).y;
  }
  // The normal equations of min |K (B y + a)|: 3x3, positive definite for positive K and a
  // full-rank B (checked when the fit starts).
  const Matrix12x3 A = k.asDiagonal() * s.B;
  const Matrix3 N = A.transpose() * A;
  return N.ldlt().solve(-(A.transpose() * (k.asDiagonal() * s.a)));
}

struct ErrorTotals {
  std::vector<FingerAngularErrors> errors;
  double mean{0.0};
  double mean_square{0.0};
  int count{0};
};

ErrorTotals Evaluate(const std::vector<PreparedSample>& samples, const JointWeights& k, AngularErrorMode mode,
                     const std::function<void(int, const std::function<void(int)>&)>& parallel_for) {
  ErrorTotals totals;
  totals.errors.resize(samples.size());
  const auto body = [&](int i) {
    const PreparedSample& s = samples[i];
    const ContactForces t = s.problem.t_v + s.problem.E * Solve(s, k);
    totals.errors[i] = ComputeAngularErrors(s.plane, s.observed, t, mode);
  };
  const int n = static_cast<int>(samples.size());
  if (parallel_for) {
    parallel_for(n, body);
  } else {
    for (int i = 0; i < n; ++i) body(i);
  }
  double sum = 0.0, sum_squares = 0.0;  // in sample order: the same whatever ran in parallel
  for (const FingerAngularErrors& e : totals.errors) {
    for (const std::optional<double>& angle : e) {
      if (angle) {
        sum += *angle;
        sum_squares += *angle * *angle;
        ++totals.count;
      }
    }
  }
  totals.mean = totals.count > 0 ? sum / totals.count : std::numeric_limits<double>::quiet_NaN();
  totals.mean_square = totals.count > 0 ? sum_squares / totals.count : totals.mean;
  return totals;
}

// The search space of one run: log-weights of the free joints relative to the start. With every
// weight free the last one is set so that the sum of log-weights (the geometric mean) stays.
struct Run {
  const std::vector<PreparedSample>* samples;
  const WeightFitOptions* options;
  std::vector<int> optimised;  // joints with a parameter
  int dependent{-1};           // the joint set by the geometric mean, or -1
  JointWeights start;
  nlopt_opt opt{nullptr};
  int evaluations{0};
  bool stopped{false};
  bool smooth_phase{false};  // minimising the mean squared error (phase 1) instead of the mean
  double best_value{std::numeric_limits<double>::infinity()};
  JointWeights best{JointWeights::Ones()};

  JointWeights WeightsAt(const double* x) const {
    JointWeights k = start;
    double shift = 0.0;
    for (size_t i = 0; i < optimised.size(); ++i) {
      k[optimised[i]] = start[optimised[i]] * std::exp(x[i]);
      shift += x[i];
    }
    if (dependent >= 0) k[dependent] = start[dependent] * std::exp(-shift);
    return k;
  }
};

double RunObjective(unsigned n, const double* x, double* grad, void* data) {
  (void)grad;  // derivative-free
  auto* run = static_cast<Run*>(data);
  if (run->stopped || (run->options->should_stop && run->options->should_stop())) {
    run->stopped = true;
    nlopt_force_stop(run->opt);
    return run->best_value;
  }
  std::vector<double> bounded(x, x + n);
  for (double& xi : bounded) xi = std::clamp(xi, -run->options->max_log_change, run->options->max_log_change);
  const JointWeights k = run->WeightsAt(bounded.data());
  const ErrorTotals totals = Evaluate(*run->samples, k, run->options->angle_mode, run->options->parallel_for);
  ++run->evaluations;
  // Whatever the phase minimises, the run keeps the point of least mean error.
  if (totals.mean < run->best_value) {
    run->best_value = totals.mean;
    run->best = k;
  }
  return run->smooth_phase ? totals.mean_square : totals.mean;
}

double GeometricMean(const JointWeights& k) { return std::exp(k.array().log().mean()); }

}  // namespace

WeightFitSample MakeWeightFitSample(const GraspCondition& condition, const ContactForces& observed) {
  ValidateGraspCondition(condition);
  WeightFitSample sample;
  sample.condition = condition;
  sample.posture = PostureOf(condition);
  sample.J = ComputeHandJacobian(condition.hand, sample.posture, condition.contacts);
  sample.observed = observed;
  return sample;
}

double MeanAngularError(const std::vector<WeightFitSample>& samples, const JointWeights& k,
                        AngularErrorMode mode, AngularErrorSummary* summary) {
  std::vector<PreparedSample> prepared;
  prepared.reserve(samples.size());
  for (const WeightFitSample& s : samples) prepared.push_back(Prepare(s));
  const ErrorTotals totals = Evaluate(prepared, k, mode, {});
  if (summary != nullptr) *summary = SummariseAngularErrors(totals.errors);
  return totals.mean;
}

WeightFitResult FitWeights(const std::vector<WeightFitSample>& samples, const WeightFitOptions& options) {
  if (samples.empty()) throw GraspError("samples", "need at least one sample");
  ValidateWeights(options.base, "base");
  std::vector<PreparedSample> prepared;
  prepared.reserve(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    const GraspCondition& c = samples[i].condition;
    const int index = static_cast<int>(i);
    if (c.model != GraspModel::kMinimumTorque) {
      throw IndexedGraspError("samples", index, "condition.model",
                              "weights are fitted to minimum-torque predictions only");
    }
    if (HasSoftContacts(c.contacts)) {
      throw IndexedGraspError("samples", index, "condition.contacts", "the fit supports hard-finger contacts only");
    }
    if (!c.grip_force_n && c.w_ext.isZero(0.0)) {
      throw IndexedGraspError("samples", index, "",
                              "with neither a grip force nor a load the minimum-torque forces are zero "
                              "and have no direction to compare");
    }
    if (!samples[i].observed.allFinite()) throw IndexedGraspError("samples", index, "observed", "must be finite");
    prepared.push_back(Prepare(samples[i]));
    const Eigen::JacobiSVD<Matrix12x3> svd(prepared.back().B);
    const Vector3 s = svd.singularValues();
    if (!(s[2] > 1e-12 * s[0])) {
      throw IndexedGraspError("samples", index, "",
                              "J^T E has rank below 3: an internal force costs no torque in this posture");
    }
  }
  std::vector<int> free_joints;
  for (int j = 0; j < kNumJoints; ++j) {
    if (options.free[j]) free_joints.push_back(j);
  }
  if (free_joints.empty()) throw GraspError("free", "no weight is free");
  if (options.max_evaluations_per_start < 1) {
    throw GraspError("max_evaluations_per_start", Describe("must be >= 1, got ", options.max_evaluations_per_start));
  }

  std::vector<WeightFitStart> starts = {
      {"Kb", PresetWeights(WeightPreset::kBiomechanical)},
      {"Kh", PresetWeights(WeightPreset::kHeuristic)},
      {"uniform", JointWeights::Constant(GeometricMean(options.base))}};
  for (const WeightFitStart& extra : options.extra_starts) starts.push_back(extra);
  for (size_t s = 0; s < starts.size(); ++s) {
    ValidateWeights(starts[s].weights, Describe("starts[", s, "]"));
  }

  const bool all_free = free_joints.size() == static_cast<size_t>(kNumJoints);
  WeightFitResult result;
  for (const WeightFitStart& start : starts) {
    Run run;
    run.samples = &prepared;
    run.options = &options;
    run.optimised = free_joints;
    if (all_free) {
      run.dependent = free_joints.back();
      run.optimised.pop_back();
    }
    run.start = options.base;
    for (int j : free_joints) run.start[j] = start.weights[j];

    WeightFitRun report;
    report.name = start.name;
    report.initial = run.start;
    const ErrorTotals initial = Evaluate(prepared, run.start, options.angle_mode, options.parallel_for);
    if (initial.count == 0) throw GraspError("samples", "no sample has a defined angular error");
    report.initial_error_rad = initial.mean;
    run.best_value = initial.mean;
    run.best = run.start;

    const unsigned n = static_cast<unsigned>(run.optimised.size());
    nlopt_result outcome = NLOPT_SUCCESS;
    if (n > 0) {
      // Rounds of two phases from the best point so far, until the budget is spent or a round
      // gains nothing: Brent's principal-axis method (PRAXIS), which learns the valleys of this
      // ill-conditioned problem, on the mean squared error (smooth where the mean error has a kink
      // at zero), then Sbplx on the mean error itself. (Measured on forces generated with known
      // weights, PRAXIS got 3 to 30 times closer within the same budget than BOBYQA, NEWUOA or
      // COBYLA.) PRAXIS draws random numbers from NLopt's generator, which is thread-local: it is
      // seeded per run, so that a fit is deterministic.
      std::vector<double> x(n, 0.0);
      const int budget = options.max_evaluations_per_start;
      nlopt_srand(static_cast<unsigned long>(1 + result.runs.size()));
      bool round_hit_limit = false;
      for (int round = 0; !run.stopped && run.evaluations < budget; ++round) {
        const double round_start = run.best_value;
        round_hit_limit = false;
        for (int phase = 0; phase < 2 && !run.stopped; ++phase) {
          const int remaining = budget - run.evaluations;
          const int phase_budget = std::min(remaining, std::max(1, phase == 0 ? budget / 3 : budget / 6));
          if (phase_budget <= 0) break;
          run.smooth_phase = phase == 0;
          nlopt_opt opt = nlopt_create(phase == 0 ? NLOPT_LN_PRAXIS : NLOPT_LN_SBPLX, n);
          run.opt = opt;
          nlopt_set_min_objective(opt, RunObjective, &run);
          std::vector<double> lower(n, -options.max_log_change), upper(n, options.max_log_change);
          nlopt_set_lower_bounds(opt, lower.data());
          nlopt_set_upper_bounds(opt, upper.data());
          std::vector<double> step(n, phase == 0 ? 0.5 / (1 + round) : 0.05);
          nlopt_set_initial_step(opt, step.data());
          nlopt_set_xtol_abs1(opt, 1e-8);
          nlopt_set_ftol_abs(opt, phase == 0 ? 1e-16 : 1e-12);
          nlopt_set_maxeval(opt, phase_budget);
          for (unsigned i = 0; i < n; ++i) {
            x[i] = std::clamp(std::log(run.best[run.optimised[i]] / run.start[run.optimised[i]]),
                              -options.max_log_change, options.max_log_change);
          }
          double value = 0.0;
          outcome = nlopt_optimize(opt, x.data(), &value);
          nlopt_destroy(opt);
          round_hit_limit = round_hit_limit || outcome == NLOPT_MAXEVAL_REACHED;
        }
        if (!(run.best_value < round_start - 1e-12)) break;  // converged: a round gained nothing
      }
      // Converged when the last round's searches stopped on their own tolerances.
      if (!run.stopped) outcome = round_hit_limit ? NLOPT_MAXEVAL_REACHED : NLOPT_XTOL_REACHED;
    }
    report.fitted = run.best;
    report.final_error_rad = run.best_value;
    report.evaluations = run.evaluations + 1;
    report.status = run.stopped ? SolverStatus::kFailure : SolverStatusOf(outcome);
    result.evaluations += report.evaluations;
    result.runs.push_back(report);
    if (run.stopped) {
      result.stopped = true;
      break;
    }
  }
  for (size_t r = 1; r < result.runs.size(); ++r) {
    if (result.runs[r].final_error_rad < result.runs[result.best_run].final_error_rad) {
      result.best_run = static_cast<int>(r);
    }
  }
  result.weights = result.runs[result.best_run].fitted;
  const ErrorTotals best = Evaluate(prepared, result.weights, options.angle_mode, options.parallel_for);
  result.mean_error_rad = best.mean;
  result.summary = SummariseAngularErrors(best.errors);
  return result;
}

}  // namespace grasp
