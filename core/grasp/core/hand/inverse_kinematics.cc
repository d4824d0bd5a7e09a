#include "grasp/core/hand/inverse_kinematics.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>

#include "grasp/core/grasp_error.h"
#include "grasp/core/hand/closed_form_inverse_kinematics.h"
#include "grasp/core/input_rules.h"

namespace grasp::core {
namespace {

// Joint angles as an affine map of the three free variables u: q = M u + o.
struct PostureRule {
  Eigen::Matrix<double, 4, 3> M{Eigen::Matrix<double, 4, 3>::Zero()};
  Vector4 o{Vector4::Zero()};
  Vector3 lower;
  Vector3 upper;
};

PostureRule MakeRule(const HandModel& hand, Finger finger, double thumb_ip_rad) {
  PostureRule rule;
  rule.M(0, 0) = 1.0;
  rule.M(1, 1) = 1.0;
  rule.M(2, 2) = 1.0;
  const FingerModel& model = hand.finger(finger);
  for (int k = 0; k < 3; ++k) {
    rule.lower[k] = model.limits[k].lower_rad;
    rule.upper[k] = model.limits[k].upper_rad;
  }
  if (finger == Finger::kThumb) {
    RuleViolations violations;
    CheckThumbIpAngle(model, thumb_ip_rad, "thumb_ip_angle", &violations);
    ThrowIfAny(std::move(violations));
    rule.o[3] = thumb_ip_rad;
  } else {
    const double r = hand.dip_pip_ratio;
    rule.M(3, 2) = r;
    if (r > 0.0) {  // the DIP limit bounds the PIP angle too
      rule.lower[2] = std::max(rule.lower[2], model.limits[3].lower_rad / r);
      rule.upper[2] = std::min(rule.upper[2], model.limits[3].upper_rad / r);
    } else if (!model.limits[3].Contains(0.0)) {
      rule.upper[2] = rule.lower[2] - 1.0;  // empty: no posture satisfies the limits
    }
  }
  return rule;
}

struct Attempt {
  Vector3 u;
  double residual_m;
  /// Fingertip minus target, m, in O.
  Vector3 miss_O;
};

Attempt DampedLeastSquares(const FingerModel& model, const PostureRule& rule,
                           const RigidTransform& X_OP, const Vector3& target, Vector3 u,
                           const InverseKinematicsOptions& options) {
  auto residual = [&](const Vector3& uu, FingerKinematics* kin) {
    *kin = ComputeFingerKinematics(model, X_OP, rule.M * uu + rule.o);
    return Vector3(kin->X_OT.translation() - target);
  };
  FingerKinematics kin;
  Vector3 e = residual(u, &kin);
  double lambda = 1e-3;
  for (int it = 0; it < options.max_iterations && e.norm() > options.tolerance_m; ++it) {
    const Matrix3 Ju = ComputeFingerJacobian(kin, kin.X_OT.translation()) * rule.M;
    const Matrix3 H = Ju.transpose() * Ju;
    bool improved = false;
    while (lambda < 1e10) {
      Matrix3 damped = H;
      damped.diagonal().array() += lambda * (H.diagonal().array() + 1e-12);
      const Vector3 du = damped.partialPivLu().solve(-Ju.transpose() * e);
      const Vector3 candidate = (u + du).cwiseMax(rule.lower).cwiseMin(rule.upper);
      FingerKinematics candidate_kin;
      const Vector3 candidate_e = residual(candidate, &candidate_kin);
      if (candidate_e.norm() < e.norm()) {
        u = candidate;
        e = candidate_e;
        kin = candidate_kin;
        lambda = std::max(lambda / 3.0, 1e-12);
        improved = true;
        break;
      }
      lambda *= 4.0;
    }
    if (!improved) break;  // a local minimum of the distance within the limits
  }
  return {u, e.norm(), e};
}

// (x, y, z) in mm to 0.1 mm: short enough for a status line, fine enough to type back.
std::string Millimetres(const Vector3& p_m) {
  char text[96];
  std::snprintf(text, sizeof text, "(%.1f, %.1f, %.1f) mm", 1e3 * p_m.x(), 1e3 * p_m.y(),
                1e3 * p_m.z());
  return text;
}

std::string UnreachableRule(Finger finger, double miss_distance_m, const Vector3& p_OC,
                            const std::optional<Vector3>& palm_shift_O, const Vector3& p_OP) {
  if (!palm_shift_O) {
    return Describe("the ", FingerName(finger), " cannot reach its contact ", Millimetres(p_OC),
                    " in any posture within its joint limits");
  }
  // The shift that puts the closest fingertip on the contact, and 1 mm more: the contact is then
  // inside the reach rather than on its edge, where a rounded position could still miss.
  const Vector3 shift = *palm_shift_O * (1.0 + kUnreachableMarginM / palm_shift_O->norm());
  return Describe("the ", FingerName(finger), " cannot reach its contact ", Millimetres(p_OC),
                  " within its joint limits: it misses by ", std::round(1e4 * miss_distance_m) / 10,
                  " mm; move the palm by ", Millimetres(shift), " in the object frame, to ",
                  Millimetres(p_OP + shift));
}

}  // namespace

UnreachableContactError::UnreachableContactError(Finger finger, double miss_distance_m,
                                                 const Vector3& p_OC,
                                                 std::optional<Vector3> palm_shift_O,
                                                 const Vector3& p_OP)
    : GraspError(Describe("contacts[", FingerIndex(finger), "]"),
                 UnreachableRule(finger, miss_distance_m, p_OC, palm_shift_O, p_OP)),
      finger_(finger),
      miss_distance_m_(miss_distance_m),
      palm_shift_O_(palm_shift_O) {}

Vector4 SolveFingerInverseKinematics(const HandModel& hand, Finger finger,
                                     const RigidTransform& X_OP, const Vector3& p_OC,
                                     double thumb_ip_rad, const InverseKinematicsOptions& options) {
  const PostureRule rule = MakeRule(hand, finger, thumb_ip_rad);
  const FingerModel& model = hand.finger(finger);
  if ((rule.lower.array() > rule.upper.array()).any()) {
    throw UnreachableContactError(finger, std::numeric_limits<double>::infinity(), p_OC);
  }
  if (options.closed_form) {
    if (const std::optional<Vector4> q = SolveFingerInverseKinematicsClosedForm(
            hand, finger, X_OP, p_OC, thumb_ip_rad, options.tolerance_m)) {
      return *q;
    }
  }
  // Starts on a 3x3x3 grid over the free ranges: the middle of the ranges first (it usually
  // converges), then the others in order of how close their fingertip already is to the contact.
  constexpr std::array<double, 3> kFractions = {0.5, 0.2, 0.8};
  struct Start {
    Vector3 u;
    double distance;
    int rank;
  };
  std::array<Start, 27> starts;
  int count = 0;
  for (int sum = 0; sum <= 6; ++sum) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        const int k = sum - i - j;
        if (k < 0 || k > 2) continue;
        const Vector3 fraction(kFractions[i], kFractions[j], kFractions[k]);
        const Vector3 u = rule.lower.array() + fraction.array() * (rule.upper - rule.lower).array();
        starts[count] = {u, 0.0, count};
        ++count;
      }
    }
  }
  Attempt best = DampedLeastSquares(model, rule, X_OP, p_OC, starts[0].u, options);
  if (best.residual_m <= options.tolerance_m) return rule.M * best.u + rule.o;
  for (Start& start : starts) {
    start.distance =
        (ComputeFingerKinematics(model, X_OP, rule.M * start.u + rule.o).X_OT.translation() - p_OC)
            .norm();
  }
  std::sort(starts.begin() + 1, starts.end(), [](const Start& a, const Start& b) {
    return a.distance < b.distance || (a.distance == b.distance && a.rank < b.rank);
  });
  for (auto it = starts.begin() + 1; it != starts.end(); ++it) {
    const Start& start = *it;
    const Attempt attempt = DampedLeastSquares(model, rule, X_OP, p_OC, start.u, options);
    if (attempt.residual_m <= options.tolerance_m) return rule.M * attempt.u + rule.o;
    if (attempt.residual_m < best.residual_m) best = attempt;
  }
  // The palm carries the fingertip rigidly at fixed joint angles: shifting it by -miss puts the
  // closest fingertip found on the contact.
  throw UnreachableContactError(finger, best.residual_m, p_OC, Vector3(-best.miss_O),
                                X_OP.translation());
}

HandPosture SolveHandInverseKinematics(const HandModel& hand, const RigidTransform& X_OP,
                                       const TripodContacts& contacts, double thumb_ip_rad,
                                       const InverseKinematicsOptions& options) {
  HandPosture posture;
  posture.X_OP = X_OP;
  for (Finger f : kAllFingers) {
    posture.q.segment<kJointsPerFinger>(4 * FingerIndex(f)) = SolveFingerInverseKinematics(
        hand, f, X_OP, contacts[FingerIndex(f)].p_OC, thumb_ip_rad, options);
  }
  return posture;
}

}  // namespace grasp::core
