#include "grasp/core/predict_grasp.h"

#include <cmath>
#include <utility>

#include "grasp/core/external_wrench.h"
#include "grasp/core/grasp_matrix.h"
#include "grasp/core/input_rules.h"
#include "grasp/core/soft_finger.h"

namespace grasp {

namespace {

// The model rules, read from the table: what the model needs and what it supports.
void CheckModelRules(const GraspCondition& condition, RuleViolations* violations) {
  const ModelDescription& model = DescribeModel(condition.model);
  if (model.needs_grip_force && !condition.grip_force_n) {
    violations->push_back({"grip_force", Describe("the ", model.display_name, " model needs a grip force")});
  }
  if (model.uses_stability_options) CheckStabilityOptions(condition.stability, "stability", violations);
  if (!model.supports_soft_fingers && HasSoftContacts(condition.contacts)) {
    violations->push_back({"model", Describe("the ", model.display_name,
                                             " model does not model soft-finger contacts (use hard fingers)")});
  }
}

}  // namespace

void ValidateGraspCondition(const GraspCondition& condition) {
  RuleViolations violations;
  if (CollectViolations(&violations, "", [&] { ValidateContacts(condition.contacts); })) {
    CollectViolations(&violations, "", [&] { CheckContactLayout(condition.contacts); });
  }
  CollectViolations(&violations, "", [&] { ValidateHandModel(condition.hand); });
  const RigidTransform& X = condition.X_OP;
  if (!X.matrix().allFinite()) {
    violations.push_back({"palm_pose", "must be finite"});
  } else {
    const Matrix3 R = X.linear();
    if (!(R.transpose() * R).isApprox(Matrix3::Identity(), 1e-9) || R.determinant() < 0.0) {
      violations.push_back({"palm_pose", "rotation must be orthonormal and proper"});
    }
  }
  if (condition.joint_angles && !condition.joint_angles->allFinite()) {
    violations.push_back({"joint_angles", "must be finite"});
  }
  CollectViolations(&violations, "", [&] { ValidateWeights(condition.weights); });
  if (condition.weights_negative) {
    CollectViolations(&violations, "", [&] { ValidateWeights(*condition.weights_negative, "weights_negative"); });
  }
  CollectViolations(&violations, "", [&] { ValidateWrench(condition.w_ext); });
  if (condition.grip_force_n) CheckGripForce(*condition.grip_force_n, "grip_force", &violations);
  CheckModelRules(condition, &violations);
  ThrowIfAny(std::move(violations));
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
