#pragma once
/// @file
/// What a solve costs in CPU time, by its model and contacts: the figures measured by the core
/// benchmarks (bench/core_bench.cc, docs/performance.md: release build, one core of the 2-core
/// reference machine, one whole condition as the server solves it). A server uses them to
/// estimate how long the work it admits will keep its workers busy; they are estimates, slower
/// builds and machines take proportionally longer.

#include "grasp/core/models/grasp_model.h"

namespace grasp::core {

/// What decides a condition's solve time.
struct SolveShape {
  GraspModel model{GraspModel::kMinimumTorque};
  /// Soft-finger contacts, 0..3.
  int soft_contacts{0};
  /// True at a given grip force (the constrained search), false for the free minimum.
  bool at_grip_force{false};
};

/// CPU seconds one condition of this shape takes (validation, inverse kinematics, solve, report).
double EstimatedSolveSeconds(const SolveShape& shape);

/// CPU seconds a valid-focus map of `cells` cells takes.
double EstimatedFocusMapSeconds(long cells);

}  // namespace grasp::core
