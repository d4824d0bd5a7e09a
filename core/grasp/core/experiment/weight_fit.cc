#include "grasp/core/experiment/weight_fit.h"

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <numeric>

#include "grasp/core/grasp_error.h"
#include "grasp/core/models/soft_finger.h"
#include "grasp/core/statics/contact_plane.h"
#include "grasp/core/statics/grip_force.h"

namespace grasp::core {
namespace {

using Matrix12x3 = Eigen::Matrix<double, kNumJoints, 3>;

// What a sample's predictions need, computed once: K changes only the solve.
struct PreparedSample {
  ContactPlane plane;
  MinTorqueProblem problem;
  Matrix12x3 B;  // J^T E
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
  p.grip_force_n = c.grip_force_n;
  p.search = c.search;
  p.observed = sample.observed;
  return p;
}

// The prediction's forces at weights k, by the very solves PredictGraspWithJacobian runs (the
// problem is built once: only its weights depend on k), so that the objective is the error of the
// predictions to rounding.
ContactForces PredictedForces(const PreparedSample& s, const JointWeights& k) {
  MinTorqueProblem problem = s.problem;
  problem.k = k;
  problem.k_negative = k;
  problem.sign_dependent = false;
  const InternalForceCoordinates y =
      s.grip_force_n ? SolveMinTorqueAtGripForce(problem, *s.grip_force_n, s.search).y
                     : SolveMinTorqueUnconstrained(problem);
  return problem.t_v + InternalForces(problem.E, y);
}

struct ErrorTotals {
  std::vector<FingerAngularErrors> errors;
  double mean{0.0};
  double mean_square{0.0};
  int count{0};
};

ErrorTotals Evaluate(
    const std::vector<PreparedSample>& samples, const JointWeights& k, AngularErrorMode mode,
    const std::function<void(int, const std::function<void(int)>&)>& parallel_for) {
  ErrorTotals totals;
  totals.errors.resize(samples.size());
  const auto body = [&](int i) {
    const PreparedSample& s = samples[i];
    const ContactForces t = PredictedForces(s, k);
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

// Owns an NLopt optimiser: destroyed however the scope is left.
using NloptOptimizer = std::unique_ptr<nlopt_opt_s, decltype(&nlopt_destroy)>;

NloptOptimizer MakeOptimizer(nlopt_algorithm algorithm, unsigned n) {
  NloptOptimizer opt(nlopt_create(algorithm, n), &nlopt_destroy);
  if (!opt) throw std::bad_alloc();
  return opt;
}

// One run's search space. The free log-weights relative to the start, z (one per free joint),
// lie in the box |z_j| <= L = max_log_change. With some weights fixed the parameters are z. With
// every weight free the scale is held, sum z = 0, and the box and that plane are reached through
// 11 parameters x in [-2L, 2L] (the 12th is 0): z = clamp(x - c, -L, L) with c such that the z sum
// to 0. That map is continuous, onto the feasible set (z itself, shifted by its last value, is a
// preimage), and the identity up to a shift inside it, so every point a search visits is inside
// the bounds.
struct Run {
  const std::vector<PreparedSample>* samples;
  const WeightFitOptions* options;
  std::vector<int> free_joints;
  bool all_free{false};
  JointWeights start;
  nlopt_opt opt{nullptr};
  int budget{0};  // evaluations allowed
  int evaluations{0};
  bool stopped{false};
  std::exception_ptr error;  // thrown in the objective: rethrown after the search
  bool smooth_phase{false};  // minimising the mean squared error (phase 1) instead of the mean
  double best_value{std::numeric_limits<double>::infinity()};
  std::vector<double> best_z;

  double L() const { return options->max_log_change; }
  unsigned Parameters() const {
    return static_cast<unsigned>(free_joints.size()) - (all_free ? 1 : 0);
  }
  double ParameterBound() const { return L(); }

  std::vector<double> ZAt(const double* x) const {
    const size_t n = free_joints.size();
    std::vector<double> z(n);
    if (!all_free) {
      for (size_t i = 0; i < n; ++i) z[i] = std::clamp(x[i], -L(), L());
      return z;
    }
    std::vector<double> v(x, x + n - 1);
    v.push_back(-std::accumulate(v.begin(), v.end(), 0.0));
    const auto sum_at = [&](double c) {
      double sum = 0.0;
      for (double vi : v) sum += std::clamp(vi - c, -L(), L());
      return sum;
    };
    // sum_at falls from nL to -nL over [min v - L, max v + L]: bisect, then solve exactly on the
    // piece where it is linear.
    double lo = *std::min_element(v.begin(), v.end()) - L(),
           hi = *std::max_element(v.begin(), v.end()) + L();
    for (int iteration = 0; iteration < 200 && hi - lo > 0.0; ++iteration) {
      const double mid = 0.5 * (lo + hi);
      if (mid <= lo || mid >= hi) break;
      (sum_at(mid) > 0.0 ? lo : hi) = mid;
    }
    double c = 0.5 * (lo + hi), inside_sum = 0.0, clamped_sum = 0.0;
    int inside = 0;
    for (double vi : v) {
      if (vi - c >= L()) {
        clamped_sum += L();
      } else if (vi - c <= -L()) {
        clamped_sum -= L();
      } else {
        inside_sum += vi;
        ++inside;
      }
    }
    if (inside > 0) c = (inside_sum + clamped_sum) / inside;
    for (size_t i = 0; i < n; ++i) z[i] = std::clamp(v[i] - c, -L(), L());
    return z;
  }

  // A preimage of z (see above), within the parameter bounds.
  std::vector<double> XOf(const std::vector<double>& z) const {
    std::vector<double> x(Parameters());
    for (size_t i = 0; i < x.size(); ++i) x[i] = z[i];
    return x;
  }

  JointWeights WeightsAt(const std::vector<double>& z) const {
    JointWeights k = start;
    for (size_t i = 0; i < free_joints.size(); ++i)
      k[free_joints[i]] = start[free_joints[i]] * std::exp(z[i]);
    return k;
  }

  // The objective of the current phase at z; the run keeps the point of least mean error.
  double Value(const std::vector<double>& z) {
    const ErrorTotals totals =
        Evaluate(*samples, WeightsAt(z), options->angle_mode, options->parallel_for);
    ++evaluations;
    if (totals.mean < best_value) {
      best_value = totals.mean;
      best_z = z;
    }
    return smooth_phase ? totals.mean_square : totals.mean;
  }

  bool ShouldStop() {
    stopped = stopped || (options->should_stop && options->should_stop());
    return stopped;
  }
};

double RunObjective(unsigned n, const double* x, double* grad, void* data) {
  (void)grad;  // derivative-free
  auto* run = static_cast<Run*>(data);
  if (run->error || run->evaluations >= run->budget || run->ShouldStop()) {
    nlopt_force_stop(run->opt);
    return run->best_value;
  }
  // PRAXIS can propose a non-finite point (its line search through the infinite values NLopt
  // gives it beyond the bounds): no such weights, and NaN, which compares as no better, keeps its
  // line search going where infinity would not.
  if (!std::all_of(x, x + n, [](double xi) { return std::isfinite(xi); })) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  try {
    return run->Value(run->ZAt(x));
  } catch (...) {  // no exception may cross NLopt's C code
    run->error = std::current_exception();
    nlopt_force_stop(run->opt);
    return run->best_value;
  }
}

// The steps of the convergence check, in log-weight: each free weight alone multiplied by e^h
// and by e^-h (with every weight free, all then rescaled to the start's geometric mean, which
// changes no prediction), for each h.
constexpr double kCoordinateSteps[] = {1e-2, 1e-3, 1e-4, 1e-5, 1e-6};
// What counts as lowering the mean error, rad: above the rounding of its evaluation.
constexpr double kImprovementRad = 1e-13;

// Coordinate (compass) search from the best point: takes every feasible coordinate step that
// lowers the mean error, from the largest step to the smallest, until none does (true) or the
// budget or a stop ends it (false).
bool PolishByCoordinateSteps(Run& run) {
  run.smooth_phase = false;
  const size_t n = run.free_joints.size();
  for (double h : kCoordinateSteps) {
    for (bool improved = true; improved;) {
      improved = false;
      for (size_t j = 0; j < n; ++j) {
        for (double sign : {1.0, -1.0}) {
          std::vector<double> z = run.best_z;
          bool feasible = true;
          for (size_t i = 0; i < n; ++i) {
            z[i] += sign * h *
                    ((i == j ? 1.0 : 0.0) - (run.all_free ? 1.0 / static_cast<double>(n) : 0.0));
            feasible = feasible && std::abs(z[i]) <= run.L();
          }
          if (!feasible) continue;
          if (run.evaluations >= run.budget || run.ShouldStop()) return false;
          const double before = run.best_value;
          run.Value(z);
          improved = improved || run.best_value < before - kImprovementRad;
        }
      }
    }
  }
  return true;
}

double GeometricMean(const JointWeights& k) { return std::exp(k.array().log().mean()); }

}  // namespace

WeightFitSample MakeWeightFitSample(const GraspCondition& condition,
                                    const ContactForces& observed) {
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

WeightFitResult FitWeights(const std::vector<WeightFitSample>& samples,
                           const WeightFitOptions& options) {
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
      throw IndexedGraspError("samples", index, "condition.contacts",
                              "the fit supports hard-finger contacts only");
    }
    if (!c.grip_force_n && c.w_ext.isZero(0.0)) {
      throw IndexedGraspError(
          "samples", index, "",
          "with neither a grip force nor a load the minimum-torque forces are zero "
          "and have no direction to compare");
    }
    if (!samples[i].observed.allFinite())
      throw IndexedGraspError("samples", index, "observed", "must be finite");
    prepared.push_back(Prepare(samples[i]));
    const Eigen::JacobiSVD<Matrix12x3> svd(prepared.back().B);
    const Vector3 s = svd.singularValues();
    if (!(s[2] > 1e-12 * s[0])) {
      throw IndexedGraspError(
          "samples", index, "",
          "J^T E has rank below 3: an internal force costs no torque in this posture");
    }
  }
  std::vector<int> free_joints;
  for (int j = 0; j < kNumJoints; ++j) {
    if (options.free[j]) free_joints.push_back(j);
  }
  if (free_joints.empty()) throw GraspError("free", "no weight is free");
  if (options.max_evaluations_per_start < 1) {
    throw GraspError("max_evaluations_per_start",
                     Describe("must be >= 1, got ", options.max_evaluations_per_start));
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
    run.free_joints = free_joints;
    run.all_free = all_free;
    run.start = options.base;
    for (int j : free_joints) run.start[j] = start.weights[j];

    WeightFitRun report;
    report.name = start.name;
    report.initial = run.start;
    const ErrorTotals initial =
        Evaluate(prepared, run.start, options.angle_mode, options.parallel_for);
    if (initial.count == 0) throw GraspError("samples", "no sample has a defined angular error");
    report.initial_error_rad = initial.mean;
    run.best_value = initial.mean;
    run.best_z.assign(free_joints.size(), 0.0);

    const unsigned n = run.Parameters();
    const int budget = options.max_evaluations_per_start;
    run.budget = budget;
    bool converged = n == 0;
    if (n > 0) {
      // Rounds of two phases from the best point so far, until the budget is spent or a round
      // gains nothing: Brent's principal-axis method (PRAXIS), which learns the valleys of this
      // ill-conditioned problem, on the mean squared error (smooth where the mean error has a kink
      // at zero), then Sbplx on the mean error itself. (Measured on forces generated with known
      // weights, PRAXIS got 3 to 30 times closer within the same budget than BOBYQA, NEWUOA or
      // COBYLA.) PRAXIS draws random numbers from NLopt's generator, which is thread-local: it is
      // seeded per run, so that a fit is deterministic. Then the coordinate check: converged only
      // where no coordinate step lowers the error; where one does, it is taken and the rounds go
      // on from there.
      nlopt_srand(static_cast<unsigned long>(1 + result.runs.size()));
      const std::vector<double> lower(n, -run.ParameterBound()), upper(n, run.ParameterBound());
      for (int round = 0; !run.stopped && run.evaluations < budget; ++round) {
        const double round_start = run.best_value;
        for (int phase = 0; phase < 2 && !run.stopped; ++phase) {
          const int remaining = budget - run.evaluations;
          const int phase_budget =
              std::min(remaining, std::max(1, phase == 0 ? budget / 3 : budget / 6));
          if (phase_budget <= 0) break;
          run.smooth_phase = phase == 0;
          const NloptOptimizer opt =
              MakeOptimizer(phase == 0 ? NLOPT_LN_PRAXIS : NLOPT_LN_SBPLX, n);
          run.opt = opt.get();
          nlopt_set_min_objective(opt.get(), RunObjective, &run);
          nlopt_set_lower_bounds(opt.get(), lower.data());
          nlopt_set_upper_bounds(opt.get(), upper.data());
          const std::vector<double> step(n, phase == 0 ? 0.5 / (1 + round) : 0.05);
          nlopt_set_initial_step(opt.get(), step.data());
          nlopt_set_xtol_abs1(opt.get(), 1e-8);
          nlopt_set_ftol_abs(opt.get(), phase == 0 ? 1e-16 : 1e-12);
          nlopt_set_maxeval(opt.get(), phase_budget);
          std::vector<double> x = run.XOf(run.best_z);
          double value = 0.0;
          // Its status is not the run's: the coordinate check below judges the point.
          (void)nlopt_optimize(opt.get(), x.data(), &value);
          run.opt = nullptr;
          if (run.error) std::rethrow_exception(run.error);
        }
        if (run.stopped || run.best_value < round_start - 1e-12) continue;  // the rounds still gain
        const double before_polish = run.best_value;
        converged = PolishByCoordinateSteps(run);
        if (!converged || !(run.best_value < before_polish - kImprovementRad)) break;
        converged = false;  // a coordinate step gained: search on from there
      }
    }
    report.fitted = run.WeightsAt(run.best_z);
    report.final_error_rad = run.best_value;
    report.evaluations = run.evaluations + 1;
    // Not converged and not stopped: the budget ran out.
    report.status = run.stopped ? SolverStatus::kFailure
                    : converged ? SolverStatus::kConverged
                                : SolverStatus::kIterationLimit;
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
  const ErrorTotals best =
      Evaluate(prepared, result.weights, options.angle_mode, options.parallel_for);
  result.mean_error_rad = best.mean;
  result.summary = SummariseAngularErrors(best.errors);
  return result;
}

}  // namespace grasp::core
