#include "grasp/core/predict_grasp.h"

#include <cmath>

#include "grasp/core/external_wrench.h"
#include "grasp/core/grasp_matrix.h"
#include "grasp/core/virtual_finger.h"

namespace grasp {

void ValidateGraspCondition(const GraspCondition& condition) {
  ValidateContacts(condition.contacts);
  CheckContactLayout(condition.contacts);
  ValidateHandModel(condition.hand);
  const RigidTransform& X = condition.X_OP;
  if (!X.matrix().allFinite()) throw GraspError("palm_pose", "must be finite");
  const Matrix3 R = X.linear();
  if (!(R.transpose() * R).isApprox(Matrix3::Identity(), 1e-9) || R.determinant() < 0.0) {
    throw GraspError("palm_pose", "rotation must be orthonormal and proper");
  }
  if (condition.joint_angles && !condition.joint_angles->allFinite()) {
    throw GraspError("joint_angles", "must be finite");
  }
  ValidateWeights(condition.weights);
  if (condition.weights_negative) ValidateWeights(*condition.weights_negative, "weights_negative");
  ValidateWrench(condition.w_ext);
  if (condition.grip_force_n &&
      (!std::isfinite(*condition.grip_force_n) || *condition.grip_force_n <= 0.0)) {
    throw GraspError("grip_force", Describe("must be finite and > 0 N, got ", *condition.grip_force_n));
  }
  if (condition.model == GraspModel::kVirtualFinger && !condition.grip_force_n) {
    throw GraspError("grip_force", "the virtual-finger model needs a grip force");
  }
}

Prediction PredictGraspAtPosture(const GraspCondition& condition, const HandPosture& posture) {
  return PredictGraspWithJacobian(condition, posture,
                                  ComputeHandJacobian(condition.hand, posture, condition.contacts));
}

Prediction PredictGraspWithJacobian(const GraspCondition& condition, const HandPosture& posture,
                                    const HandJacobian& J) {
  Prediction prediction;
  prediction.model = condition.model;
  prediction.posture = posture;
  prediction.J = J;
  const MinTorqueProblem problem =
      MakeMinTorqueProblem(condition.contacts, prediction.J, condition.weights,
                           condition.weights_negative.value_or(condition.weights), condition.w_ext);
  if (condition.model == GraspModel::kVirtualFinger) {
    if (!condition.grip_force_n) throw GraspError("grip_force", "the virtual-finger model needs a grip force");
    const VirtualFingerSolution solved =
        SolveVirtualFinger(condition.contacts, problem, *condition.grip_force_n, condition.virtual_finger);
    prediction.solution = DescribeSolution(condition.contacts, problem, solved.y);
    prediction.solution.evaluations = solved.evaluations;
    prediction.solution.solver_message =
        Describe("virtual finger: focus at s = ", solved.s, " of the way from the thumb to the virtual finger, "
                 "smallest friction angle margin ", solved.min_margin_rad, " rad");
  } else if (condition.grip_force_n) {
    const GripForceSolution solved =
        SolveMinTorqueAtGripForce(problem, *condition.grip_force_n, condition.search);
    prediction.solution = DescribeSolution(condition.contacts, problem, solved.y);
    prediction.solution.status = solved.status;
    prediction.solution.evaluations = solved.evaluations;
    prediction.solution.solver_message = solved.message;
  } else {
    prediction.solution =
        DescribeSolution(condition.contacts, problem, SolveMinTorqueUnconstrained(problem));
    prediction.solution.solver_message = "closed form (least squares)";
  }
  return prediction;
}

HandPosture PostureOf(const GraspCondition& condition) {
  if (!condition.joint_angles) {
    return SolveHandInverseKinematics(condition.hand, condition.X_OP, condition.contacts,
                                      condition.thumb_ip_rad, condition.inverse_kinematics);
  }
  HandPosture posture;
  posture.X_OP = condition.X_OP;
  posture.q = *condition.joint_angles;
  return posture;
}

Prediction PredictGrasp(const GraspCondition& condition) {
  ValidateGraspCondition(condition);
  return PredictGraspAtPosture(condition, PostureOf(condition));
}

}  // namespace grasp
