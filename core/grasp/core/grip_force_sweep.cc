#include "grasp/core/grip_force_sweep.h"

#include <string>

#include "grasp/core/grasp_error.h"
#include "grasp/core/hand_model.h"
#include "grasp/core/input_rules.h"

namespace grasp {

std::vector<Prediction> SweepGripForce(const GraspCondition& condition, const std::vector<double>& grip_forces_n) {
  if (grip_forces_n.empty()) throw GraspError("grip_forces_n", "must hold at least one grip force");
  RuleViolations violations;
  for (size_t i = 0; i < grip_forces_n.size(); ++i) {
    CheckGripForce(grip_forces_n[i], "grip_forces_n[" + std::to_string(i) + "]", &violations);
  }
  ThrowIfAny(std::move(violations));
  GraspCondition at = condition;
  at.grip_force_n = grip_forces_n.front();
  ValidateGraspCondition(at);
  const HandPosture posture = PostureOf(at);
  const HandJacobian J = ComputeHandJacobian(at.hand, posture, at.contacts);
  std::vector<Prediction> predictions;
  predictions.reserve(grip_forces_n.size());
  for (double g : grip_forces_n) {
    at.grip_force_n = g;
    predictions.push_back(PredictGraspWithJacobian(at, posture, J));
  }
  return predictions;
}

}  // namespace grasp
