#include "grasp/core/hand/dh_row.h"

#include <cmath>

namespace grasp::core {

RigidTransform DhTransform(const DhRow& row, double joint_angle_rad) {
  const double theta = row.theta_rad + joint_angle_rad;
  const double ct = std::cos(theta);
  const double st = std::sin(theta);
  const double ca = std::cos(row.alpha_rad);
  const double sa = std::sin(row.alpha_rad);
  RigidTransform X = RigidTransform::Identity();
  X.linear() << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca;
  X.translation() << row.a_m * ct, row.a_m * st, row.d_m;
  return X;
}

}  // namespace grasp::core
