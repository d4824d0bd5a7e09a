#include "grasp/core/models/stable_grasp.h"

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <vector>

#include "grasp/core/grasp_error.h"
#include "grasp/core/input_rules.h"
#include "grasp/core/solvers/grip_force_search.h"
#include "grasp/core/solvers/nlopt_optimizer.h"
#include "grasp/core/solvers/sphere_sampling.h"
#include "grasp/core/statics/grip_force.h"

namespace grasp::core {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// atan(mu) - angle(F, n), rad; -pi/2 for F = 0.
double FrictionAngleMargin(const Contact& contact, const Vector3& F) {
  if (F.squaredNorm() == 0.0) return -std::numbers::pi / 2;
  return std::atan(contact.friction_coefficient) -
         std::atan2(F.cross(contact.n_O).norm(), F.dot(contact.n_O));
}

// The surface of internal forces at grip force c, and what the models measure on it.
struct Surface {
  const TripodContacts* contacts;
  const MinTorqueProblem* problem;
  double c;
  long evaluations = 0;

  Vector3 Y(const Vector3& d) const { return (c / GripForce(problem->E, d)) * d; }
  double Cost(const Vector3& y) const { return MinTorqueCost(*problem, y); }
  double Margin(const Vector3& y) const {
    return SmallestFrictionAngleMargin(*contacts, problem->t_v + problem->E * y);
  }
  // Finger i's margin, for the constraints of the refinement.
  double FingerMargin(const Vector3& y, int i) const {
    const Vector3 F = problem->t_v.segment<3>(3 * i) + problem->E.middleRows<3>(3 * i) * y;
    return FrictionAngleMargin((*contacts)[i], F);
  }
};

// Starts of the stability refinements: at least 0.3 rad apart.
constexpr double kStartSeparationRad = 0.3;

std::vector<Vector3> SeparatedBest(const std::vector<Vector3>& directions,
                                   const std::vector<double>& value, int count) {
  const std::vector<SurfaceVector> all(directions.begin(), directions.end());
  const std::vector<SurfaceVector> best =
      surface_search::SeparatedBest(all, value, count, kStartSeparationRad);
  return {best.begin(), best.end()};
}

std::vector<Vector3> SampleDirections(int count) {
  const std::vector<SurfaceVector> sample = surface_search::SampleSphere(3, count);
  return {sample.begin(), sample.end()};
}

// A refinement on a 2-D chart of the sphere around d0: minimises `objective(d)` subject to
// `constraints(d) <= 0` (each of `constraint_count`), derivative-free.
struct ChartRefinement {
  Vector3 d0;
  Eigen::Matrix<double, 3, 2> U;
  std::function<double(const Vector3&)> objective;
  std::function<double(const Vector3&, int)> constraint;
  Vector3 At(const double* u) const { return d0 + U * Vector2(u[0], u[1]); }
};

double ChartObjective(unsigned, const double* u, double*, void* data) {
  auto* r = static_cast<ChartRefinement*>(data);
  return r->objective(r->At(u));
}

struct ConstraintData {
  ChartRefinement* refinement;
  int index;
};

double ChartConstraint(unsigned, const double* u, double*, void* data) {
  auto* c = static_cast<ConstraintData*>(data);
  return c->refinement->constraint(c->refinement->At(u), c->index);
}

// Runs one refinement; returns the NLopt result. The caller's callbacks keep the best point.
nlopt_result Refine(ChartRefinement* refinement, nlopt_algorithm algorithm, int constraint_count,
                    int max_evaluations) {
  const NloptOptimizer optimizer(algorithm, 2);
  const nlopt_opt opt = optimizer.get();
  nlopt_set_min_objective(opt, ChartObjective, refinement);
  std::vector<ConstraintData> data(constraint_count);
  for (int k = 0; k < constraint_count; ++k) {
    data[k] = {refinement, k};
    nlopt_add_inequality_constraint(opt, ChartConstraint, &data[k], 1e-12);
  }
  const double step[2] = {0.05, 0.05};
  nlopt_set_initial_step(opt, step);
  nlopt_set_xtol_abs1(opt, 1e-10);
  nlopt_set_maxeval(opt, max_evaluations);
  std::vector<double> u(2, 0.0);
  double value = 0.0;
  return optimizer.Minimize(u, &value);
}

bool RanOut(nlopt_result result) {
  return result == NLOPT_MAXEVAL_REACHED || result == NLOPT_MAXTIME_REACHED;
}

// The most stable point: the largest smallest margin, by the same sampling and Sbplx.
struct MostStable {
  Vector3 y{Vector3::Zero()};
  double margin{-kInfinity};
  bool ran_out{false};
};

MostStable FindMostStable(Surface& surface, const std::vector<Vector3>& directions,
                          const std::vector<double>& margins, const StabilityOptions& options) {
  MostStable best;
  std::vector<double> negated(margins.size());
  for (size_t i = 0; i < margins.size(); ++i) negated[i] = -margins[i];
  for (const Vector3& start : SeparatedBest(directions, negated, options.refine_starts)) {
    ChartRefinement r{start, TangentBasis(start), {}, {}};
    r.objective = [&](const Vector3& d) {
      ++surface.evaluations;
      const Vector3 y = surface.Y(d);
      const double m = surface.Margin(y);
      if (m > best.margin) {
        best.margin = m;
        best.y = y;
      }
      return -m;
    };
    best.ran_out =
        RanOut(Refine(&r, NLOPT_LN_SBPLX, 0, options.max_evaluations_per_start)) || best.ran_out;
  }
  return best;
}

}  // namespace

void ValidateStabilityOptions(const StabilityOptions& options) {
  RuleViolations violations;
  CheckStabilityOptions(options, "stability", &violations);
  ThrowIfAny(std::move(violations));
}

double SmallestFrictionAngleMargin(const TripodContacts& contacts, const ContactForces& t) {
  double smallest = kInfinity;
  for (int i = 0; i < kNumFingers; ++i)
    smallest = std::min(smallest, FrictionAngleMargin(contacts[i], t.segment<3>(3 * i)));
  return smallest;
}

StableSolution SolveStableMinTorque(const TripodContacts& contacts, const MinTorqueProblem& problem,
                                    double grip_force_n, const StabilityOptions& options) {
  ValidateGripForce(grip_force_n);
  ValidateStabilityOptions(options);
  Surface surface{&contacts, &problem, grip_force_n};
  StableSolution solution;

  // The unconstrained minimum at this grip force: if it keeps the margin, it is the answer.
  const GripForceSolution free = SolveMinTorqueAtGripForce(problem, grip_force_n);
  surface.evaluations += free.report.evaluations;
  if (surface.Margin(free.y) >= options.margin_rad &&
      free.report.status != SolverStatus::kFailure) {
    solution.y = free.y;
    solution.report.status = free.report.status;
    solution.min_margin_rad = surface.Margin(free.y);
    solution.report.evaluations = static_cast<int>(surface.evaluations);
    solution.report.message =
        Describe("the minimum-torque forces keep the margin (smallest ", solution.min_margin_rad,
                 " rad >= ", options.margin_rad, " rad): the stability constraint is inactive");
    return solution;
  }

  std::vector<Vector3> directions = SampleDirections(options.coarse_directions);
  directions.push_back(free.y.normalized());
  std::vector<double> cost(directions.size()), margin(directions.size());
  for (size_t i = 0; i < directions.size(); ++i) {
    const Vector3 y = surface.Y(directions[i]);
    cost[i] = surface.Cost(y);
    margin[i] = surface.Margin(y);
  }
  surface.evaluations += static_cast<long>(directions.size());

  // Feasible samples ranked by cost; none: look for the most stable point first.
  std::vector<double> feasible_cost(directions.size());
  bool any_feasible = false;
  for (size_t i = 0; i < directions.size(); ++i) {
    feasible_cost[i] = margin[i] >= options.margin_rad ? cost[i] : kInfinity;
    any_feasible = any_feasible || margin[i] >= options.margin_rad;
  }
  if (!any_feasible) {
    const MostStable most = FindMostStable(surface, directions, margin, options);
    if (most.margin < options.margin_rad) {
      solution.y = most.y;
      solution.report.status = SolverStatus::kInfeasible;
      solution.min_margin_rad = most.margin;
      solution.report.evaluations = static_cast<int>(surface.evaluations);
      solution.report.message =
          Describe("no stable solution at ", grip_force_n,
                   " N: the largest smallest friction angle "
                   "margin over every internal force is ",
                   most.margin, " rad, below the required ", options.margin_rad,
                   " rad; the forces returned are the most stable ones");
      return solution;
    }
    directions.push_back(most.y.normalized());
    cost.push_back(surface.Cost(most.y));
    margin.push_back(most.margin);
    feasible_cost.push_back(cost.back());
  }

  // Refine: minimise the cost subject to each finger's margin, from the best feasible samples.
  double best_cost = kInfinity;
  Vector3 best_y = Vector3::Zero();
  for (size_t i = 0; i < directions.size(); ++i) {
    if (feasible_cost[i] < best_cost) {
      best_cost = feasible_cost[i];
      best_y = surface.Y(directions[i]);
    }
  }
  bool ran_out = false;
  for (const Vector3& start : SeparatedBest(directions, feasible_cost, options.refine_starts)) {
    ChartRefinement r{start, TangentBasis(start), {}, {}};
    r.objective = [&](const Vector3& d) {
      ++surface.evaluations;
      const Vector3 y = surface.Y(d);
      const double c = surface.Cost(y);
      if (c < best_cost &&
          surface.Margin(y) >= options.margin_rad) {  // the best point that keeps the margin
        best_cost = c;
        best_y = y;
      }
      return c;
    };
    r.constraint = [&](const Vector3& d, int finger) {
      return options.margin_rad - surface.FingerMargin(surface.Y(d), finger);
    };
    ran_out = RanOut(Refine(&r, NLOPT_LN_COBYLA, kNumFingers, options.max_evaluations_per_start)) ||
              ran_out;
  }
  solution.y = best_y;
  solution.min_margin_rad = surface.Margin(best_y);
  solution.report.status = ran_out ? SolverStatus::kIterationLimit : SolverStatus::kConverged;
  solution.report.evaluations = static_cast<int>(surface.evaluations);
  solution.report.message =
      Describe("stable minimum torque: margin ", options.margin_rad, " rad active (smallest ",
               solution.min_margin_rad, " rad); COBYLA from the best feasible of ",
               directions.size(), " directions");
  return solution;
}

StableSolution SolveTorqueStabilityTradeoff(const TripodContacts& contacts,
                                            const MinTorqueProblem& problem, double grip_force_n,
                                            const StabilityOptions& options) {
  ValidateGripForce(grip_force_n);
  ValidateStabilityOptions(options);
  Surface surface{&contacts, &problem, grip_force_n};
  StableSolution solution;
  const double lambda = options.weight_nm_per_rad;
  const GripForceSolution free = SolveMinTorqueAtGripForce(problem, grip_force_n);
  surface.evaluations += free.report.evaluations;
  if (lambda == 0.0) {  // exactly minimum torque at the grip force
    solution.y = free.y;
    solution.report.status = free.report.status;
    solution.min_margin_rad = surface.Margin(free.y);
    solution.report.evaluations = static_cast<int>(surface.evaluations);
    solution.report.message =
        "trade-off with weight 0: minimum torque at the grip force (" + free.report.message + ")";
    return solution;
  }
  std::vector<Vector3> directions = SampleDirections(options.coarse_directions);
  directions.push_back(free.y.normalized());
  std::vector<double> value(directions.size());
  double best_value = kInfinity;
  Vector3 best_y = Vector3::Zero();
  const auto objective = [&](const Vector3& y) {
    const double v = surface.Cost(y) - lambda * surface.Margin(y);
    if (v < best_value) {
      best_value = v;
      best_y = y;
    }
    return v;
  };
  for (size_t i = 0; i < directions.size(); ++i) value[i] = objective(surface.Y(directions[i]));
  surface.evaluations += static_cast<long>(directions.size());
  bool ran_out = false;
  for (const Vector3& start : SeparatedBest(directions, value, options.refine_starts)) {
    ChartRefinement r{start, TangentBasis(start), {}, {}};
    r.objective = [&](const Vector3& d) {
      ++surface.evaluations;
      return objective(surface.Y(d));
    };
    ran_out = RanOut(Refine(&r, NLOPT_LN_SBPLX, 0, options.max_evaluations_per_start)) || ran_out;
  }
  solution.y = best_y;
  solution.min_margin_rad = surface.Margin(best_y);
  solution.report.status = ran_out ? SolverStatus::kIterationLimit : SolverStatus::kConverged;
  solution.report.evaluations = static_cast<int>(surface.evaluations);
  solution.report.message =
      Describe("torque-stability trade-off: cost ", surface.Cost(best_y), " N m, smallest margin ",
               solution.min_margin_rad, " rad, weight ", lambda, " N m/rad");
  return solution;
}

}  // namespace grasp::core
