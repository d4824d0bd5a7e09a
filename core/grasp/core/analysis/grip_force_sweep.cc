#include "grasp/core/analysis/grip_force_sweep.h"

#include <string>

#include "grasp/core/grasp_error.h"
#include "grasp/core/hand/hand_model.h"
#include "grasp/core/input_rules.h"

namespace grasp::core {

std::optional<std::vector<Prediction>> SweepGripForce(const GraspCondition& condition,
                                                      const std::vector<double>& grip_forces_n,
                                                      const std::function<bool()>& should_stop) {
  if (grip_forces_n.empty()) throw GraspError("grip_forces_n", "must hold at least one grip force");
  RuleViolations violations;
  for (size_t i = 0; i < grip_forces_n.size(); ++i) {
    CheckGripForce(grip_forces_n[i], "grip_forces_n[" + std::to_string(i) + "]", &violations);
  }
  ThrowIfAny(std::move(violations));
  const auto stopped = [&should_stop] { return should_stop && should_stop(); };
  GraspCondition at = condition;
  at.grip_force_n = grip_forces_n.front();
  ValidateGraspCondition(at);
  if (stopped()) return std::nullopt;
  const HandPosture posture = PostureOf(at);
  const HandJacobian J = ComputeHandJacobian(at.hand, posture, at.contacts);
  std::vector<Prediction> predictions;
  predictions.reserve(grip_forces_n.size());
  for (double g : grip_forces_n) {
    if (stopped()) return std::nullopt;
    at.grip_force_n = g;
    predictions.push_back(PredictGraspWithJacobian(at, posture, J));
  }
  return predictions;
}

}  // namespace grasp::core
