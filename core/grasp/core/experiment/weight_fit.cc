#include "grasp/core/experiment/weight_fit.h"

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <numbers>
#include <numeric>

#include "grasp/core/grasp_error.h"
#include "grasp/core/models/min_torque_sensitivity.h"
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

// The prediction at weights k, by the very solves PredictGraspWithJacobian runs (the problem is
// built once: only its weights depend on k), so that the objective is the error of the
// predictions to rounding; with `sensitivity`, also dy/d ln k where it exists.
ContactForces PredictedForces(const PreparedSample& s, const JointWeights& k,
                              std::optional<InternalForceWeightJacobian>* sensitivity = nullptr) {
  MinTorqueProblem problem = s.problem;
  problem.k = k;
  problem.k_negative = k;
  problem.sign_dependent = false;
  const InternalForceCoordinates y =
      s.grip_force_n ? SolveMinTorqueAtGripForce(problem, *s.grip_force_n, s.search).y
                     : SolveMinTorqueUnconstrained(problem);
  if (sensitivity != nullptr) *sensitivity = MinTorqueWeightSensitivity(problem, y, s.grip_force_n);
  return problem.t_v + InternalForces(problem.E, y);
}

struct ErrorTotals {
  std::vector<FingerAngularErrors> errors;
  double mean{0.0};
  double mean_square{0.0};
  int count{0};
  // With derivatives asked for: every defined finger error as a residual (AngularResidual, in
  // sample and finger order) and its derivatives with respect to the 12 log-weights; `jacobian`
  // is unset where some derivative does not exist (a kink).
  Eigen::VectorXd residuals;
  std::optional<Eigen::MatrixXd> jacobian;
};

// One sample's residuals and their rows of the Jacobian.
struct SampleResiduals {
  std::array<std::optional<AngularResidual>, kNumFingers> residuals;
  std::optional<Eigen::Matrix<double, kNumFingers, kNumJoints>> rows;
};

ErrorTotals Evaluate(const std::vector<PreparedSample>& samples, const JointWeights& k,
                     AngularErrorMode mode,
                     const std::function<void(int, const std::function<void(int)>&)>& parallel_for,
                     bool with_derivatives = false) {
  ErrorTotals totals;
  totals.errors.resize(samples.size());
  std::vector<SampleResiduals> residuals(with_derivatives ? samples.size() : 0);
  const auto body = [&](int i) {
    const PreparedSample& s = samples[i];
    std::optional<InternalForceWeightJacobian> dy;
    const ContactForces t = PredictedForces(s, k, with_derivatives ? &dy : nullptr);
    totals.errors[i] = ComputeAngularErrors(s.plane, s.observed, t, mode);
    if (!with_derivatives) return;
    SampleResiduals& r = residuals[i];
    Eigen::Matrix<double, kNumFingers, kNumJoints> rows;
    for (Finger f : kAllFingers) {
      const int fi = FingerIndex(f);
      r.residuals[fi] =
          ComputeAngularResidual(s.plane, FingerForce(s.observed, f), FingerForce(t, f), mode);
      if (dy && r.residuals[fi]) {
        rows.row(fi) =
            r.residuals[fi]->gradient.transpose() * (s.problem.E.middleRows<3>(3 * fi) * *dy);
      }
    }
    if (dy) r.rows = rows;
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
  if (with_derivatives) {
    int m = 0;
    bool all_rows = true;
    for (const SampleResiduals& r : residuals) {
      all_rows = all_rows && r.rows.has_value();
      for (const std::optional<AngularResidual>& ri : r.residuals) m += ri ? 1 : 0;
    }
    totals.residuals.resize(m);
    if (all_rows) totals.jacobian.emplace(m, kNumJoints);
    int row = 0;
    for (const SampleResiduals& r : residuals) {
      for (int fi = 0; fi < kNumFingers; ++fi) {
        if (!r.residuals[fi]) continue;
        totals.residuals[row] = r.residuals[fi]->value_rad;
        if (all_rows) totals.jacobian->row(row) = r.rows->row(fi);
        ++row;
      }
    }
  }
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
// 11 parameters x in [-L, L] (the 12th is 0): z = clamp(x - c, -L, L) with c such that the z sum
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
  // The last descent by derivatives ended where a step shorter than kDiscontinuityStep raised
  // its objective by a jump: a prediction switched between local minima of its solve there (the
  // minimum-torque forces at a grip force are discontinuous in K where two local minima cost the
  // same).
  bool met_discontinuity{false};
  bool smooth_phase{false};  // minimising the mean squared error (phase 1) instead of the mean
  double best_value{std::numeric_limits<double>::infinity()};
  std::vector<double> best_z;
  // The derivative-free search's progress (WeightFitOptions::stall_evaluations): watched once it
  // runs; the best mean error when it last fell by more than the tolerance, and the evaluations
  // then.
  bool watch_stall{false};
  double stall_reference{0.0};
  int last_gain{0};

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

  // Counts an evaluation of mean error `mean` at z; the run keeps the point of least mean error.
  void Record(double mean, const std::vector<double>& z) {
    ++evaluations;
    if (mean < best_value) {
      best_value = mean;
      best_z = z;
    }
    if (best_value < stall_reference - options->stall_tolerance_rad) NoteProgress();
  }

  // From here on a stall ends the search (the derivative-free search starts).
  void WatchForStall() {
    watch_stall = true;
    NoteProgress();
  }

  void NoteProgress() {
    stall_reference = best_value;
    last_gain = evaluations;
  }

  bool Stalled() const {
    return watch_stall && options->stall_evaluations > 0 &&
           evaluations - last_gain >= options->stall_evaluations;
  }

  // The objective of the current phase at z.
  double Value(const std::vector<double>& z) {
    const ErrorTotals totals =
        Evaluate(*samples, WeightsAt(z), options->angle_mode, options->parallel_for);
    Record(totals.mean, z);
    return smooth_phase ? totals.mean_square : totals.mean;
  }

  // The same with the residuals and their derivatives (Evaluate's `with_derivatives`).
  ErrorTotals Linearise(const std::vector<double>& z) {
    ErrorTotals totals =
        Evaluate(*samples, WeightsAt(z), options->angle_mode, options->parallel_for, true);
    Record(totals.mean, z);
    return totals;
  }

  bool OutOfBudget() { return evaluations >= budget || ShouldStop(); }
  // What ends the derivative-free search's rounds and polish: the budget, a stop or a stall.
  bool SearchEnds() { return OutOfBudget() || Stalled(); }

  bool ShouldStop() {
    stopped = stopped || (options->should_stop && options->should_stop());
    return stopped;
  }
};

double RunObjective(unsigned n, const double* x, double* grad, void* data) {
  (void)grad;  // derivative-free
  auto* run = static_cast<Run*>(data);
  if (run->error || run->SearchEnds()) {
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

// The point z + sign h (e_j, less the mean with every weight free) when it is inside the bounds.
std::optional<std::vector<double>> CoordinateStep(const Run& run, size_t j, double sign, double h) {
  const size_t n = run.free_joints.size();
  std::vector<double> z = run.best_z;
  for (size_t i = 0; i < n; ++i) {
    z[i] += sign * h * ((i == j ? 1.0 : 0.0) - (run.all_free ? 1.0 / static_cast<double>(n) : 0.0));
    if (std::abs(z[i]) > run.L()) return std::nullopt;
  }
  return z;
}

// Coordinate (compass) search from the best point: takes every feasible coordinate step that
// lowers the mean error, from the largest step to the smallest, until none does (true) or the
// budget, a stop or a stall ends it (false).
bool PolishByCoordinateSteps(Run& run) {
  run.smooth_phase = false;
  const size_t n = run.free_joints.size();
  for (double h : kCoordinateSteps) {
    for (bool improved = true; improved;) {
      improved = false;
      for (size_t j = 0; j < n; ++j) {
        for (double sign : {1.0, -1.0}) {
          const std::optional<std::vector<double>> z = CoordinateStep(run, j, sign, h);
          if (!z) continue;
          if (run.SearchEnds()) return false;
          const double before = run.best_value;
          run.Value(*z);
          improved = improved || run.best_value < before - kImprovementRad;
        }
      }
    }
  }
  return true;
}

enum class CheckEnd { kHolds, kGained, kOutOfBudget };

// The coordinate check alone, every step from the best point z0: kGained at the first that lowers
// the mean error by more than kImprovementRad (the run's best point is then that step);
// kHolds when none does, the run's best point then z0 itself (a step that lowered it by less is
// not taken, so that the point reported is the point checked).
CheckEnd CheckCoordinateSteps(Run& run) {
  const std::vector<double> z0 = run.best_z;
  const double value0 = run.best_value;
  const double gain_below = value0 - kImprovementRad;
  for (double h : kCoordinateSteps) {
    for (size_t j = 0; j < run.free_joints.size(); ++j) {
      for (double sign : {1.0, -1.0}) {
        const std::optional<std::vector<double>> z = CoordinateStep(run, j, sign, h);
        if (!z) continue;
        if (run.OutOfBudget()) return CheckEnd::kOutOfBudget;
        const double value = Evaluate(*run.samples, run.WeightsAt(*z), run.options->angle_mode,
                                      run.options->parallel_for)
                                 .mean;
        if (value < gain_below) {  // the first step that gains: descend on from there
          run.Record(value, *z);
          return CheckEnd::kGained;
        }
        ++run.evaluations;
      }
    }
  }
  run.best_z = z0;
  run.best_value = value0;
  return CheckEnd::kHolds;
}

enum class DescentEnd {
  kSettled,       // no damped step lowers the objective any more
  kNoDerivative,  // a prediction's derivative does not exist at the current point (a kink)
  kOutOfBudget,   // the budget ran out or a stop was asked for (a stall cannot happen here)
};

// A step this short (in log-weight) that raises the objective by this fraction or more met a
// discontinuity: a smooth objective changes by about its gradient times the step, orders of
// magnitude less.
constexpr double kDiscontinuityStep = 1e-7;
constexpr double kDiscontinuityRise = 1e-3;
// ... and by this much at least (rad for the mean error, rad^2 for its square), so that the
// rounding of an objective near zero is no discontinuity.
constexpr double kDiscontinuityFloor = 1e-8;
// Descents that end against a discontinuity before the derivative-free search takes over.
constexpr int kMaxDiscontinuities = 3;
// A residual this small weighs as if it were this large in the least-absolute steps.
constexpr double kMinAbsoluteResidualRad = 1e-9;
constexpr int kMaxGaussNewtonIterations = 200;
// Rounds of least-absolute descent and coordinate check before the derivative-free search takes
// over.
constexpr int kMaxDerivativePasses = 30;

// The free columns of the residuals' Jacobian: d residual / d z.
Eigen::MatrixXd FreeColumns(const Eigen::MatrixXd& jacobian, const std::vector<int>& free_joints) {
  Eigen::MatrixXd J(jacobian.rows(), static_cast<Eigen::Index>(free_joints.size()));
  for (size_t i = 0; i < free_joints.size(); ++i)
    J.col(static_cast<Eigen::Index>(i)) = jacobian.col(free_joints[i]);
  return J;
}

// An orthonormal basis of the steps allowed (p x q): the `held` coordinates do not move and, with
// every weight free, the steps keep sum z.
Eigen::MatrixXd StepBasis(int p, const std::vector<int>& held, bool all_free) {
  Eigen::MatrixXd C(static_cast<Eigen::Index>(held.size()) + (all_free ? 1 : 0), p);
  C.setZero();
  for (size_t r = 0; r < held.size(); ++r) C(static_cast<Eigen::Index>(r), held[r]) = 1.0;
  if (all_free) C.row(C.rows() - 1).setOnes();
  if (C.rows() == 0) return Eigen::MatrixXd::Identity(p, p);
  // The right singular vectors beyond C's rank span its null space.
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(C, Eigen::ComputeFullV);
  return svd.matrixV().rightCols(p - svd.rank());
}

// Levenberg-Marquardt from the run's best point on the free log-weights, the steps kept inside
// the bounds (a coordinate at a bound that the descent would push out is held there) and, with
// every weight free, on sum z = 0. `least_absolute` false: Gauss-Newton on the mean squared
// error. True: on the mean error itself, by iteratively reweighted least squares (weights
// 1 / |r_i|, whose quadratic model lies above sum |r_i| and touches it at the current point, so a
// step that lowers the model lowers the mean error to first order). A step is kept only where it
// lowers the objective evaluated by the predictions.
DescentEnd DescendByGaussNewton(Run& run, bool least_absolute) {
  const int p = static_cast<int>(run.free_joints.size());
  const auto objective = [&](const ErrorTotals& t) {
    return least_absolute ? t.mean : t.mean_square;
  };
  if (run.OutOfBudget()) return DescentEnd::kOutOfBudget;
  Eigen::VectorXd z = Eigen::Map<const Eigen::VectorXd>(run.best_z.data(), p);
  ErrorTotals at = run.Linearise(run.best_z);
  double lambda = 1e-4;
  for (int iteration = 0; iteration < kMaxGaussNewtonIterations; ++iteration) {
    if (!at.jacobian) return DescentEnd::kNoDerivative;
    const Eigen::MatrixXd J = FreeColumns(*at.jacobian, run.free_joints);
    const Eigen::VectorXd w =
        least_absolute
            ? Eigen::VectorXd(
                  at.residuals.cwiseAbs().cwiseMax(kMinAbsoluteResidualRad).cwiseInverse())
            : Eigen::VectorXd::Ones(at.residuals.size());
    const Eigen::MatrixXd A = J.transpose() * w.asDiagonal() * J;
    const Eigen::VectorXd g = J.transpose() * w.cwiseProduct(at.residuals);
    const double value = objective(at);
    const auto at_upper = [&](int i) { return z[i] >= run.L() - 1e-12; };
    const auto at_lower = [&](int i) { return z[i] <= -run.L() + 1e-12; };
    for (bool accepted = false; !accepted;) {
      if (lambda > 1e12) return DescentEnd::kSettled;
      // The damped step with the coordinates it would push out of the bounds held, one more
      // each time, until it pushes none out.
      std::vector<int> held;
      Eigen::VectorXd step;
      for (;;) {
        const Eigen::MatrixXd Z = StepBasis(p, held, run.all_free);
        if (Z.cols() == 0) return DescentEnd::kSettled;
        const Eigen::MatrixXd A_z = Z.transpose() * A * Z;
        Eigen::MatrixXd damped = A_z;
        damped.diagonal().array() +=
            lambda * (A_z.diagonal().array() + 1e-12 * std::max(A_z.diagonal().maxCoeff(), 1e-300));
        step = Z * Eigen::VectorXd(-damped.ldlt().solve(Z.transpose() * g));
        if (!step.allFinite()) return DescentEnd::kSettled;
        for (int i : held) step[i] = 0.0;  // rounding of the basis aside, they do not move
        int out = -1;
        for (int i = 0; i < p && out < 0; ++i) {
          if (std::find(held.begin(), held.end(), i) != held.end()) continue;
          if ((at_upper(i) && step[i] > 0.0) || (at_lower(i) && step[i] < 0.0)) out = i;
        }
        if (out < 0) break;
        held.push_back(out);
      }
      double t = 1.0;  // as far as the bounds allow
      for (int i = 0; i < p; ++i) {
        if (step[i] > 0.0 && !at_upper(i)) t = std::min(t, (run.L() - z[i]) / step[i]);
        if (step[i] < 0.0 && !at_lower(i)) t = std::min(t, (-run.L() - z[i]) / step[i]);
      }
      if (!(t * step.norm() > 1e-13)) {
        lambda *= 4.0;
        continue;
      }
      // On the bound exactly where the step reaches it (rounding must not leave it an ulp out).
      const Eigen::VectorXd next_z = (z + t * step).cwiseMax(-run.L()).cwiseMin(run.L());
      if (run.OutOfBudget()) return DescentEnd::kOutOfBudget;
      ErrorTotals next = run.Linearise(std::vector<double>(next_z.data(), next_z.data() + p));
      if (t * step.norm() < kDiscontinuityStep &&
          objective(next) > value + kDiscontinuityRise * value + kDiscontinuityFloor) {
        run.met_discontinuity = true;
        return DescentEnd::kSettled;  // against it: shorter steps would only rise the same way
      }
      if (objective(next) < value) {
        accepted = true;
        z = next_z;
        at = std::move(next);
        lambda = std::max(lambda / 3.0, 1e-12);
        if (value - objective(at) <= 1e-15 * value) return DescentEnd::kSettled;
      } else {
        lambda *= 4.0;
      }
    }
  }
  return DescentEnd::kSettled;
}

// The standard errors of the free log-weights at `totals`' point (Gauss-Newton's approximation:
// the residuals independent with one variance, estimated from them over m - p degrees of
// freedom); zero for the fixed weights; nullopt without derivatives or degrees of freedom.
// Directions the residuals barely see (singular values of J Z below kUndeterminedSingular x the
// largest) are left out of the covariance, and every weight with a part in one of them (above
// kUndeterminedPart, the direction taken with the common factor that makes it sparsest where
// every weight is free) has an infinite standard error: the data do not determine it.
std::optional<JointWeights> LogWeightStandardErrors(const ErrorTotals& totals,
                                                    const std::vector<int>& free_joints,
                                                    bool all_free) {
  constexpr double kUndeterminedSingular = 1e-6;
  constexpr double kUndeterminedPart = 1e-2;
  if (!totals.jacobian) return std::nullopt;
  const int p = static_cast<int>(free_joints.size());
  const int identified = p - (all_free ? 1 : 0);
  const int m = static_cast<int>(totals.residuals.size());
  if (m <= identified) return std::nullopt;
  // With every weight free the scale is not identified: the steps keep the geometric mean.
  const Eigen::MatrixXd Z = StepBasis(p, {}, all_free);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(FreeColumns(*totals.jacobian, free_joints) * Z,
                                              Eigen::ComputeThinV);
  const Eigen::VectorXd sv = svd.singularValues();
  if (!(sv.size() > 0 && sv[0] > 0.0)) return std::nullopt;
  Eigen::MatrixXd covariance = Eigen::MatrixXd::Zero(p, p);
  std::vector<char> undetermined(p, 0);
  for (Eigen::Index i = 0; i < sv.size(); ++i) {
    Eigen::VectorXd direction = Z * svd.matrixV().col(i);
    if (sv[i] > kUndeterminedSingular * sv[0]) {
      covariance += direction * direction.transpose() / (sv[i] * sv[i]);
      continue;
    }
    if (all_free) {  // the common factor is free: the sparsest form subtracts the median
      std::vector<double> sorted(direction.data(), direction.data() + p);
      std::nth_element(sorted.begin(), sorted.begin() + p / 2, sorted.end());
      direction.array() -= sorted[p / 2];
    }
    direction /= direction.cwiseAbs().maxCoeff();
    for (int j = 0; j < p; ++j) undetermined[j] |= std::abs(direction[j]) > kUndeterminedPart;
  }
  // The fit minimises the mean |r|, not the mean r^2: the least-absolute estimator's asymptotic
  // covariance is (J'J)^-1 / (4 f(0)^2), f the residuals' density, which for normal residuals is
  // (pi / 2) sigma^2 (J'J)^-1.
  const double variance =
      std::numbers::pi / 2.0 * totals.residuals.squaredNorm() / (m - identified);
  JointWeights se = JointWeights::Zero();
  for (int i = 0; i < p; ++i) {
    se[free_joints[i]] = undetermined[i] ? std::numeric_limits<double>::infinity()
                                         : std::sqrt(covariance(i, i) * variance);
  }
  return se;
}

double GeometricMean(const JointWeights& k) { return std::exp(k.array().log().mean()); }

// One start's search (FitWeights).
WeightFitRun FitFromStart(const std::vector<PreparedSample>& prepared,
                          const WeightFitOptions& options, const std::vector<int>& free_joints,
                          bool all_free, const WeightFitStart& start, int index) {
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
    // First by derivatives: Gauss-Newton on the mean squared error, then on the mean error, then
    // the coordinate check; while the check gains, the least-absolute descent goes on from its
    // point.
    int walls = 0;
    for (int pass = 0; pass < kMaxDerivativePasses; ++pass) {
      run.met_discontinuity = false;
      DescentEnd end = DescentEnd::kSettled;
      if (pass == 0) end = DescendByGaussNewton(run, false);
      if (end == DescentEnd::kSettled && !run.met_discontinuity)
        end = DescendByGaussNewton(run, true);
      if (end != DescentEnd::kSettled) break;
      // Against a discontinuity the point may have lower values along it that neither
      // derivatives nor single coordinates find. The coordinate check may lead away from it;
      // against discontinuities again and again, the derivative-free search goes on instead.
      walls += run.met_discontinuity ? 1 : 0;
      if (walls >= kMaxDiscontinuities) break;
      const CheckEnd check = CheckCoordinateSteps(run);
      if (check == CheckEnd::kOutOfBudget) break;
      if (check == CheckEnd::kHolds) {
        converged = !run.met_discontinuity;
        break;
      }
    }
  }
  if (!converged && !run.stopped && run.evaluations < budget) {
    report.derivative_free_search = true;
    run.WatchForStall();
    // Rounds of two phases from the best point so far, until the budget is spent, the search
    // stalls or a round gains nothing: Brent's principal-axis method (PRAXIS), which learns the
    // valleys of this ill-conditioned problem, on the mean squared error (smooth where the mean
    // error has a kink at zero), then Sbplx on the mean error itself. (Measured on forces generated
    // with known weights, PRAXIS got 3 to 30 times closer within the same budget than BOBYQA,
    // NEWUOA or COBYLA.) PRAXIS draws random numbers from NLopt's generator, which is thread-local:
    // it is seeded per run, so that a fit is deterministic. Then the coordinate check: converged
    // only where no coordinate step lowers the error; where one does, it is taken and the rounds go
    // on from there. A stalled search still takes the check (at most 10 steps a free weight, not
    // cut by the stall): its point may hold it.
    nlopt_srand(static_cast<unsigned long>(1 + index));
    const std::vector<double> lower(n, -run.ParameterBound()), upper(n, run.ParameterBound());
    for (int round = 0; !run.stopped && !run.Stalled() && run.evaluations < budget; ++round) {
      const double round_start = run.best_value;
      for (int phase = 0; phase < 2 && !run.stopped && !run.Stalled(); ++phase) {
        const int remaining = budget - run.evaluations;
        const int phase_budget =
            std::min(remaining, std::max(1, phase == 0 ? budget / 3 : budget / 6));
        if (phase_budget <= 0) break;
        run.smooth_phase = phase == 0;
        const NloptOptimizer opt = MakeOptimizer(phase == 0 ? NLOPT_LN_PRAXIS : NLOPT_LN_SBPLX, n);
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
      if (run.stopped || run.Stalled()) break;
      if (run.best_value < round_start - 1e-12) continue;  // the rounds still gain
      if (!PolishByCoordinateSteps(run)) break;            // out of budget, stopped or stalled
      const CheckEnd check = CheckCoordinateSteps(run);
      if (check == CheckEnd::kOutOfBudget) break;
      converged = check == CheckEnd::kHolds;
      if (converged) break;  // otherwise a coordinate step gained: search on from there
    }
    // Ended on the rule, before its budget (a check that held may have stalled it too: converged).
    const bool stalled = !converged && run.Stalled() && !run.OutOfBudget();
    if (stalled) converged = CheckCoordinateSteps(run) == CheckEnd::kHolds;
    report.stalled = stalled && !converged && !run.stopped;
  }
  report.fitted = run.WeightsAt(run.best_z);
  report.final_error_rad = run.best_value;
  report.evaluations = run.evaluations + 1;
  // Not converged and not stopped: the budget ran out, or the search stalled.
  report.status = run.stopped ? SolverStatus::kFailure
                  : converged ? SolverStatus::kConverged
                              : SolverStatus::kIterationLimit;
  return report;
}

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
  if (options.stall_evaluations < 0) {
    throw GraspError("stall_evaluations",
                     Describe("must be >= 0, got ", options.stall_evaluations));
  }
  if (!(options.stall_tolerance_rad >= 0.0 && std::isfinite(options.stall_tolerance_rad))) {
    throw GraspError("stall_tolerance_rad",
                     Describe("must be finite and >= 0, got ", options.stall_tolerance_rad));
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
  for (size_t i = 0; i < starts.size(); ++i) {
    // Each start's search depends on nothing but its index (NLopt's generator is seeded with it).
    // The starts run one after another, each evaluation's predictions through parallel_for:
    // measured on the paper batch (2026-12-24, docs/performance.md), the starts in parallel
    // instead were no quicker with the default stall rule and 1.2x slower without it (three
    // starts on two cores).
    result.runs.push_back(
        FitFromStart(prepared, options, free_joints, all_free, starts[i], static_cast<int>(i)));
    result.evaluations += result.runs.back().evaluations;
    if (result.runs.back().status == SolverStatus::kFailure) {  // stopped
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
  // One evaluation for the summary and, with its derivatives, the standard errors.
  const ErrorTotals best = Evaluate(prepared, result.weights, options.angle_mode,
                                    options.parallel_for, /*with_derivatives=*/!result.stopped);
  result.mean_error_rad = best.mean;
  result.summary = SummariseAngularErrors(best.errors);
  if (!result.stopped)
    result.log_weight_standard_errors = LogWeightStandardErrors(best, free_joints, all_free);
  return result;
}

}  // namespace grasp::core
