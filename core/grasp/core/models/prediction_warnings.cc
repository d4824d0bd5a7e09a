#include "grasp/core/models/prediction_warnings.h"

#include <string>

#include "grasp/core/grasp_error.h"

namespace grasp::core {

void AppendPredictionWarnings(const GraspCondition& condition, const Prediction& prediction,
                              Warnings* out) {
  const bool no_load = condition.w_ext.isZero(0.0) && !condition.grip_force_n;
  if (no_load) {
    out->push_back(
        {WarningReason::kNoLoad, "",
         "no external wrench and no grip force: by the model every contact force is zero "
         "(give the object's weight, a wrench or a grip force)"});
  } else if (!prediction.solution.focus.defined) {
    out->push_back({WarningReason::kFocusUndefined, "focus",
                    Describe("the force focus is undefined: ", prediction.solution.focus.lines_used,
                             " force line(s) in the contact plane, or parallel lines")});
  }
  for (Finger finger : kAllFingers) {
    const FingerModel& model = condition.hand.finger(finger);
    const Vector4 q = prediction.posture.finger_q(finger);
    for (int j = 0; j < kJointsPerFinger; ++j) {
      const JointLimit& limit = model.limits[j];
      const bool at_lower = q[j] <= limit.lower_rad + kJointLimitToleranceRad;
      const bool at_upper = q[j] >= limit.upper_rad - kJointLimitToleranceRad;
      if (!at_lower && !at_upper) continue;
      const bool beyond = q[j] < limit.lower_rad - kJointLimitToleranceRad ||
                          q[j] > limit.upper_rad + kJointLimitToleranceRad;
      const int k = kJointsPerFinger * FingerIndex(finger) + j;
      out->push_back(
          {WarningReason::kPostureAtJointLimit,
           "posture.joint_angles_rad[" + std::to_string(k) + "]",
           Describe(FingerName(finger), " joint ", j + 1, beyond ? " beyond" : " at", " its ",
                    at_lower ? "lower" : "upper", " limit ",
                    at_lower ? limit.lower_rad : limit.upper_rad, " rad (q = ", q[j], " rad)")});
    }
  }
}

}  // namespace grasp::core
