#include "client/cpp/rotation_vector.h"

#include <cmath>

namespace grasp::client {

v1::Quaternion QuaternionFromRotationVector(double rx, double ry, double rz) {
  const double angle = std::sqrt(rx * rx + ry * ry + rz * rz);
  v1::Quaternion q;
  q.set_w(std::cos(angle / 2));
  // sin(angle/2)/angle, with its limit 1/2 at 0.
  const double s = angle > 1e-12 ? std::sin(angle / 2) / angle : 0.5;
  q.set_x(s * rx);
  q.set_y(s * ry);
  q.set_z(s * rz);
  return q;
}

std::array<double, 3> RotationVectorFromQuaternion(const v1::Quaternion& q) {
  double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  const double norm = std::sqrt(w * w + x * x + y * y + z * z);
  if (norm == 0.0) return {0.0, 0.0, 0.0};
  w /= norm, x /= norm, y /= norm, z /= norm;
  if (w < 0) w = -w, x = -x, y = -y, z = -z;  // the same rotation, angle in [0, pi]
  const double v = std::sqrt(x * x + y * y + z * z);
  if (v < 1e-15) return {2 * x, 2 * y, 2 * z};
  const double angle = 2 * std::atan2(v, w);
  return {angle * x / v, angle * y / v, angle * z / v};
}

}  // namespace grasp::client
