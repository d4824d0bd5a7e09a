#pragma once
/// @file
/// The table of models: one description per model (its names, what it needs and supports, its
/// solve function). Validation and dispatch (predict_grasp.cc) and the wire mapping
/// (server/proto_conversion.cc, by `key`) read it; the client's command-line names are derived from
/// the proto enum, whose values follow the keys. Adding a model: its solver files, its test, a row
/// here (grasp_model.cc), a proto enum value `MODEL_<key>`, the docs.

#include <span>
#include <string_view>

#include "grasp/core/hand/hand_model.h"
#include "grasp/core/models/grasp_solution.h"
#include "grasp/core/models/min_torque.h"
#include "grasp/core/solvers/solver_report.h"

namespace grasp::core {

/// Which model predicts the forces. The enumerators' order is the table's (GraspModels()).
enum class GraspModel {
  /// Minimum ||K J^T t|| (paper 2.6), free or at a given grip force; hard or soft fingers.
  kMinimumTorque,
  /// The virtual-finger stability scheme (paper 3; virtual_finger.h); needs a grip force.
  kVirtualFinger,
  /// Minimum torque subject to every friction angle margin >= stability.margin_rad
  /// (stable_grasp.h); needs a grip force.
  kStableMinTorque,
  /// Minimum of ||K tau|| - stability.weight_nm_per_rad x smallest margin (stable_grasp.h); needs a
  /// grip force.
  kTorqueStabilityTradeoff,
};

struct GraspCondition;

/// What a model's solve function gets: a condition already validated, its posture and the hand
/// Jacobian there (9x12), and the hard-finger problem they pose (min_torque.h).
struct ModelInput {
  const GraspCondition& condition;
  const HandPosture& posture;
  const HandJacobian& J;
  const MinTorqueProblem& problem;
};

/// What it returns: the forces and everything derived from them (grasp_solution.h), and how the
/// solve went. PredictGrasp copies `report` into `solution` in one place.
struct ModelOutput {
  GraspSolution solution;
  SolverReport report;
};

/// One row of the table.
struct ModelDescription {
  GraspModel model;
  /// The stable identifier, upper snake case ("MIN_TORQUE"): the wire enum value is "MODEL_" + key,
  /// the command-line name its lower-case, hyphenated form ("min-torque").
  std::string_view key;
  /// For people, in messages ("minimum-torque").
  std::string_view display_name;
  /// Whether a condition must give a grip force.
  bool needs_grip_force;
  /// Whether soft-finger contacts (soft_finger.h) are modelled; otherwise refused.
  bool supports_soft_fingers;
  /// Whether the model reads GraspCondition::stability (then checked by CheckStabilityOptions).
  bool uses_stability_options;
  /// Solves a valid condition. Throws GraspError only for input the rules above cannot see.
  ModelOutput (*solve)(const ModelInput& input);
};

/// Every model, in the order of the GraspModel enumerators.
std::span<const ModelDescription> GraspModels();

/// The row of `model`.
/// @throws std::invalid_argument for a value outside the enum, naming it.
const ModelDescription& DescribeModel(GraspModel model);

/// The row whose key is `key` ("MIN_TORQUE"), or nullptr.
const ModelDescription* FindModelByKey(std::string_view key);

}  // namespace grasp::core
