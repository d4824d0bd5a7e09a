#pragma once
/// @file
/// What every iterative model reports about its solve: one status, the work done, a message.

#include <string>
#include <string_view>

namespace grasp::core {

/// Outcome of an iterative solve, reported rather than thrown.
enum class SolverStatus {
  kConverged,       ///< the search met its tolerance and no sampled point beats the answer
  kIterationLimit,  ///< the evaluation budget ran out first; the best point found is returned
  kFailure,         ///< the search failed or the result broke the model's constraint
  kInfeasible,      ///< no solution meets the model's constraints (stable_grasp.h); the closest is
                    ///< returned
};

/// "converged", "iteration limit", "failure" or "infeasible".
std::string_view SolverStatusName(SolverStatus status);

/// The report every model's solution carries (min_torque.h, soft_finger.h, stable_grasp.h,
/// virtual_finger.h); predict_grasp.cc copies it into the prediction in one place.
struct SolverReport {
  SolverStatus status{SolverStatus::kFailure};
  /// Objective (or margin) evaluations used, all stages of the search together.
  int evaluations{0};
  /// What happened, for humans.
  std::string message;
};

}  // namespace grasp::core
