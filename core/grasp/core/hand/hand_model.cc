#include "grasp/core/hand/hand_model.h"

#include <cmath>

#include "grasp/core/grasp_error.h"

namespace grasp::core {

void CheckHandModel(const HandModel& hand, RuleViolations* out) {
  for (Finger f : kAllFingers) {
    CheckFingerModel(hand.finger(f), "hand.fingers[" + std::to_string(FingerIndex(f)) + "]", out);
  }
  if (!std::isfinite(hand.dip_pip_ratio) || hand.dip_pip_ratio < 0.0) {
    out->push_back(
        {"hand.dip_pip_ratio", Describe("must be finite and >= 0, got ", hand.dip_pip_ratio)});
  }
}

void ValidateHandModel(const HandModel& hand) {
  RuleViolations violations;
  CheckHandModel(hand, &violations);
  ThrowIfAny(std::move(violations));
}

std::array<FingerKinematics, kNumFingers> ComputeHandKinematics(const HandModel& hand,
                                                                const HandPosture& posture) {
  std::array<FingerKinematics, kNumFingers> kin;
  for (Finger f : kAllFingers) {
    kin[FingerIndex(f)] =
        ComputeFingerKinematics(hand.finger(f), posture.X_OP, posture.finger_q(f));
  }
  return kin;
}

std::array<Vector3, kNumFingers> ComputeFingertipPositions(const HandModel& hand,
                                                           const HandPosture& posture) {
  const auto kin = ComputeHandKinematics(hand, posture);
  return {kin[0].X_OT.translation(), kin[1].X_OT.translation(), kin[2].X_OT.translation()};
}

std::array<FingerJointPositions, kNumFingers> ComputeJointPositions(const HandModel& hand,
                                                                    const HandPosture& posture) {
  return JointPositionsOf(ComputeHandKinematics(hand, posture));
}

std::array<FingerJointPositions, kNumFingers> JointPositionsOf(
    const std::array<FingerKinematics, kNumFingers>& kin) {
  std::array<FingerJointPositions, kNumFingers> positions;
  for (int i = 0; i < kNumFingers; ++i) {
    for (int j = 0; j < kJointsPerFinger; ++j) positions[i][j] = kin[i].p_OJ[j];
    positions[i][kJointsPerFinger] = kin[i].X_OT.translation();
  }
  return positions;
}

HandJacobian ComputeHandJacobian(const HandModel& hand, const HandPosture& posture,
                                 const TripodContacts& contacts) {
  return HandJacobianOf(ComputeHandKinematics(hand, posture), contacts);
}

HandJacobian HandJacobianOf(const std::array<FingerKinematics, kNumFingers>& kin,
                            const TripodContacts& contacts) {
  HandJacobian J = HandJacobian::Zero();
  for (int i = 0; i < kNumFingers; ++i) {
    J.block<3, kJointsPerFinger>(3 * i, kJointsPerFinger * i) =
        ComputeFingerJacobian(kin[i], contacts[i].p_OC);
  }
  return J;
}

}  // namespace grasp::core
