#pragma once
/// @file
/// One row of a standard Denavit-Hartenberg table (paper Table 1).

#include "grasp/core/types.h"

namespace grasp::core {

/// Standard DH parameters. The row's transform is Rz(theta) Tz(d) Tx(a) Rx(alpha), with
/// theta = theta_rad + the joint angle for a joint row, and theta = theta_rad for a fixed row.
struct DhRow {
  double a_m{0.0};        ///< link length a, m
  double alpha_rad{0.0};  ///< link twist alpha, rad
  double d_m{0.0};        ///< link offset d, m
  double theta_rad{0.0};  ///< fixed angle (fixed row) or offset added to the joint angle, rad
};

/// The homogeneous transform of `row` at joint angle `joint_angle_rad` (0 for a fixed row).
RigidTransform DhTransform(const DhRow& row, double joint_angle_rad = 0.0);

}  // namespace grasp::core
