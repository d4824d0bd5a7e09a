#include "grasp/core/hand/average_posture.h"

#include "grasp/core/grasp_error.h"
#include "grasp/core/hand/default_hand.h"
#include "grasp/core/hand/inverse_kinematics.h"

namespace grasp::core {

AveragePosture ComputeAveragePosture(const std::vector<const GraspCondition*>& conditions) {
  AveragePosture average;
  int count = 0;
  Vector3 position = Vector3::Zero();
  Eigen::Vector4d quaternion = Eigen::Vector4d::Zero();
  double thumb_ip = 0.0;
  TripodContacts contacts;
  for (auto& c : contacts) c.p_OC.setZero();
  std::optional<Eigen::Quaterniond> reference;
  for (const GraspCondition* condition : conditions) {
    const GraspCondition& c = *condition;
    ++count;
    position += c.X_OP.translation();
    Eigen::Quaterniond q(c.X_OP.linear());
    if (!reference) reference = q;
    if (q.dot(*reference) < 0.0) q.coeffs() = -q.coeffs();  // same hemisphere before averaging
    quaternion += q.coeffs();
    thumb_ip += c.thumb_ip_rad;
    for (int f = 0; f < kNumFingers; ++f) contacts[f].p_OC += c.contacts[f].p_OC;
  }
  if (count == 0) return average;
  RigidTransform X_OP = RigidTransform::Identity();
  X_OP.translation() = position / count;
  Eigen::Quaterniond mean;
  mean.coeffs() = quaternion.normalized();
  X_OP.linear() = mean.toRotationMatrix();
  for (auto& c : contacts) c.p_OC /= count;
  const HandModel hand = DefaultHandModel();
  try {
    average.posture = SolveHandInverseKinematics(hand, X_OP, contacts, thumb_ip / count);
    average.J = ComputeHandJacobian(hand, *average.posture, contacts);
  } catch (const GraspError& e) {
    average.error = std::string("average posture: ") + e.what();
  }
  return average;
}

}  // namespace grasp::core
