#pragma once
/// @file
/// Internal to the core: how an NLopt result maps onto SolverStatus.

#include <nlopt.h>

#include "grasp/core/solvers/solver_report.h"

namespace grasp::core {

/// Converged for a stop on a tolerance (or at round-off, where no further progress is possible in
/// floating point), iteration limit for a stop on the evaluation or time budget, else failure.
inline SolverStatus SolverStatusOf(nlopt_result result) {
  switch (result) {
    case NLOPT_SUCCESS:
    case NLOPT_STOPVAL_REACHED:
    case NLOPT_FTOL_REACHED:
    case NLOPT_XTOL_REACHED:
    case NLOPT_ROUNDOFF_LIMITED:
      return SolverStatus::kConverged;
    case NLOPT_MAXEVAL_REACHED:
    case NLOPT_MAXTIME_REACHED:
      return SolverStatus::kIterationLimit;
    default:
      return SolverStatus::kFailure;
  }
}

}  // namespace grasp::core
