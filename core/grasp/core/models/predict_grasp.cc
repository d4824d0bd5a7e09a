#include "grasp/core/models/predict_grasp.h"

#include <array>
#include <cmath>
#include <utility>

#include "grasp/core/input_rules.h"
#include "grasp/core/models/prediction_warnings.h"
#include "grasp/core/models/soft_finger.h"
#include "grasp/core/statics/external_wrench.h"
#include "grasp/core/statics/grasp_matrix.h"

namespace grasp::core {

namespace {

// The model rules, read from the table: what the model needs and what it supports.
void CheckModelRules(const GraspCondition& condition, RuleViolations* violations) {
  const ModelDescription& model = DescribeModel(condition.model);
  if (model.needs_grip_force && !condition.grip_force_n) {
    violations->push_back(
        {"grip_force", Describe("the ", model.display_name, " model needs a grip force")});
  }
  if (model.uses_stability_options)
    CheckStabilityOptions(condition.stability, "stability", violations);
  if (!model.supports_soft_fingers && HasSoftContacts(condition.contacts)) {
    violations->push_back(
        {"model", Describe("the ", model.display_name,
                           " model does not model soft-finger contacts (use hard fingers)")});
  }
}

// PredictGraspWithJacobian with the joint positions known too (from the same forward kinematics
// as J, or from the posture).
Prediction PredictGraspWith(const GraspCondition& condition, const HandPosture& posture,
                            const HandJacobian& J,
                            const std::array<FingerJointPositions, kNumFingers>& joint_positions) {
  Prediction prediction;
  prediction.model = condition.model;
  prediction.posture = posture;
  prediction.J = J;
  prediction.joint_positions = joint_positions;
  const MinTorqueProblem problem =
      MakeMinTorqueProblem(condition.contacts, prediction.J, condition.weights,
                           condition.weights_negative.value_or(condition.weights), condition.w_ext);
  // The model rules again, for callers that skip ValidateGraspCondition (one average J for a
  // whole experiment): a solve function may rely on them.
  RuleViolations violations;
  CheckModelRules(condition, &violations);
  ThrowIfAny(std::move(violations));
  ModelOutput solved = DescribeModel(condition.model).solve({condition, posture, J, problem});
  prediction.solution = std::move(solved.solution);
  SolverReport& report = solved.report;
  // The one place a model's solver report reaches the prediction.
  prediction.solution.status = report.status;
  prediction.solution.evaluations = report.evaluations;
  prediction.solution.solver_message = std::move(report.message);
  prediction.warnings = condition.input_warnings;
  AppendPredictionWarnings(condition, prediction, &prediction.warnings);
  return prediction;
}

}  // namespace

void ValidateGraspCondition(const GraspCondition& condition) {
  RuleViolations violations;
  const std::size_t before_contacts = violations.size();
  CheckContacts(condition.contacts, &violations);
  if (violations.size() == before_contacts) {  // the layout of three valid contacts
    CollectViolations(&violations, "", [&] { CheckContactLayout(condition.contacts); });
  }
  CheckHandModel(condition.hand, &violations);
  CheckRigidTransform(condition.X_OP, "palm_pose", &violations);
  if (condition.joint_angles && !condition.joint_angles->allFinite()) {
    violations.push_back({"joint_angles", "must be finite"});
  }
  CheckWeights(condition.weights, "weights", &violations);
  if (condition.weights_negative)
    CheckWeights(*condition.weights_negative, "weights_negative", &violations);
  CheckWrench(condition.w_ext, &violations);
  if (condition.grip_force_n) CheckGripForce(*condition.grip_force_n, "grip_force", &violations);
  CheckModelRules(condition, &violations);
  ThrowIfAny(std::move(violations));
}

Prediction PredictGraspAtPosture(const GraspCondition& condition, const HandPosture& posture) {
  // One forward kinematics for both the Jacobian and the joint positions.
  const std::array<FingerKinematics, kNumFingers> kinematics =
      ComputeHandKinematics(condition.hand, posture);
  return PredictGraspWith(condition, posture, HandJacobianOf(kinematics, condition.contacts),
                          JointPositionsOf(kinematics));
}

Prediction PredictGraspWithJacobian(const GraspCondition& condition, const HandPosture& posture,
                                    const HandJacobian& J) {
  return PredictGraspWith(condition, posture, J, ComputeJointPositions(condition.hand, posture));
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

}  // namespace grasp::core
