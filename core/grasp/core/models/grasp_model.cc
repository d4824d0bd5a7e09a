#include "grasp/core/models/grasp_model.h"

#include <array>
#include <stdexcept>
#include <string>

#include "grasp/core/models/predict_grasp.h"
#include "grasp/core/models/soft_finger.h"
#include "grasp/core/models/stable_grasp.h"
#include "grasp/core/models/virtual_finger.h"

namespace grasp::core {

namespace {

// One solve function per model: the model's own solver, and the description of its forces.

ModelOutput SolveMinimumTorque(const ModelInput& in) {
  const GraspCondition& c = in.condition;
  if (HasSoftContacts(c.contacts)) {
    const SoftFingerProblem soft =
        MakeSoftFingerProblem(c.contacts, c.hand, in.posture, in.J, c.weights,
                              c.weights_negative.value_or(c.weights), c.w_ext);
    SoftFingerSolution solved = SolveSoftFingerMinTorque(soft, c.grip_force_n, c.search);
    return {DescribeSoftFingerSolution(soft, solved.z), std::move(solved.report)};
  }
  if (!c.grip_force_n) {
    return {DescribeSolution(c.contacts, in.problem, SolveMinTorqueUnconstrained(in.problem)),
            {SolverStatus::kConverged, 0, "closed form (least squares)"}};
  }
  GripForceSolution solved = SolveMinTorqueAtGripForce(in.problem, *c.grip_force_n, c.search);
  return {DescribeSolution(c.contacts, in.problem, solved.y), std::move(solved.report)};
}

ModelOutput SolveVirtualFingerModel(const ModelInput& in) {
  const GraspCondition& c = in.condition;
  VirtualFingerSolution solved =
      SolveVirtualFinger(c.contacts, in.problem, *c.grip_force_n, c.virtual_finger);
  return {DescribeSolution(c.contacts, in.problem, solved.y), std::move(solved.report)};
}

ModelOutput SolveStableMinTorqueModel(const ModelInput& in) {
  const GraspCondition& c = in.condition;
  StableSolution solved =
      SolveStableMinTorque(c.contacts, in.problem, *c.grip_force_n, c.stability);
  return {DescribeSolution(c.contacts, in.problem, solved.y), std::move(solved.report)};
}

ModelOutput SolveTorqueStabilityTradeoffModel(const ModelInput& in) {
  const GraspCondition& c = in.condition;
  StableSolution solved =
      SolveTorqueStabilityTradeoff(c.contacts, in.problem, *c.grip_force_n, c.stability);
  return {DescribeSolution(c.contacts, in.problem, solved.y), std::move(solved.report)};
}

// The table. Rows in the order of the enumerators (checked by DescribeModel's test).
constexpr std::array kModels{
    ModelDescription{GraspModel::kMinimumTorque, "MIN_TORQUE", "minimum-torque",
                     /*needs_grip_force=*/false, /*supports_soft_fingers=*/true,
                     /*uses_stability_options=*/false, &SolveMinimumTorque},
    ModelDescription{GraspModel::kVirtualFinger, "VIRTUAL_FINGER", "virtual-finger",
                     /*needs_grip_force=*/true, /*supports_soft_fingers=*/false,
                     /*uses_stability_options=*/false, &SolveVirtualFingerModel},
    ModelDescription{GraspModel::kStableMinTorque, "STABLE_MIN_TORQUE", "stable minimum-torque",
                     /*needs_grip_force=*/true, /*supports_soft_fingers=*/false,
                     /*uses_stability_options=*/true, &SolveStableMinTorqueModel},
    ModelDescription{GraspModel::kTorqueStabilityTradeoff, "TORQUE_STABILITY_TRADEOFF",
                     "torque-stability trade-off",
                     /*needs_grip_force=*/true, /*supports_soft_fingers=*/false,
                     /*uses_stability_options=*/true, &SolveTorqueStabilityTradeoffModel},
};

}  // namespace

std::span<const ModelDescription> GraspModels() { return kModels; }

const ModelDescription& DescribeModel(GraspModel model) {
  const int value = static_cast<int>(model);
  if (value < 0 || value >= static_cast<int>(kModels.size()) || kModels[value].model != model) {
    throw std::invalid_argument("DescribeModel: no model with value " + std::to_string(value));
  }
  return kModels[value];
}

const ModelDescription* FindModelByKey(std::string_view key) {
  for (const ModelDescription& m : kModels) {
    if (m.key == key) return &m;
  }
  return nullptr;
}

}  // namespace grasp::core
