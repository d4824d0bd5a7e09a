#pragma once
/// @file
/// The one search on the grip-force surface, shared by every model that solves at a grip force c
/// (min_torque.h with hard fingers, n = 3 unknowns; soft_finger.h, n = 3 + s with s soft fingers):
/// minimise C(z) = ||K(tau) tau||, tau = a + B z, over {z : grip(z) = c}, grip(z) = sum_i
/// |Phi_i z| the sum of the three fingers' internal-force magnitudes (a norm of z when Phi has full
/// column rank, so the surface is a closed star-shaped surface around the origin and every
/// z = c d / grip(d), d a direction, lies on it exactly).
///
/// The search, in order:
/// 1. Normalises: K by its largest entry (the overall scale of K does not change the answer), z
///    into coordinates w = R z with Phi = Q R (thin QR), in which the internal-force map Q has
///    orthonormal columns and every unknown (a force in N or a normal torque in N m) moves the
///    internal forces by the same amount, and c to 1.
/// 2. Samples directions of w: a Fibonacci lattice (n = 3), a seeded Gaussian sample of the sphere
///    (n > 3, 2^(n - 3) times as many; twice as many again with sign-dependent weights), the
///    unconstrained optimum's direction and the caller's hints. With no load and symmetric weights
///    (C(-w) = C(w)) the lattice is antipodal: the cost is evaluated on half of it, so the same
///    work samples twice as densely. C is computed from the weighted torques' residual itself,
///    never from its expanded normal form (whose terms can cancel by orders of magnitude under a
///    load).
/// 3. Tries the kink points explicitly: directions where one finger's internal force vanishes
///    (Q_i w = 0), where grip(w) is not differentiable and a local search can stall short of
///    them: the two directions of a one-dimensional null space of Q_i, or
///    the same search restricted to a larger one (soft fingers). Around the two cheapest kink
///    points, where several basins can meet within one spacing of the sample, rings of directions
///    (0.01 - 0.35 rad away) are sampled and their local minima within 5% of the best are refined.
/// 4. Refines the sample's discrete local minima, the hints and the best mutually separated samples
///    (SeparatedBest) by Newton's method on charts of the sphere, with the exact Hessian of C^2
///    through w = d / grip(d) (saddle-free steps, capped and halved until the cost falls), each
///    finger's internal-force magnitude computed directly as |Q_i w|. A smooth minimum is located
///    to near round-off, so that answers agree however K is scaled. A refinement that comes
///    within 0.01 rad of a minimum an earlier one ended in, at no lower cost, stops there.
/// 5. With a = 0 and symmetric weights C(z) = C(-z): returns the squeezing one of z and -z, the one
///    with sum_i F_i . (centroid - p_OC_i) > 0 (fingers pushing towards the contacts' centroid).
/// 6. Reports kConverged when the returned z meets the constraint to 1e-9 c and no sampled or kink
///    direction beats it; kIterationLimit when the refinement that found it ran out of evaluations.

#include <Eigen/Core>
#include <array>
#include <vector>

#include "grasp/core/solvers/solver_report.h"
#include "grasp/core/types.h"

namespace grasp::core {

/// The largest number of unknowns on the surface: 3 internal-force coordinates and 3 normal
/// torques.
inline constexpr int kMaxSurfaceDimension = 6;

/// A vector of the surface's unknowns z (n entries, 2 <= n <= 6): internal-force coordinates in N
/// first, then normal torques in N m.
using SurfaceVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxSurfaceDimension, 1>;

/// Settings of the deterministic global search for the grip-force-constrained minimum.
struct GripForceSearchOptions {
  /// Directions sampled before refining for n = 3 (Fibonacci lattice); 2^(n - 3) times as many
  /// for n > 3.
  int coarse_directions{256};
  /// How many of the best, mutually separated samples are refined (one more per soft finger).
  int refine_starts{5};
  /// Minimum angle between two refined starts, rad.
  double start_separation_rad{0.5};
  /// Evaluations (value, gradient and Hessian) allowed per refinement.
  int max_evaluations_per_start{400};
};

/// The problem on the surface.
struct GripForceSurface {
  /// Joint torques per unit z, 12 x n (N m per N, or per N m for normal torques).
  Eigen::Matrix<double, kNumJoints, Eigen::Dynamic, 0, kNumJoints, kMaxSurfaceDimension> B;
  /// Joint torques at z = 0 (12), N m: those of the manipulating forces.
  JointTorques a{JointTorques::Zero()};
  /// Internal forces per unit z, 9 x n (N per N, or per N m); full column rank.
  Eigen::Matrix<double, kNumForceComponents, Eigen::Dynamic, 0, kNumForceComponents,
                kMaxSurfaceDimension>
      Phi;
  /// Diagonal of K for tau_j >= 0 (12), and for tau_j < 0 when `sign_dependent`.
  JointWeights k_positive{JointWeights::Ones()};
  JointWeights k_negative{JointWeights::Ones()};
  bool sign_dependent{false};
  /// Contact points (m, in O), for the squeezing convention.
  std::array<Vector3, kNumFingers> p_OC{};
};

struct GripForceSearchResult {
  /// The minimiser on the surface (n), grip(z) = c.
  SurfaceVector z;
  SolverReport report;
  /// |grip(z) - c|, N, as checked on the returned z.
  double grip_force_error_n{0.0};
};

/// Minimises C(z) over grip(z) = c as described in the file comment. `hints` are extra directions
/// of z (n entries each, any length but 0) to sample, for example a related problem's solution.
/// @throws GraspError naming "grip_force" unless c is finite and > 0, or naming the surface when
/// its sizes disagree, n is outside [2, 6] or a hint has the wrong size.
GripForceSearchResult SearchGripForceSurface(const GripForceSurface& surface, double grip_force_n,
                                             const GripForceSearchOptions& options = {},
                                             const std::vector<SurfaceVector>& hints = {});

/// The pieces the stability models (stable_grasp.cc) search with.
namespace surface_search {

/// `count` deterministic directions on the unit sphere of R^n: uniform angles (n = 2), a Fibonacci
/// lattice (n = 3), a seeded Gaussian sample (n > 3).
std::vector<SurfaceVector> SampleSphere(int n, int count);

/// The `count` best directions by `value` (ascending; non-finite values never chosen) that are
/// pairwise at least `min_angle_rad` apart.
std::vector<SurfaceVector> SeparatedBest(const std::vector<SurfaceVector>& directions,
                                         const std::vector<double>& value, int count,
                                         double min_angle_rad);

/// n - 1 orthonormal columns orthogonal to the unit vector d (n): a chart d + U u of the sphere at
/// d.
Eigen::MatrixXd ChartBasis(const SurfaceVector& d);

}  // namespace surface_search
}  // namespace grasp::core
