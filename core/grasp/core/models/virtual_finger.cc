#include "grasp/core/models/virtual_finger.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "grasp/core/analysis/contact_constraints.h"
#include "grasp/core/grasp_error.h"
#include "grasp/core/statics/contact_plane.h"

namespace grasp::core {
namespace {

constexpr double kGoldenRatio = 0.6180339887498949;

// The smallest friction angle margin of the total forces with the focus at s, and the forces.
struct Candidate {
  double margin{-std::numeric_limits<double>::infinity()};
  ContactForces internal{ContactForces::Zero()};
};

}  // namespace

ContactForces InternalForcesWithFocus(const TripodContacts& contacts, const Vector3& p_OF,
                                      double grip_force_n) {
  const ContactPlane plane = ComputeContactPlane(contacts);
  const Vector3 F = p_OF - plane.normal.dot(p_OF - plane.origin) * plane.normal;  // onto the plane
  std::array<Vector2, kNumFingers> u;
  std::array<Vector3, kNumFingers> u3;
  for (int i = 0; i < kNumFingers; ++i) {
    u3[i] = F - contacts[i].p_OC;
    u[i] = plane.InPlane(F) - plane.InPlane(contacts[i].p_OC);
    if (u[i].norm() < 1e-12) return ContactForces::Zero();
  }
  // sum_i lambda_i u_i = 0: lambda = (u1 x u2, u2 x u0, u0 x u1) up to scale (2D cross products).
  const auto cross = [](const Vector2& a, const Vector2& b) {
    return a.x() * b.y() - a.y() * b.x();
  };
  Vector3 lambda(cross(u[1], u[2]), cross(u[2], u[0]), cross(u[0], u[1]));
  if (std::abs(lambda[0]) < 1e-15) return ContactForces::Zero();  // the thumb's force would vanish
  lambda /= lambda[0];  // the thumb's force along +u0: from the thumb towards F
  double total = 0.0;
  for (int i = 0; i < kNumFingers; ++i) total += std::abs(lambda[i]) * u3[i].norm();
  ContactForces h;
  for (int i = 0; i < kNumFingers; ++i)
    h.segment<3>(3 * i) = (grip_force_n / total) * lambda[i] * u3[i];
  return h;
}

ContactForces InternalForcesOnThumbLine(const TripodContacts& contacts, double u_rad,
                                        double grip_force_n) {
  const ContactPlane plane = ComputeContactPlane(contacts);
  const Vector3 p_T = contacts[0].p_OC;
  const Vector3 V = 0.5 * (contacts[1].p_OC + contacts[2].p_OC);
  const Vector3 D = plane.Project(V - p_T);
  const Vector3 d = D.normalized();  // the thumb's force direction
  // cos(u) (F - p_i) with F = p_T + tan(u) D: finite at infinity (all equal to D there).
  const double c = std::cos(u_rad), sn = std::sin(u_rad);
  std::array<Vector3, kNumFingers> w;
  for (int i = 1; i < kNumFingers; ++i) w[i] = plane.Project(c * (p_T - contacts[i].p_OC) + sn * D);
  // The index and middle forces b_i w_i balance the thumb's d: along d, and in moment about V (the
  // thumb's line passes through V). These two equations imply full equilibrium wherever F != V,
  // at F = p_T and at infinity included.
  const auto moment = [&](int i) { return plane.normal.dot((contacts[i].p_OC - V).cross(w[i])); };
  Eigen::Matrix2d A;
  A << w[1].dot(d), w[2].dot(d), moment(1), moment(2);
  const double scale = w[1].norm() * w[2].norm() * (contacts[1].p_OC - V).norm();
  if (!(std::abs(A.determinant()) > 1e-12 * scale)) return ContactForces::Zero();  // F = V
  const Vector2 b = A.partialPivLu().solve(Vector2(-1.0, 0.0));
  ContactForces h;
  h.segment<3>(0) = d;
  h.segment<3>(3) = b[0] * w[1];
  h.segment<3>(6) = b[1] * w[2];
  const double total = 1.0 + h.segment<3>(3).norm() + h.segment<3>(6).norm();
  return (grip_force_n / total) * h;
}

VirtualFingerSolution SolveVirtualFinger(const TripodContacts& contacts,
                                         const MinTorqueProblem& problem, double grip_force_n,
                                         const VirtualFingerOptions& options) {
  if (!std::isfinite(grip_force_n) || grip_force_n <= 0.0) {
    throw GraspError("grip_force",
                     Describe("the virtual-finger model needs a grip force, finite and > 0 N, got ",
                              grip_force_n));
  }
  if (options.samples < 10 || options.samples > 1000000) {
    throw GraspError("virtual_finger_options",
                     Describe("samples must be in 10..1e6, got ", options.samples));
  }
  constexpr double kHalfPi = std::numbers::pi / 2;
  VirtualFingerSolution best;
  auto evaluate = [&](double u) {
    ++best.report.evaluations;
    Candidate c;
    const ContactForces h = InternalForcesOnThumbLine(contacts, u, grip_force_n);
    if (h.isZero(0.0)) return c;
    c.internal = problem.E * (problem.E.transpose() * h);  // exactly the forces E y returned

    const ContactForces t = problem.t_v + c.internal;
    double margin = std::numeric_limits<double>::infinity();
    for (int i = 0; i < kNumFingers; ++i) {
      const std::optional<double> m =
          EvaluateContactConstraints(contacts[i], t.segment<3>(3 * i)).friction_angle_margin_rad;
      if (!m) return Candidate{};  // a finger without force has no margin: not a candidate
      margin = std::min(margin, *m);
    }
    c.margin = margin;
    return c;
  };
  // Global: even samples of u over (-pi/2, pi/2], the last one the point at infinity.
  const double step = std::numbers::pi / options.samples;
  double best_u = kHalfPi, best_margin = -std::numeric_limits<double>::infinity();
  for (int k = 1; k <= options.samples; ++k) {
    const double u = k == options.samples ? kHalfPi : -kHalfPi + k * step;
    const double m = evaluate(u).margin;
    if (m > best_margin) {
      best_margin = m;
      best_u = u;
    }
  }
  // Local: golden section on [best - step, best + step] (across u = pi/2 too: the forces are
  // pi-periodic in u). The margin is unimodal there for any sampling fine enough to separate its
  // maxima.
  double a = best_u - step, b = best_u + step;
  double x1 = b - kGoldenRatio * (b - a), x2 = a + kGoldenRatio * (b - a);
  double f1 = evaluate(x1).margin, f2 = evaluate(x2).margin;
  for (int iteration = 0; iteration < 80 && b - a > 1e-12; ++iteration) {
    if (f1 < f2) {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + kGoldenRatio * (b - a);
      f2 = evaluate(x2).margin;
    } else {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - kGoldenRatio * (b - a);
      f1 = evaluate(x1).margin;
    }
  }
  double refined = 0.5 * (a + b);
  if (refined > kHalfPi) refined -= std::numbers::pi;  // back into (-pi/2, pi/2]
  if (refined <= -kHalfPi) refined += std::numbers::pi;
  // Within 1e-9 rad of infinity (|s| > 1e9) the focus is at infinity if that is no worse.
  if (std::abs(std::abs(refined) - kHalfPi) < 1e-9 &&
      evaluate(kHalfPi).margin >= evaluate(refined).margin) {
    refined = kHalfPi;
  }
  const Candidate at_refined = evaluate(refined);
  if (at_refined.margin >= best_margin) best_u = refined;
  const Candidate chosen = at_refined.margin >= best_margin ? at_refined : evaluate(best_u);
  best.u_rad = best_u;
  if (best_u != kHalfPi) {
    const Vector3 p_T = contacts[0].p_OC;
    const Vector3 V = 0.5 * (contacts[1].p_OC + contacts[2].p_OC);
    best.s = std::tan(best_u);
    best.p_OF = p_T + *best.s * (V - p_T);
  }
  best.min_margin_rad = chosen.margin;
  best.y = problem.E.transpose() * chosen.internal;
  best.report.status = SolverStatus::kConverged;
  best.report.message =
      best.s ? Describe("virtual finger: focus at s = ", *best.s,
                        " of the way from the thumb to the virtual finger (< 0: behind the thumb), "
                        "smallest friction angle margin ",
                        best.min_margin_rad, " rad")
             : Describe(
                   "virtual finger: the internal forces are parallel to the line from the thumb to "
                   "the "
                   "virtual finger (focus at infinity), smallest friction angle margin ",
                   best.min_margin_rad, " rad");
  return best;
}

}  // namespace grasp::core
