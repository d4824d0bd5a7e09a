#include "grasp/core/predict_grasp.h"

#include <cmath>
#include <utility>

#include "grasp/core/external_wrench.h"
#include "grasp/core/grasp_matrix.h"
#include "grasp/core/input_rules.h"
#include "grasp/core/soft_finger.h"
#include "grasp/core/virtual_finger.h"

namespace grasp {

bool NeedsGripForce(GraspModel model) { return model != GraspModel::kMinimumTorque; }

namespace {

const char* ModelName(GraspModel model) {
  switch (model) {
    case GraspModel::kMinimumTorque:
      return "minimum-torque";
    case GraspModel::kVirtualFinger:
      return "virtual-finger";
    case GraspModel::kStableMinTorque:
      return "stable minimum-torque";
    case GraspModel::kTorqueStabilityTradeoff:
      return "torque-stability trade-off";
  }
  return "unknown";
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
  if (NeedsGripForce(condition.model) && !condition.grip_force_n) {
    violations.push_back({"grip_force", Describe("the ", ModelName(condition.model), " model needs a grip force")});
  }
  if (condition.model == GraspModel::kStableMinTorque || condition.model == GraspModel::kTorqueStabilityTradeoff) {
    CheckStabilityOptions(condition.stability, "stability", &violations);
  }
  if (HasSoftContacts(condition.contacts) && condition.model != GraspModel::kMinimumTorque) {
    violations.push_back({"model", Describe("soft-finger contacts are modelled for minimum torque only, not the ",
                                            ModelName(condition.model), " model")});
  }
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
  if (NeedsGripForce(condition.model) && !condition.grip_force_n) {
    throw GraspError("grip_force", Describe("the ", ModelName(condition.model), " model needs a grip force"));
  }
  SolverReport report{SolverStatus::kConverged, 0, "closed form (least squares)"};
  if (HasSoftContacts(condition.contacts)) {
    if (condition.model != GraspModel::kMinimumTorque) {
      throw GraspError("model", "soft-finger contacts are modelled for minimum torque only");
    }
    const SoftFingerProblem soft =
        MakeSoftFingerProblem(condition.contacts, condition.hand, posture, J, condition.weights,
                              condition.weights_negative.value_or(condition.weights), condition.w_ext);
    const SoftFingerSolution solved = SolveSoftFingerMinTorque(soft, condition.grip_force_n, condition.search);
    prediction.solution = DescribeSoftFingerSolution(soft, solved.z);
    report = solved.report;
  } else if (condition.model == GraspModel::kStableMinTorque || condition.model == GraspModel::kTorqueStabilityTradeoff) {
    const StableSolution solved =
        condition.model == GraspModel::kStableMinTorque
            ? SolveStableMinTorque(condition.contacts, problem, *condition.grip_force_n, condition.stability)
            : SolveTorqueStabilityTradeoff(condition.contacts, problem, *condition.grip_force_n, condition.stability);
    prediction.solution = DescribeSolution(condition.contacts, problem, solved.y);
    report = solved.report;
  } else if (condition.model == GraspModel::kVirtualFinger) {
    const VirtualFingerSolution solved =
        SolveVirtualFinger(condition.contacts, problem, *condition.grip_force_n, condition.virtual_finger);
    prediction.solution = DescribeSolution(condition.contacts, problem, solved.y);
    report = solved.report;
  } else if (condition.grip_force_n) {
    const GripForceSolution solved =
        SolveMinTorqueAtGripForce(problem, *condition.grip_force_n, condition.search);
    prediction.solution = DescribeSolution(condition.contacts, problem, solved.y);
    report = solved.report;
  } else {
    prediction.solution =
        DescribeSolution(condition.contacts, problem, SolveMinTorqueUnconstrained(problem));
  }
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
