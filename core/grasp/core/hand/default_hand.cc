// The default human hand. Sources (see also docs/model.md):
//  [Paper]   the model's paper, Table 1 (DH structure) and section 4.1 (theta_DIP = 2/3 theta_PIP).
//  [An83]    An et al. 1983, index phalanges 43.6 / 24.7 / 19.7 mm.
//  [Biggs99] Biggs 1999, middle phalanges 49.5 / 31.9 / 20.0 mm.
//  [Myo]     MyoHand model (MyoHub/myo_sim): wrist-centred joint positions, mm: thumb CMC
//            (26.5, -25.0, -10.5), index MCP (22.2, -80.9, 11.0), middle MCP (4.7, -80.6, 11.5);
//            thumb MC / PP / DP 35.9 / 31.1 / 23.7 mm.
//  [Buch92]  Buchholz, Armstrong & Goldstein 1992: thumb MC / PP / DP 47.7 / 37.2 / 30.0 mm at a
//            hand length of 190 mm.
//  [Flan99]  Flanagan, Burstedt & Johansson 1999: fingers about 42.5 mm apart, thumb about 55 mm
//            from either finger.
//  [A]       an assumption of this project, stated where it is used.
#include "grasp/core/hand/default_hand.h"

#include <numbers>

namespace grasp::core {
namespace {

constexpr double kMm = 1e-3;
constexpr double kDeg = std::numbers::pi / 180.0;

JointLimit Limit(double lower_deg, double upper_deg) {
  return {lower_deg * kDeg, upper_deg * kDeg};
}

// Index and middle: a fixed row to the MCP, then MCP ab/adduction, MCP flexion, PIP, DIP.
FingerModel LongFinger(double metacarpal_m, double theta_m_rad, double pp_m, double mp_m,
                       double dp_m) {
  FingerModel f;
  f.fixed_row = {metacarpal_m, 0.0, 0.0, theta_m_rad};
  f.joint_rows = {DhRow{0.0, -90.0 * kDeg, 0.0, 0.0}, DhRow{pp_m, 0.0, 0.0, 0.0},
                  DhRow{mp_m, 0.0, 0.0, 0.0}, DhRow{dp_m, 0.0, 0.0, 0.0}};
  // [A] ranges: MCP ab/adduction -25..25 deg, MCP flexion -10..90, PIP 0..110, DIP 0..90 (typical
  // active ranges; without limits inverse kinematics returns 80 deg of abduction).
  f.limits = {Limit(-25, 25), Limit(-10, 90), Limit(0, 110), Limit(0, 90)};
  return f;
}

}  // namespace

HandModel DefaultHandModel() {
  // Palm frame P: origin at the wrist, x along the middle metacarpal, z dorsal, y radial (right
  // hand). [Myo] joint positions rotated so that the middle MCP lies on x give the fixed rows.
  HandModel hand;
  FingerModel thumb;
  // Table 1 thumb row 1 (a1, 75 deg, d1, theta_t): a1 = 36.4 mm, d1 = -10.5 mm, theta_t = 43.4 deg
  // from [Myo]'s thumb CMC position; alpha 75 deg [Paper].
  thumb.fixed_row = {36.4 * kMm, 75.0 * kDeg, -10.5 * kMm, 43.4 * kDeg};
  // [A] thumb MC / PP / DP 40 / 33 / 27 mm, between [Buch92] and [Myo].
  thumb.joint_rows = {DhRow{0.0, 90.0 * kDeg, 0.0, 0.0}, DhRow{40.0 * kMm, 90.0 * kDeg, 0.0, 0.0},
                      DhRow{33.0 * kMm, 0.0, 0.0, 0.0}, DhRow{27.0 * kMm, 0.0, 0.0, 0.0}};
  // [A] thumb ranges, wide enough for the tripod layouts of the experiment: TM joints -90..90 deg,
  // MCP -30..90, IP -20..90.
  thumb.limits = {Limit(-90, 90), Limit(-90, 90), Limit(-30, 90), Limit(-20, 90)};
  hand.fingers[FingerIndex(Finger::kThumb)] = thumb;
  // Index: mci = 83.9 mm at theta_in = 12 deg [Myo]; phalanges [An83].
  hand.fingers[FingerIndex(Finger::kIndex)] =
      LongFinger(83.9 * kMm, 12.0 * kDeg, 43.6 * kMm, 24.7 * kMm, 19.7 * kMm);
  // Middle: mcm = 80.7 mm on the palm's x axis [Myo]; phalanges [Biggs99].
  hand.fingers[FingerIndex(Finger::kMiddle)] =
      LongFinger(80.7 * kMm, 0.0, 49.5 * kMm, 31.9 * kMm, 20.0 * kMm);
  hand.dip_pip_ratio = 2.0 / 3.0;  // [Paper] 4.1
  return hand;
}

RigidTransform DefaultPalmPose() {
  // [A] palm facing down over the object: P's x along O's +y, P's z along O's +z, so P's y (radial)
  // is O's -x; wrist at (10, -100, 65) mm in O.
  RigidTransform X_OP = RigidTransform::Identity();
  X_OP.linear().col(0) = Vector3::UnitY();
  X_OP.linear().col(1) = -Vector3::UnitX();
  X_OP.linear().col(2) = Vector3::UnitZ();
  X_OP.translation() = Vector3(10.0, -100.0, 65.0) * kMm;
  return X_OP;
}

double DefaultThumbIpAngle() { return 20.0 * kDeg; }  // [A]

double DefaultFrictionCoefficient() { return 1.0; }  // [A] coarse surfaces, skin mu 0.6-1.0

double DefaultObjectWeight() { return 2.0; }  // [A] a 200 g object

TripodContacts ExampleContacts() {
  // [Flan99] layout: thumb (0, -35, 0) mm, index (-21, 20, 0), middle (21, 20, 0): the fingers
  // 42 mm apart, the thumb about 55 mm from each. [A] each surface vertical, facing O's origin.
  TripodContacts contacts;
  const Vector3 positions[3] = {
      {0.0, -35.0 * kMm, 0.0}, {-21.0 * kMm, 20.0 * kMm, 0.0}, {21.0 * kMm, 20.0 * kMm, 0.0}};
  for (int i = 0; i < kNumFingers; ++i) {
    contacts[i].p_OC = positions[i];
    Vector3 towards_centre = -positions[i];
    towards_centre.z() = 0.0;
    contacts[i].n_O = towards_centre.normalized();
    contacts[i].friction_coefficient = DefaultFrictionCoefficient();
  }
  return contacts;
}

}  // namespace grasp::core
