#include "grasp/core/grip_force_sweep.h"

#include <cmath>

#include "grasp/core/grasp_error.h"
#include "grasp/core/hand_model.h"
#include "grasp/core/inverse_kinematics.h"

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
  HandPosture posture;
  if (at.joint_angles) {
    posture.X_OP = at.X_OP;
    posture.q = *at.joint_angles;
  } else {
    posture = SolveHandInverseKinematics(at.hand, at.X_OP, at.contacts, at.thumb_ip_rad, at.inverse_kinematics);
  }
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
