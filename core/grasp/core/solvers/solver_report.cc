#include "grasp/core/solvers/solver_report.h"

namespace grasp::core {

std::string_view SolverStatusName(SolverStatus status) {
  switch (status) {
    case SolverStatus::kConverged:
      return "converged";
    case SolverStatus::kIterationLimit:
      return "iteration limit";
    case SolverStatus::kFailure:
      return "failure";
    case SolverStatus::kInfeasible:
      return "infeasible";
  }
  return "unknown";
}

}  // namespace grasp::core
