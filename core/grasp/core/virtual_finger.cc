#include "grasp/core/virtual_finger.h"

#include <cmath>
#include <limits>

#include "grasp/core/contact_constraints.h"
#include "grasp/core/contact_plane.h"
#include "grasp/core/grasp_error.h"

namespace grasp {
namespace {

constexpr double kGoldenRatio = 0.6180339887498949;

// The smallest friction angle margin of the total forces with the focus at s, and the forces.
struct Candidate {
  double margin{-std::numeric_limits<double>::infinity()};
  ContactForces internal{ContactForces::Zero()};
};

}  // namespace

ContactForces InternalForcesWithFocus(const TripodContacts& contacts, const Vector3& p_OF, double grip_force_n) {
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
  const auto cross = [](const Vector2& a, const Vector2& b) { return a.x() * b.y() - a.y() * b.x(); };
  Vector3 lambda(cross(u[1], u[2]), cross(u[2], u[0]), cross(u[0], u[1]));
  if (std::abs(lambda[0]) < 1e-15) return ContactForces::Zero();  // the thumb's force would vanish
  lambda /= lambda[0];  // the thumb's force along +u0: from the thumb towards F
  double total = 0.0;
  for (int i = 0; i < kNumFingers; ++i) total += std::abs(lambda[i]) * u3[i].norm();
  ContactForces h;
  for (int i = 0; i < kNumFingers; ++i) h.segment<3>(3 * i) = (grip_force_n / total) * lambda[i] * u3[i];
  return h;
}

VirtualFingerSolution SolveVirtualFinger(const TripodContacts& contacts, const MinTorqueProblem& problem,
                                         double grip_force_n, const VirtualFingerOptions& options) {
  if (!std::isfinite(grip_force_n) || grip_force_n <= 0.0) {
    throw GraspError("grip_force", Describe("the virtual-finger model needs a grip force, finite and > 0 N, got ",
                                            grip_force_n));
  }
  if (options.samples < 10 || options.samples > 1000000 || !std::isfinite(options.s_max) || options.s_max <= 1.0) {
    throw GraspError("virtual_finger_options",
                     Describe("samples must be in 10..1e6 and s_max > 1, got ", options.samples, " and ", options.s_max));
  }
  const Vector3 p_T = contacts[0].p_OC;
  const Vector3 V = 0.5 * (contacts[1].p_OC + contacts[2].p_OC);
  VirtualFingerSolution best;
  auto evaluate = [&](double s) {
    ++best.report.evaluations;
    Candidate c;
    if (std::abs(s - 1.0) < 1e-6) return c;
    c.internal = InternalForcesWithFocus(contacts, p_T + s * (V - p_T), grip_force_n);
    if (c.internal.isZero(0.0)) return c;
    const ContactForces t = problem.t_v + c.internal;
    double margin = std::numeric_limits<double>::infinity();
    for (int i = 0; i < kNumFingers; ++i) {
      margin = std::min(margin, EvaluateContactConstraints(contacts[i], t.segment<3>(3 * i)).friction_angle_margin_rad);
    }
    c.margin = margin;
    return c;
  };
  // Global: even samples of s over (0, s_max].
  const double step = options.s_max / options.samples;
  double best_s = step, best_margin = -std::numeric_limits<double>::infinity();
  for (int k = 1; k <= options.samples; ++k) {
    const double s = k * step;
    const double m = evaluate(s).margin;
    if (m > best_margin) {
      best_margin = m;
      best_s = s;
    }
  }
  // Local: golden section on [best - step, best + step] (the margin is unimodal there for any
  // sampling fine enough to separate its maxima).
  double a = std::max(best_s - step, 1e-9), b = best_s + step;
  double x1 = b - kGoldenRatio * (b - a), x2 = a + kGoldenRatio * (b - a);
  double f1 = evaluate(x1).margin, f2 = evaluate(x2).margin;
  for (int iteration = 0; iteration < 60 && b - a > 1e-12; ++iteration) {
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
  const double refined = 0.5 * (a + b);
  const Candidate at_refined = evaluate(refined);
  if (at_refined.margin >= best_margin) best_s = refined;
  const Candidate chosen = at_refined.margin >= best_margin ? at_refined : evaluate(best_s);
  best.s = best_s;
  best.p_OF = p_T + best_s * (V - p_T);
  best.min_margin_rad = chosen.margin;
  best.y = problem.E.transpose() * chosen.internal;
  best.report.status = SolverStatus::kConverged;
  best.report.message = Describe("virtual finger: focus at s = ", best.s, " of the way from the thumb to the virtual "
                                 "finger, smallest friction angle margin ", best.min_margin_rad, " rad");
  return best;
}

}  // namespace grasp
