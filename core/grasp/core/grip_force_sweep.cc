#include "grasp/core/grip_force_sweep.h"

#include <cmath>

#include "grasp/core/grasp_error.h"
#include "grasp/core/hand_model.h"

namespace grasp {

std::vector<Prediction> SweepGripForce(const GraspCondition& condition, const std::vector<double>& grip_forces_n) {
  if (grip_forces_n.empty()) throw GraspError("grip_forces_n", "must hold at least one grip force");
  for (size_t i = 0; i < grip_forces_n.size(); ++i) {
    const double g = grip_forces_n[i];
    if (!std::isfinite(g) || g <= 0.0) {
      throw GraspError(Describe("grip_forces_n[", i, "]"), Describe("must be finite and > 0 N, got ", g));
    }
  }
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
