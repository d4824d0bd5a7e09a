#include "grasp/core/hand/closed_form_inverse_kinematics.h"

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "grasp/core/hand/dh_row.h"
#include "grasp/core/hand/finger_model.h"

namespace grasp::core {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
// DH parameters within this (m or rad) of the structure the closed form assumes count as that
// structure; forward kinematics checks the result against the tolerance anyway.
constexpr double kStructureTolerance = 1e-12;
// Axes whose twist has |sin| below this count as parallel: the closed form does not apply.
constexpr double kMinSinTwist = 1e-3;
// A candidate this far (rad) outside a limit still counts when postures are counted, so that no
// second posture damped least squares could reach at a clamped limit goes unseen.
constexpr double kLimitSlackRad = 1e-4;
// A contact closer than this (m) to the axis of the joint that would turn it towards it leaves that
// joint's angle (nearly) undetermined: several postures.
constexpr double kDegenerateM = 1e-5;
// The largest difference (rad) from damped least squares's posture the closed form accepts: it
// falls back where the Jacobian is so ill-conditioned that the tolerance allows more.
constexpr double kAgreementRad = 5e-10;
// Subdivisions allowed when isolating the roots of the planar chain's distance equation.
constexpr int kMaxBisectionDepth = 10;
// Initial sampling step of that equation, rad of joint 3.
constexpr double kInitialStepRad = 0.5;

// The free joint angles (joints 1..3) as SolveFingerInverseKinematics bounds them.
struct FreeRanges {
  Vector3 lower;
  Vector3 upper;
};

// The postures found within the limits (+ kLimitSlackRad): the first, and how many (2 stands for
// "two or more").
class Candidates {
 public:
  void Add(const Vector3& u) {
    if (count_ == 0) first_ = u;
    count_ = std::min(count_ + 1, 2);
  }
  bool several() const { return count_ >= 2; }
  int count() const { return count_; }
  const Vector3& first() const { return first_; }

 private:
  int count_{0};
  Vector3 first_{Vector3::Zero()};
};

// The angles angle + 2 pi k within [lower - slack, upper + slack], at most 2 of them (2 meaning two
// or more), in out[0..count).
int Turns(double angle, double lower, double upper, std::array<double, 2>* out) {
  const double lo = lower - kLimitSlackRad;
  const double hi = upper + kLimitSlackRad;
  const double k_min = std::ceil((lo - angle) / kTwoPi);
  const double k_max = std::floor((hi - angle) / kTwoPi);
  if (!(k_max >= k_min)) return 0;
  (*out)[0] = k_min == 0.0 ? angle : angle + kTwoPi * k_min;
  if (k_max == k_min) return 1;
  (*out)[1] = angle + kTwoPi * (k_min + 1.0);
  return 2;
}

bool IsZero(double value) { return std::abs(value) <= kStructureTolerance; }

// ---- Index and middle: the planar chain of joints 2..4 with joint 4 = r * joint 3. ----

// f(t) = |w(t)|^2 - L^2 with w(t) = a1 + a2 e^{i(th2 + t)} + a3 e^{i(th2 + th3 + (1 + r) t)}: the
// squared distance from joint 2 to the fingertip at joint 3 = t, minus the squared distance to
// reach (a1, a2, a3 here the lengths of joint rows 2, 3, 4 and th2, th3 the theta offsets of rows
// 3, 4). Written as c + sum_k A_k cos(w_k t + phi_k), with bounds on |f''| and |f'''|.
class DistanceEquation {
 public:
  struct Sample {
    double t;
    double f;
    double df;
    double ddf;
  };

  DistanceEquation(double a1, double a2, double a3, double th2, double th3, double r)
      : amplitude_{2.0 * a1 * a2, 2.0 * a1 * a3, 2.0 * a2 * a3},
        frequency_{1.0, 1.0 + r, r},
        phase_{th2, th2 + th3, th3},
        constant_(a1 * a1 + a2 * a2 + a3 * a3) {
    for (int k = 0; k < 3; ++k) {
      const double w = std::abs(frequency_[k]);
      max_d2_ += std::abs(amplitude_[k]) * w * w;
      max_d3_ += std::abs(amplitude_[k]) * w * w * w;
    }
  }

  void set_target(double squared_distance) { target_ = squared_distance; }
  double max_d2() const { return max_d2_; }
  double max_d3() const { return max_d3_; }

  Sample Evaluate(double t) const {
    Sample s{t, constant_ - target_, 0.0, 0.0};
    for (int k = 0; k < 3; ++k) {
      const double angle = frequency_[k] * t + phase_[k];
      const double c = std::cos(angle);
      const double sn = std::sin(angle);
      const double w = frequency_[k];
      s.f += amplitude_[k] * c;
      s.df -= amplitude_[k] * w * sn;
      s.ddf -= amplitude_[k] * w * w * c;
    }
    return s;
  }

 private:
  std::array<double, 3> amplitude_;
  std::array<double, 3> frequency_;
  std::array<double, 3> phase_;
  double constant_;
  double target_{0.0};
  double max_d2_{0.0};
  double max_d3_{0.0};
};

// The roots of a DistanceEquation on a range: up to two (2 meaning two or more, or not isolated).
struct Roots {
  int count{0};
  std::array<double, 2> t{};
  void Add(double root) {
    if (count < 2) t[count] = root;
    count = std::min(count + 1, 2);
  }
};

// The root in (a.t, b.t), where f changes sign and has only that root: Newton's method kept inside
// the bracket, bisecting when a step would leave it.
double RefineRoot(const DistanceEquation& eq, DistanceEquation::Sample a,
                  DistanceEquation::Sample b) {
  const bool rising = a.f < 0.0;
  DistanceEquation::Sample x = std::abs(a.f) < std::abs(b.f) ? a : b;
  for (int it = 0; it < 100; ++it) {
    const double newton = x.t - x.f / x.df;
    const bool inside = newton >= a.t && newton <= b.t;
    if (inside && std::abs(newton - x.t) <=
                      4.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(x.t))) {
      return newton;
    }
    const double t = inside && newton != a.t && newton != b.t ? newton : 0.5 * (a.t + b.t);
    if (t <= a.t || t >= b.t) break;  // the bracket is down to adjacent doubles
    x = eq.Evaluate(t);
    if (x.f == 0.0) break;
    ((x.f < 0.0) == rising ? a : b) = x;
  }
  return x.t;
}

// Adds the roots of `eq` inside (a.t, b.t) to `roots`, or marks them several when they cannot be
// isolated with certainty. A root at a sample is added where the sample is made.
void IsolateRoots(const DistanceEquation& eq, const DistanceEquation::Sample& a,
                  const DistanceEquation::Sample& b, int depth, Roots* roots) {
  if (roots->count >= 2) return;
  const double h = b.t - a.t;
  // f' keeps its sign on the interval: from both ends (first order), or from one end where f' grows
  // away from it (second order).
  const bool monotone =
      (a.df * b.df > 0.0 && std::abs(a.df) + std::abs(b.df) > eq.max_d2() * h) ||
      ((a.df == 0.0 || a.df * a.ddf > 0.0) && std::abs(a.ddf) > 0.5 * eq.max_d3() * h) ||
      ((b.df == 0.0 || b.df * b.ddf < 0.0) && std::abs(b.ddf) > 0.5 * eq.max_d3() * h);
  const bool sign_change = a.f * b.f < 0.0;
  if (monotone) {
    if (sign_change) roots->Add(RefineRoot(eq, a, b));
    return;
  }
  // Three roots need |f(a)| + |f(b)| <= max|f''| h^2; two need both |f| <= max|f''| h^2 / 2.
  if (sign_change && std::abs(a.f) + std::abs(b.f) > eq.max_d2() * h * h) {
    roots->Add(RefineRoot(eq, a, b));
    return;
  }
  if (!sign_change && std::min(std::abs(a.f), std::abs(b.f)) > 0.5 * eq.max_d2() * h * h) return;
  if (depth == 0) {
    roots->count = 2;
    return;
  }
  const DistanceEquation::Sample mid = eq.Evaluate(0.5 * (a.t + b.t));
  if (mid.f == 0.0) roots->Add(mid.t);
  IsolateRoots(eq, a, mid, depth - 1, roots);
  IsolateRoots(eq, mid, b, depth - 1, roots);
}

// The roots of `eq` on [lower, upper]; several when a root lies within `near_miss_f` of either end
// without crossing (a posture damped least squares may reach at the clamped limit).
Roots FindRoots(const DistanceEquation& eq, double lower, double upper, double near_miss_f) {
  Roots roots;
  const int intervals =
      std::clamp(static_cast<int>(std::ceil((upper - lower) / kInitialStepRad)), 1, 64);
  DistanceEquation::Sample a = eq.Evaluate(lower);
  if (a.f == 0.0) roots.Add(lower);
  if (std::abs(a.f) <= near_miss_f && a.f != 0.0) roots.count = 2;
  for (int i = 1; i <= intervals && roots.count < 2; ++i) {
    const double t = i == intervals ? upper : lower + (upper - lower) * i / intervals;
    const DistanceEquation::Sample b = eq.Evaluate(t);
    if (b.f == 0.0) roots.Add(t);
    if (i == intervals && std::abs(b.f) <= near_miss_f && b.f != 0.0) roots.count = 2;
    IsolateRoots(eq, a, b, kMaxBisectionDepth, &roots);
    a = b;
  }
  return roots;
}

// Index and middle. Joint 1 turns about z of frame F (after the fixed row); with joints 2..4
// parallel, the fingertip in the frame after joint row 1 is (x, y, D), D = d2 + d3 + d4, and in F
// Rz(th1 + q1) (a1 + x, c y - s D, d1 + s y + c D) (c, s of row 1's twist): the contact's height
// gives y, its distance from the axis a1 + x up to sign, its azimuth q1, and then
// |(x, y)| = |w(q3)| gives q3 and the direction of (x, y) q2.
ClosedFormStatus SolveLongFinger(const FingerModel& model, double r, const Vector3& p_F,
                                 const FreeRanges& ranges, double near_miss_m,
                                 Candidates* candidates) {
  const DhRow& row1 = model.joint_rows[0];
  const DhRow& row2 = model.joint_rows[1];
  const DhRow& row3 = model.joint_rows[2];
  const DhRow& row4 = model.joint_rows[3];
  const double s = std::sin(row1.alpha_rad);
  const double c = std::cos(row1.alpha_rad);
  if (std::abs(s) < kMinSinTwist || !IsZero(row2.alpha_rad) || !IsZero(row3.alpha_rad)) {
    return ClosedFormStatus::kNotApplicable;
  }
  const double D = row2.d_m + row3.d_m + row4.d_m;
  const double y = (p_F.z() - row1.d_m - c * D) / s;
  const double Y = c * y - s * D;
  const double axis_distance = std::hypot(p_F.x(), p_F.y());
  const double radial2 = axis_distance * axis_distance - Y * Y;
  if (radial2 < 0.0) {
    // The contact is closer to joint 1's axis than any fingertip at this height.
    return std::abs(Y) - axis_distance <= near_miss_m ? ClosedFormStatus::kSeveralSolutions
                                                      : ClosedFormStatus::kNoSolution;
  }
  if (axis_distance < kDegenerateM) return ClosedFormStatus::kSeveralSolutions;
  const double radial = std::sqrt(radial2);
  const double azimuth = std::atan2(p_F.y(), p_F.x());
  DistanceEquation eq(row2.a_m, row3.a_m, row4.a_m, row3.theta_rad, row4.theta_rad, r);
  const double reach = std::abs(row2.a_m) + std::abs(row3.a_m) + std::abs(row4.a_m);
  for (double sign : {1.0, -1.0}) {
    const double along = sign * radial;  // a1 + x
    const double x = along - row1.a_m;
    std::array<double, 2> q1;
    const int n1 = Turns(azimuth - std::atan2(Y, along) - row1.theta_rad, ranges.lower[0],
                         ranges.upper[0], &q1);
    if (n1 == 0) continue;
    const double distance2 = x * x + y * y;
    eq.set_target(distance2);
    // |f| = |rho^2 - L^2| <= 2 (reach + L) |rho - L|: a miss of near_miss_m at most this.
    const double near_miss_f = 2.0 * (reach + std::sqrt(distance2)) * near_miss_m;
    const Roots roots = FindRoots(eq, ranges.lower[2], ranges.upper[2], near_miss_f);
    if (roots.count >= 2) return ClosedFormStatus::kSeveralSolutions;
    for (int k = 0; k < roots.count; ++k) {
      const double t = roots.t[k];
      const double angle3 = row3.theta_rad + t;
      const double angle4 = angle3 + row4.theta_rad + r * t;
      const double wx = row2.a_m + row3.a_m * std::cos(angle3) + row4.a_m * std::cos(angle4);
      const double wy = row3.a_m * std::sin(angle3) + row4.a_m * std::sin(angle4);
      if (std::hypot(wx, wy) < kDegenerateM) return ClosedFormStatus::kSeveralSolutions;
      std::array<double, 2> q2;
      const int n2 = Turns(std::atan2(y, x) - std::atan2(wy, wx) - row2.theta_rad, ranges.lower[1],
                           ranges.upper[1], &q2);
      for (int i = 0; i < n1; ++i) {
        for (int j = 0; j < n2; ++j) candidates->Add(Vector3(q1[i], q2[j], t));
      }
      if (candidates->several()) return ClosedFormStatus::kSeveralSolutions;
    }
  }
  return candidates->count() == 0 ? ClosedFormStatus::kNoSolution : ClosedFormStatus::kSolved;
}

// ---- Thumb: joints 1 and 2 intersect, joint 4 fixed. ----

// With joint 4 fixed the fingertip is a fixed point of the frame turned by joint 3, so its distance
// from the intersection of axes 1 and 2 depends on q3 alone: K + A cos g + B sin g = |p|^2 with
// g = q3 + th3 + beta, up to two q3 (elbow up and down). Then the height of the contact along axis
// 1 fixes q2 (two solutions), and its azimuth q1.
ClosedFormStatus SolveThumb(const FingerModel& model, double ip_rad, const Vector3& p_F,
                            const FreeRanges& ranges, double near_miss_m, Candidates* candidates) {
  const DhRow& row1 = model.joint_rows[0];
  const DhRow& row2 = model.joint_rows[1];
  const DhRow& row3 = model.joint_rows[2];
  const DhRow& row4 = model.joint_rows[3];
  const double s1 = std::sin(row1.alpha_rad);
  const double c1 = std::cos(row1.alpha_rad);
  if (!IsZero(row1.a_m) || std::abs(s1) < kMinSinTwist) return ClosedFormStatus::kNotApplicable;
  const Vector3 p(p_F.x(), p_F.y(), p_F.z() - row1.d_m);
  // The fingertip in the frame turned by joint 3: t = (a3, 0, d3) + Rx(alpha3) Rz(th4 + ip)
  // (a4, 0, d4); ell and beta are the length and angle of its (x, y) part.
  const double angle4 = row4.theta_rad + ip_rad;
  const double s3 = std::sin(row3.alpha_rad);
  const double c3 = std::cos(row3.alpha_rad);
  const double tx = row3.a_m + row4.a_m * std::cos(angle4);
  const double ty_before = row4.a_m * std::sin(angle4);
  const double ty = c3 * ty_before - s3 * row4.d_m;
  const double tz = row3.d_m + s3 * ty_before + c3 * row4.d_m;
  const double ell = std::hypot(tx, ty);
  const double beta = std::atan2(ty, tx);
  // In the frame before joint 2's rotation the fingertip is Rz(th2 + q2) u(g), with
  // u = (a2 + ell cos g, c2 ell sin g - s2 tz, d2 + s2 ell sin g + c2 tz).
  const double s2 = std::sin(row2.alpha_rad);
  const double c2 = std::cos(row2.alpha_rad);
  const double a2 = row2.a_m;
  const double d2 = row2.d_m;
  if (ell < kDegenerateM || std::hypot(a2, d2 * s2) < kDegenerateM) {
    // Joint 3 does not change the fingertip's distance from axes 1 and 2.
    return ClosedFormStatus::kNotApplicable;
  }
  const double K = a2 * a2 + ell * ell + tz * tz + d2 * d2 + 2.0 * d2 * c2 * tz;
  const double A = 2.0 * a2 * ell;
  const double B = 2.0 * d2 * s2 * ell;
  const double R = std::hypot(A, B);
  const double distance2 = p.squaredNorm();
  const double C = distance2 - K;
  if (std::abs(C) > R) {
    const double distance = std::sqrt(distance2);
    const double miss =
        C > 0.0 ? distance - std::sqrt(K + R) : std::sqrt(std::max(K - R, 0.0)) - distance;
    return miss <= near_miss_m ? ClosedFormStatus::kSeveralSolutions
                               : ClosedFormStatus::kNoSolution;
  }
  const double g_centre = std::atan2(B, A);
  const double g_half = std::acos(C / R);
  const double azimuth = std::atan2(p.y(), p.x());
  for (double g : {g_centre + g_half, g_centre - g_half}) {
    std::array<double, 2> q3;
    const int n3 = Turns(g - beta - row3.theta_rad, ranges.lower[2], ranges.upper[2], &q3);
    if (n3 == 0) continue;
    const double cg = std::cos(g);
    const double sg = std::sin(g);
    const double ux = a2 + ell * cg;
    const double uy = c2 * ell * sg - s2 * tz;
    const double uz = d2 + s2 * ell * sg + c2 * tz;
    const double rho = std::hypot(ux, uy);
    if (rho < kDegenerateM) return ClosedFormStatus::kSeveralSolutions;  // q2 undetermined
    // Height along axis 1: s1 (ux sin f2 + uy cos f2) + c1 uz = p.z, f2 = th2 + q2.
    const double e = (p.z() - c1 * uz) / s1;
    if (std::abs(e) > rho) {
      if (std::abs(s1) * (std::abs(e) - rho) <= near_miss_m) {
        return ClosedFormStatus::kSeveralSolutions;
      }
      continue;
    }
    const double delta = std::atan2(uy, ux);
    const double psi = std::asin(e / rho);
    for (double f2 : {psi - delta, kPi - psi - delta}) {
      std::array<double, 2> q2;
      const int n2 = Turns(f2 - row2.theta_rad, ranges.lower[1], ranges.upper[1], &q2);
      if (n2 == 0) continue;
      const double vx = ux * std::cos(f2) - uy * std::sin(f2);
      const double wy = c1 * e - s1 * uz;
      if (std::hypot(vx, wy) < kDegenerateM) return ClosedFormStatus::kSeveralSolutions;
      std::array<double, 2> q1;
      const int n1 = Turns(azimuth - std::atan2(wy, vx) - row1.theta_rad, ranges.lower[0],
                           ranges.upper[0], &q1);
      for (int i = 0; i < n1; ++i) {
        for (int j = 0; j < n2; ++j) {
          for (int k = 0; k < n3; ++k) candidates->Add(Vector3(q1[i], q2[j], q3[k]));
        }
      }
      if (candidates->several()) return ClosedFormStatus::kSeveralSolutions;
    }
  }
  return candidates->count() == 0 ? ClosedFormStatus::kNoSolution : ClosedFormStatus::kSolved;
}

}  // namespace

ClosedFormInverseKinematicsResult SolveFingerInverseKinematicsClosedFormWithStatus(
    const HandModel& hand, Finger finger, const RigidTransform& X_OP, const Vector3& p_OC,
    double thumb_ip_rad, double tolerance_m) {
  ClosedFormInverseKinematicsResult result;
  const FingerModel& model = hand.finger(finger);
  const bool thumb = finger == Finger::kThumb;
  // The free ranges exactly as SolveFingerInverseKinematics bounds them; where it reports an error
  // (thumb IP outside its limit, empty ranges) the closed form leaves that to it.
  FreeRanges ranges;
  for (int k = 0; k < 3; ++k) {
    ranges.lower[k] = model.limits[k].lower_rad;
    ranges.upper[k] = model.limits[k].upper_rad;
  }
  const double r = hand.dip_pip_ratio;
  if (thumb) {
    if (!std::isfinite(thumb_ip_rad) || !model.limits[3].Contains(thumb_ip_rad)) return result;
  } else if (r > 0.0) {
    ranges.lower[2] = std::max(ranges.lower[2], model.limits[3].lower_rad / r);
    ranges.upper[2] = std::min(ranges.upper[2], model.limits[3].upper_rad / r);
  } else if (!model.limits[3].Contains(0.0)) {
    return result;
  }
  if (!ranges.lower.allFinite() || !ranges.upper.allFinite() || !p_OC.allFinite() ||
      !std::isfinite(r) || (ranges.lower.array() > ranges.upper.array()).any()) {
    return result;
  }
  const RigidTransform X_OF = X_OP * model.X_PB * DhTransform(model.fixed_row);
  const Vector3 p_F = X_OF.linear().transpose() * (p_OC - X_OF.translation());
  const double near_miss_m = std::max(1e-9, 1e3 * tolerance_m);
  Candidates candidates;
  result.status = thumb ? SolveThumb(model, thumb_ip_rad, p_F, ranges, near_miss_m, &candidates)
                        : SolveLongFinger(model, r, p_F, ranges, near_miss_m, &candidates);
  if (result.status != ClosedFormStatus::kSolved) return result;
  // Inside the limits exactly, as damped least squares clamps them, and checked as it checks.
  const Vector3 u = candidates.first().cwiseMax(ranges.lower).cwiseMin(ranges.upper);
  const Vector4 q(u[0], u[1], u[2], thumb ? thumb_ip_rad : r * u[2]);
  const FingerKinematics kin = ComputeFingerKinematics(model, X_OP, q);
  const double miss = (kin.X_OT.translation() - p_OC).norm();
  if (!(miss <= tolerance_m)) {
    result.status = ClosedFormStatus::kMissedTolerance;
    return result;
  }
  // Damped least squares stops anywhere within about tolerance_m / sigma_min of the posture; where
  // that could exceed kAgreementRad, leave the posture to it so that the answer stays today's.
  // sigma_min >= |det J| / (sigma_2 sigma_3) >= 2 |det J| / |J|_F^2 for the 3 x 3 Jacobian J.
  const Eigen::Matrix<double, 3, kJointsPerFinger> J4 =
      ComputeFingerJacobian(kin, kin.X_OT.translation());
  Matrix3 J = J4.leftCols<3>();
  if (!thumb) J.col(2) += r * J4.col(3);
  const double sigma_min_bound = 2.0 * std::abs(J.determinant()) / J.squaredNorm();
  if (!(tolerance_m <= kAgreementRad * sigma_min_bound)) {
    result.status = ClosedFormStatus::kIllConditioned;
    return result;
  }
  result.q = q;
  return result;
}

std::optional<Vector4> SolveFingerInverseKinematicsClosedForm(const HandModel& hand, Finger finger,
                                                              const RigidTransform& X_OP,
                                                              const Vector3& p_OC,
                                                              double thumb_ip_rad,
                                                              double tolerance_m) {
  const ClosedFormInverseKinematicsResult result = SolveFingerInverseKinematicsClosedFormWithStatus(
      hand, finger, X_OP, p_OC, thumb_ip_rad, tolerance_m);
  if (result.status != ClosedFormStatus::kSolved) return std::nullopt;
  return result.q;
}

}  // namespace grasp::core
