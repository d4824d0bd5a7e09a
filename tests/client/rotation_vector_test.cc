// Rotation vectors typed on the command line, to the wire's quaternions and back.
#include "client/cpp/rotation_vector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace grasp::client {
namespace {

TEST(RotationVector, RoundTripsThroughTheQuaternionAndMatchesKnownRotations) {
  const v1::Quaternion identity = QuaternionFromRotationVector(0, 0, 0);
  EXPECT_EQ(identity.w(), 1.0);
  EXPECT_EQ(identity.x(), 0.0);
  // A half turn about z: w = cos(pi/2) = 0, z = 1.
  const v1::Quaternion half = QuaternionFromRotationVector(0, 0, std::numbers::pi);
  EXPECT_NEAR(half.w(), 0.0, 1e-15);
  EXPECT_NEAR(half.z(), 1.0, 1e-15);
  for (const auto& r :
       {std::array<double, 3>{0.3, -0.2, 0.1}, std::array<double, 3>{-1.0, 2.0, 0.5},
        std::array<double, 3>{1e-9, 0.0, -2e-9}, std::array<double, 3>{0.0, 3.0, 0.0}}) {
    const v1::Quaternion q = QuaternionFromRotationVector(r[0], r[1], r[2]);
    EXPECT_NEAR(q.w() * q.w() + q.x() * q.x() + q.y() * q.y() + q.z() * q.z(), 1.0, 1e-15);
    const std::array<double, 3> back = RotationVectorFromQuaternion(q);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(back[i], r[i], 1e-12) << i;
  }
  // -q is the same rotation; an unnormalised quaternion is normalised first.
  v1::Quaternion q = QuaternionFromRotationVector(0.4, 0.0, 0.0);
  q.set_w(-2 * q.w());
  q.set_x(-2 * q.x());
  EXPECT_NEAR(RotationVectorFromQuaternion(q)[0], 0.4, 1e-12);
}

}  // namespace
}  // namespace grasp::client
