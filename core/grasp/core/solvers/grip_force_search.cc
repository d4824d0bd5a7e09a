#include "grasp/core/solvers/grip_force_search.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <numeric>
#include <random>
#include <string>
#include <tuple>
#include <utility>

#include "grasp/core/grasp_error.h"
#include "grasp/core/input_rules.h"
#include "grasp/core/solvers/piecewise_quadratic.h"
#include "grasp/core/solvers/sphere_sampling.h"

namespace grasp::core {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// A finger whose internal-force map has a singular value below this (Q has orthonormal columns,
// so its singular values lie in [0, 1]) has a kink direction.
constexpr double kKinkSingularValue = 1e-9;
// Seed of the Gaussian sample of the sphere for n > 3 (deterministic answers).
constexpr unsigned kSphereSeed = 20261214;
// The neighbourhood search of the kink points (SearchAroundKink): how many of the best are
// searched, the angles of the rings from the kink point (rad), the directions per ring for a hard
// finger (twice as many on a 2-sphere of exits), and how much above the best so far (relative, on
// C^2) a ring's local minimum may lie and still be refined.
constexpr int kRingKinks = 2;
constexpr std::array<double, 5> kKinkRingRadii{0.01, 0.03, 0.08, 0.18, 0.35};
// {cos, sin} of each ring's radius, computed once.
const std::array<std::pair<double, double>, kKinkRingRadii.size()> kKinkRingCosSin = [] {
  std::array<std::pair<double, double>, kKinkRingRadii.size()> cos_sin{};
  for (size_t k = 0; k < cos_sin.size(); ++k)
    cos_sin[k] = {std::cos(kKinkRingRadii[k]), std::sin(kKinkRingRadii[k])};
  return cos_sin;
}();
constexpr int kKinkRingDirections = 12;
constexpr double kKinkRingMargin = 0.05;

// Eigen types for n unknowns: fixed-size for the hard-finger case n = 3 (the hot path), else
// dynamic with at most kMaxSurfaceDimension entries (no heap allocation either way).
template <int N>
struct Sizes {
  static constexpr int kMax = N == Eigen::Dynamic ? kMaxSurfaceDimension : N;
  static constexpr int kChart = N == Eigen::Dynamic ? Eigen::Dynamic : N - 1;
  using Vector = Eigen::Matrix<double, N, 1, 0, kMax, 1>;
  using ChartVector = Eigen::Matrix<double, kChart, 1, 0, kMax - 1, 1>;
  using Square = Eigen::Matrix<double, N, N, 0, kMax, kMax>;
  using Torques = Eigen::Matrix<double, kNumJoints, N, 0, kNumJoints, kMax>;
  using Forces = Eigen::Matrix<double, kNumForceComponents, N, 0, kNumForceComponents, kMax>;
  using Chart = Eigen::Matrix<double, N, kChart, 0, kMax, kMax - 1>;
  static constexpr int kAugmented = N == Eigen::Dynamic ? Eigen::Dynamic : N + 1;
  using Augmented = Eigen::Matrix<double, kAugmented, kAugmented, 0, kMax + 1, kMax + 1>;
  using Residual = Eigen::Matrix<double, kAugmented, N, 0, kMax + 1, kMax>;
  using ResidualVector = Eigen::Matrix<double, kAugmented, 1, 0, kMax + 1, 1>;
};

// Unknowns that move no internal force (Phi v = 0: with three soft fingers, normal torques that
// cancel each other when the normals are coplanar): free on the surface, each solved for at every
// point (in closed form for symmetric weights), so that the search runs over the rest.
using NullMap =
    Eigen::Matrix<double, kNumJoints, Eigen::Dynamic, 0, kNumJoints, kMaxSurfaceDimension>;
using NullVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxSurfaceDimension, 1>;
using NullSolve =
    Eigen::Matrix<double, Eigen::Dynamic, kNumJoints, 0, kMaxSurfaceDimension, kNumJoints>;

// The problem after normalisation (grip_force_search.h, step 1): unknowns w = Sigma V_r' z and
// t = V_0' z (Phi = U Sigma V'), internal forces Q w with orthonormal columns, weights divided by
// the largest one, grip force 1.
template <int N>
struct Normalised {
  using S = Sizes<N>;
  using Vector = typename S::Vector;
  using Square = typename S::Square;
  int n{0};
  typename S::Torques B;  // joint torques per unit w
  JointTorques a;         // joint torques at w = 0, divided by c
  typename S::Forces Q;   // internal forces per unit w, orthonormal columns
  NullMap B0;             // joint torques per unit t (12 x n0), n0 >= 0
  JointWeights kp, kn;
  bool piecewise{false};
  // t*(w) = -L kp (a + B w) for symmetric weights (L = (kp B0)^+), the start of Newton otherwise.
  NullSolve L;
  // C^2 = |A w + b|^2 for symmetric weights, t eliminated, computed as |R_w w + r|^2 with
  // [R_w r] the (n + 1) x (n + 1) triangle of the QR factorisation of the 12 x (n + 1) [A b]: a
  // residual of its own, equal in norm (Q has orthonormal columns) and a third of the work for
  // n = 3, not the expansion w' A'A w + 2 b'A w + b'b, whose terms can exceed C^2 by orders of
  // magnitude under a load (their cancellation would leave the minimiser uncertain to about
  // sqrt(1e-16)).
  typename S::Residual R_w;
  typename S::ResidualVector r;
  typename S::Square RtR;  // R_w'R_w = A'A: half the Hessian of C^2 in w for symmetric weights
  std::array<typename S::Square, kNumFingers> QtQ;  // Q_i'Q_i, for grip's Hessian
  mutable long evaluations{0};

  int NullDimension() const { return static_cast<int>(B0.cols()); }

  void Precompute() {
    for (int i = 0; i < kNumFingers; ++i) {
      QtQ[i] = Q.template middleRows<3>(3 * i).transpose() * Q.template middleRows<3>(3 * i);
    }
    if (NullDimension() > 0) {
      const NullMap A0 = kp.asDiagonal() * B0;
      L = A0.completeOrthogonalDecomposition().pseudoInverse();
    } else {
      L.resize(0, kNumJoints);
    }
    if (piecewise) return;
    Eigen::Matrix<double, kNumJoints, kNumJoints> project =
        Eigen::Matrix<double, kNumJoints, kNumJoints>::Identity();
    if (NullDimension() > 0) project -= (kp.asDiagonal() * B0) * L;
    Eigen::Matrix<double, kNumJoints, S::kAugmented, 0, kNumJoints, S::kMax + 1> Ab(kNumJoints,
                                                                                    n + 1);
    Ab.leftCols(n) = project * (kp.asDiagonal() * B);
    Ab.col(n) = project * kp.cwiseProduct(a);
    const Eigen::HouseholderQR<decltype(Ab)> qr(Ab);
    const typename S::Augmented triangle =
        qr.matrixQR().topRows(n + 1).template triangularView<Eigen::Upper>();
    R_w = triangle.leftCols(n);
    r = triangle.col(n);
    RtR = R_w.transpose() * R_w;
  }

  // The best t at w (n0 entries): closed form, or Newton on the pieces.
  NullVector NullPart(const Vector& w) const {
    const JointTorques tau0 = a + B * w;
    NullVector t = -L * kp.cwiseProduct(tau0);
    if (piecewise && NullDimension() > 0) t = MinimizePiecewiseQuadratic(B0, tau0, kp, kn, t);
    return t;
  }

  // sum_i |Q_i d|, each finger's magnitude computed directly.
  double Grip(const Vector& d) const {
    double g = 0.0;
    for (int i = 0; i < kNumFingers; ++i) g += (Q.template middleRows<3>(3 * i) * d).norm();
    return g;
  }

  double CostSquared(const Vector& w, Vector* grad_w) const {
    if (!piecewise) {
      const typename S::ResidualVector residual = R_w * w + r;
      if (grad_w != nullptr) *grad_w = 2.0 * (R_w.transpose() * residual);
      return residual.squaredNorm();
    }
    JointTorques tau = a + B * w;
    if (NullDimension() > 0)
      tau += B0 * NullPart(w);  // the gradient in w then ignores t (envelope)
    JointTorques w2tau;
    for (int j = 0; j < kNumJoints; ++j) {
      const double k = tau[j] >= 0.0 ? kp[j] : kn[j];
      w2tau[j] = k * k * tau[j];
    }
    if (grad_w != nullptr) *grad_w = 2.0 * (B.transpose() * w2tau);
    return tau.dot(w2tau);
  }

  // grip(d) and its gradient, the magnitude of finger `left_out` (-1: none) left out of the
  // gradient (at a kink it has none).
  double GripWithGradient(const Vector& d, int left_out, Vector* grad_g) const {
    double g = 0.0;
    *grad_g = Vector::Zero(n);
    for (int i = 0; i < kNumFingers; ++i) {
      const Vector3 f = Q.template middleRows<3>(3 * i) * d;
      const double ni = f.norm();
      g += ni;
      if (i != left_out && ni > 0.0)
        *grad_g += Q.template middleRows<3>(3 * i).transpose() * (f / ni);
    }
    return g;
  }

  // C^2 at the surface points d_k / grip(d_k) of the rows d_k' of D (m x n), into values (m): the
  // arithmetic of Evaluate, done for a block of rows at a time as array operations over the block
  // (vectorised, no heap allocation), so that the coarse sample costs a few flops per direction.
  template <typename Rows>
  void EvaluateRows(const Rows& D, double* values) const {
    const int m = static_cast<int>(D.rows());
    if (piecewise && NullDimension() > 0) {  // t is solved for at each point: one at a time
      for (int k = 0; k < m; ++k) values[k] = Evaluate(Vector(D.row(k).transpose()), nullptr);
      return;
    }
    evaluations += m;
    constexpr int kBlock = 64;
    using Block = Eigen::Array<double, Eigen::Dynamic, 1, 0, kBlock, 1>;
    Block grip, norm2, f, cost;
    if constexpr (N == 3) {  // the hot path, each block in two fused loops
      if (!piecewise) {
        for (int start = 0; start < m; start += kBlock) {
          const int rows = std::min(kBlock, m - start);
          const auto x = D.col(0).segment(start, rows).array();
          const auto y = D.col(1).segment(start, rows).array();
          const auto z = D.col(2).segment(start, rows).array();
          const auto force = [&](int row) { return x * Q(row, 0) + y * Q(row, 1) + z * Q(row, 2); };
          const auto magnitude = [&](int i) {
            return (force(3 * i).square() + force(3 * i + 1).square() + force(3 * i + 2).square())
                .sqrt();
          };
          grip = (magnitude(0) + magnitude(1) + magnitude(2)).inverse();  // 1 / grip
          // R_w is upper triangular (its last row zero).
          cost = ((x * R_w(0, 0) + y * R_w(0, 1) + z * R_w(0, 2)) * grip + r[0]).square() +
                 ((y * R_w(1, 1) + z * R_w(1, 2)) * grip + r[1]).square() +
                 (z * R_w(2, 2) * grip + r[2]).square() + r[3] * r[3];
          Eigen::Map<Eigen::ArrayXd>(values + start, rows) = cost;
        }
        return;
      }
    }
    const auto combination = [&](int start, int rows, const auto& coefficients, Block* out) {
      *out = D.col(0).segment(start, rows).array() * coefficients[0];
      for (int c = 1; c < n; ++c) *out += D.col(c).segment(start, rows).array() * coefficients[c];
    };
    for (int start = 0; start < m; start += kBlock) {
      const int rows = std::min(kBlock, m - start);
      grip.setZero(rows);
      for (int i = 0; i < kNumFingers; ++i) {
        norm2.setZero(rows);
        for (int component = 0; component < 3; ++component) {
          combination(start, rows, Q.row(3 * i + component), &f);
          norm2 += f.square();
        }
        grip += norm2.sqrt();
      }
      cost.setZero(rows);
      if (!piecewise) {
        for (int j = 0; j <= n; ++j) {
          combination(start, rows, R_w.row(j), &f);
          cost += (f / grip + r[j]).square();
        }
      } else {
        for (int j = 0; j < kNumJoints; ++j) {
          combination(start, rows, B.row(j), &f);
          f = f / grip + a[j];
          cost += ((f >= 0.0).select(Block::Constant(rows, kp[j]), kn[j]) * f).square();
        }
      }
      Eigen::Map<Eigen::ArrayXd>(values + start, rows) = cost;
    }
  }

  // C^2 at the surface point d / grip(d) and, when asked, its gradient with respect to d.
  double Evaluate(const Vector& d, Vector* gradient) const {
    ++evaluations;
    if (gradient == nullptr) return CostSquared(d / Grip(d), nullptr);
    Vector grad_g;
    const double g = GripWithGradient(d, -1, &grad_g);
    const Vector w = d / g;
    Vector grad_w;
    const double value = CostSquared(w, &grad_w);
    *gradient = (grad_w - grad_g * (d.dot(grad_w) / g)) / g;
    return value;
  }

  // At a kink point d (unit, Q_i d = 0 for finger i): the one-sided slopes of C^2 out of it. Along
  // a unit tangent v, C^2 changes at the rate c . v + beta |Q_i v|, with c the gradient of the
  // smooth part (finger i's magnitude left out of grip's gradient), beta = -s / g, s = w . grad_h.
  void KinkSlopes(const Vector& d, int finger, Vector* c, double* beta) const {
    Vector grad_g;
    const double g = GripWithGradient(d, finger, &grad_g);
    ++evaluations;
    const Vector w = d / g;
    Vector grad_h;
    CostSquared(w, &grad_h);
    const double s = w.dot(grad_h);
    *c = (grad_h - grad_g * s) / g;
    *beta = -s / g;
  }

  // C^2 at w, its gradient and its Hessian in w. With sign-dependent weights the Hessian is that of
  // the quadratic piece at w (the weights of the torques' signs there), t eliminated by its Schur
  // complement (the envelope of the minimum over t).
  double CostSecondOrder(const Vector& w, Vector* grad_w, Square* hessian_w) const {
    if (!piecewise) {
      const typename S::ResidualVector residual = R_w * w + r;
      *grad_w = 2.0 * (R_w.transpose() * residual);
      *hessian_w = 2.0 * RtR;
      return residual.squaredNorm();
    }
    JointTorques tau = a + B * w;
    if (NullDimension() > 0) tau += B0 * NullPart(w);
    JointWeights k2;
    for (int j = 0; j < kNumJoints; ++j) {
      const double k = tau[j] >= 0.0 ? kp[j] : kn[j];
      k2[j] = k * k;
    }
    const JointTorques w2tau = k2.cwiseProduct(tau);
    *grad_w = 2.0 * (B.transpose() * w2tau);
    const typename S::Torques WB = k2.asDiagonal() * B;
    Square H = B.transpose() * WB;
    if (NullDimension() > 0) {
      const NullMap WB0 = k2.asDiagonal() * B0;
      const Eigen::MatrixXd cross = B0.transpose() * WB;  // n0 x n
      const Eigen::MatrixXd null_block = B0.transpose() * WB0;
      H -= cross.transpose() * null_block.ldlt().solve(cross);
    }
    *hessian_w = 2.0 * H;
    return tau.dot(w2tau);
  }

  // C^2 at the surface point d / grip(d), its gradient and its Hessian with respect to d: with
  // f(d) = h(w(d)), w = d / g, g = grip(d), J = dw/dd = (I - w grad_g') / g and s = w . grad_h,
  //   grad f = J' grad_h,
  //   hess f = J' hess_h J - (grad_h grad_g' + grad_g grad_h') / g^2 + 2 s grad_g grad_g' / g^2
  //            - s hess_g / g,
  // hess_g = sum_i (Q_i'Q_i - Q_i'u_i u_i'Q_i) / |Q_i d|, u_i = Q_i d / |Q_i d|.
  double EvaluateSecondOrder(const Vector& d, Vector* gradient, Square* hessian) const {
    ++evaluations;
    double g = 0.0;
    Vector grad_g = Vector::Zero(n);
    Square hess_g = Square::Zero(n, n);
    for (int i = 0; i < kNumFingers; ++i) {
      const auto Qi = Q.template middleRows<3>(3 * i);
      const Vector3 f = Qi * d;
      const double ni = f.norm();
      g += ni;
      if (!(ni > 0.0)) continue;
      const double inverse = 1.0 / ni;  // (one division, not twelve)
      const Vector qu = Qi.transpose() * (f * inverse);
      grad_g += qu;
      hess_g.noalias() += (QtQ[i] - qu * qu.transpose()) * inverse;
    }
    const double inverse_g = 1.0 / g;
    const Vector w = d * inverse_g;
    Vector grad_h;
    Square hess_h;
    const double value = CostSecondOrder(w, &grad_h, &hess_h);
    const double s = w.dot(grad_h);
    *gradient = (grad_h - s * grad_g) * inverse_g;
    // J' hess_h J with J = (I - w grad_g') / g, expanded, and the other terms gathered: with
    // u = hess_h w + grad_h,
    //   hess f = (hess_h - grad_g u' - u grad_g' + (w' hess_h w + 2 s) grad_g grad_g') / g^2
    //            - s hess_g / g.
    const Vector hw = hess_h * w;
    const Vector u = hw + grad_h;
    const Square outer = grad_g * u.transpose();
    *hessian = (hess_h - outer - outer.transpose() +
                (w.dot(hw) + 2.0 * s) * (grad_g * grad_g.transpose())) *
                   (inverse_g * inverse_g) -
               (s * inverse_g) * hess_g;
    return value;
  }
};

// The `count` best directions by value (ascending, ties by index; non-finite values never chosen)
// that are pairwise at least min_angle_rad apart: a walk through the values in ascending order,
// of which only the lowest few are sorted (the walk rarely goes deeper than a few times `count`):
// those at or below the pool-th lowest value (nth_element on the values alone), then, if the walk
// needs them, the rest. `direction(i)` is the i-th of `size` directions.
template <typename Vector, typename DirectionOf>
std::vector<Vector> SeparatedBestOf(size_t size, const DirectionOf& direction,
                                    const std::vector<double>& value, int count,
                                    double min_angle_rad) {
  std::vector<Vector> starts;
  if (count <= 0) return starts;
  std::vector<double> finite;
  finite.reserve(size);
  for (size_t i = 0; i < size; ++i) {
    if (std::isfinite(value[i])) finite.push_back(value[i]);
  }
  if (finite.empty()) return starts;
  const size_t pool = std::min(finite.size(), static_cast<size_t>(16 * count));
  std::nth_element(finite.begin(), finite.begin() + (pool - 1), finite.end());
  const double threshold = finite[pool - 1];
  const double min_cos = std::cos(min_angle_rad);
  // Walks the directions whose values `in_part` selects, in ascending order; false once enough.
  std::vector<std::pair<double, size_t>> order;
  const auto walk = [&](const auto& in_part) {
    order.clear();
    for (size_t i = 0; i < size; ++i) {
      if (std::isfinite(value[i]) && in_part(value[i])) order.emplace_back(value[i], i);
    }
    std::sort(order.begin(), order.end());
    for (const auto& [v, i] : order) {
      const Vector d = direction(i).normalized();
      if (std::all_of(starts.begin(), starts.end(),
                      [&](const Vector& s) { return s.dot(d) < min_cos; })) {
        starts.push_back(d);
        if (static_cast<int>(starts.size()) >= count) return false;
      }
    }
    return true;
  };
  if (walk([&](double v) { return v <= threshold; })) walk([&](double v) { return v > threshold; });
  return starts;
}

// A sample of the sphere and, for each of its directions, its 2n nearest others: a direction no
// neighbour beats is a discrete local minimum, and every basin wider than the sample's spacing
// holds one. Built once per (n, count, antipodal) and shared (the search is deterministic).
// An antipodal lattice, for costs with C(-w) = C(w), holds `count` directions of one half of the
// sphere followed by their opposites: the cost is evaluated on the first half only, so that the
// same work samples the sphere twice as densely.
struct Lattice {
  std::vector<SurfaceVector> directions;
  std::vector<std::vector<int>> neighbours;
  // How many directions the cost is evaluated at: all, or the first half of an antipodal lattice.
  int evaluated{0};
  // Those `evaluated` directions as the rows of one matrix (evaluated x n), for EvaluateRows.
  Eigen::MatrixXd rows;
  // The directions as fixed-size vectors, for n = 3.
  std::vector<Vector3> directions3;
};

template <int N>
const std::vector<typename Sizes<N>::Vector>& TypedDirections(const Lattice& lattice) {
  if constexpr (N == 3) {
    return lattice.directions3;
  } else {
    return lattice.directions;
  }
}

const Lattice& LatticeOf(int n, int count, bool antipodal) {
  static std::mutex mutex;
  static std::map<std::tuple<int, int, bool>, std::unique_ptr<const Lattice>> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  std::unique_ptr<const Lattice>& entry = cache[{n, count, antipodal}];
  if (entry == nullptr) {
    auto lattice = std::make_unique<Lattice>();
    lattice->evaluated = count;
    if (antipodal) {
      // The half with positive last coordinate of a lattice twice as large (a Fibonacci lattice of
      // 2 count points has exactly count there; a Gaussian sample is symmetric in law anyway).
      for (const SurfaceVector& d : surface_search::SampleSphere(n, n == 3 ? 2 * count : count)) {
        if (n != 3 || d[n - 1] > 0.0) lattice->directions.push_back(d);
      }
      lattice->evaluated = static_cast<int>(lattice->directions.size());
      for (int i = 0; i < lattice->evaluated; ++i)
        lattice->directions.push_back(-lattice->directions[i]);
      count = static_cast<int>(lattice->directions.size());
    } else {
      lattice->directions = surface_search::SampleSphere(n, count);
    }
    if (n == 3) {
      for (const SurfaceVector& d : lattice->directions) lattice->directions3.emplace_back(d);
    }
    lattice->rows.resize(lattice->evaluated, n);
    for (int i = 0; i < lattice->evaluated; ++i)
      lattice->rows.row(i) = lattice->directions[i].transpose();
    const int k = std::min(2 * n, count - 1);
    lattice->neighbours.resize(count);
    std::vector<std::pair<double, int>> by_angle(count);
    for (int i = 0; i < count; ++i) {
      for (int j = 0; j < count; ++j)
        by_angle[j] = {-lattice->directions[i].dot(lattice->directions[j]), j};
      std::partial_sort(by_angle.begin(), by_angle.begin() + k + 1, by_angle.end());
      for (int m = 0; m <= k; ++m) {
        if (by_angle[m].second != i) lattice->neighbours[i].push_back(by_angle[m].second);
      }
    }
    entry = std::move(lattice);
  }
  return *entry;
}

// Directions sampled: the options' count for n = 3, twice that with sign-dependent weights, whose
// cost (a torque's weight changes where it changes sign) has more and narrower basins (in 100,000
// random conditions, 3 with no load ended 0.4% above the best with the single count).
int SampleCount(int n, const GripForceSearchOptions& options, bool piecewise) {
  const int base = std::max(options.coarse_directions, 8) * (piecewise ? 2 : 1);
  return n >= 3 ? base << (n - 3) : std::max(base >> 1, 8);
}

// n - 1 orthonormal columns orthogonal to the unit vector d: in closed form for n = 3 (Duff et
// al., "Building an orthonormal basis, revisited", JCGT 2017), else from a Householder reflection.
template <int N>
typename Sizes<N>::Chart ChartAt(const typename Sizes<N>::Vector& d) {
  if constexpr (N == 3) {
    const double sign = std::copysign(1.0, d[2]);
    const double a = -1.0 / (sign + d[2]);
    const double b = d[0] * d[1] * a;
    typename Sizes<N>::Chart U;
    U.col(0) << 1.0 + sign * d[0] * d[0] * a, sign * b, -sign * d[0];
    U.col(1) << b, sign + d[1] * d[1] * a, -d[1];
    return U;
  } else {
    const Eigen::HouseholderQR<typename Sizes<N>::Vector> qr(d);
    const typename Sizes<N>::Square full = qr.householderQ();
    return full.rightCols(d.size() - 1);
  }
}

enum class Source { kSample, kKink, kRefined };

template <int N>
struct Outcome {
  typename Sizes<N>::Vector d;
  double value{kInfinity};
  Source source{Source::kSample};
  bool out_of_evaluations{false};  // of the refinement that found d (source kRefined)
  int kink_finger{-1};             // whose force vanishes at d (source kKink)
  double best_sample{kInfinity};   // the best sampled value
  int samples{0};
  int starts{0};
  int joined{0};  // refinements stopped in the basin of a minimum found before (kJoinedRad)
  int kinks{0};
};

template <int N>
Outcome<N> Search(const Normalised<N>& problem, const GripForceSearchOptions& options,
                  const std::vector<typename Sizes<N>::Vector>& hints, bool try_kinks);

// One refinement from `start` by Newton's method on charts of the sphere (the tangent plane at the
// current unit d, d + U u), with the exact Hessian (Normalised::EvaluateSecondOrder); keeps its end
// point in `best` when it is better. Each step uses the Hessian's eigenvalues' magnitudes (a
// saddle-free step: a descent direction even where the cost is not convex), is capped at
// kMaxStepRad and halved until the cost falls, or stays within round-off of it with a smaller
// gradient (a step below kConvergedStepRad that makes no progress ends the search instead). A
// smooth minimum is located to round-off (quadratic convergence; the search ends after the second
// step below kConvergedStepRad), so that results agree however K is scaled. The refinement ends
// converged when no step makes progress (at a kink of grip(w), or at round-off), and out of
// evaluations after max_evaluations_per_start.
constexpr double kMaxStepRad = 0.15;
constexpr double kConvergedStepRad = 1e-8;
constexpr int kMaxHalvings = 40;
// A refinement that comes this close (rad) to a minimum an earlier one ended in, at no lower cost,
// is in that minimum's basin and stops there (refining on would only find it again).
constexpr double kJoinedRad = 1e-2;

template <int N>
using KnownMinima = std::vector<std::pair<typename Sizes<N>::Vector, double>>;

template <int N>
std::pair<typename Sizes<N>::Vector, double> Refine(const Normalised<N>& problem,
                                                    const GripForceSearchOptions& options,
                                                    const typename Sizes<N>::Vector& start,
                                                    Outcome<N>* best,
                                                    const KnownMinima<N>* known = nullptr) {
  using S = Sizes<N>;
  using Vector = typename S::Vector;
  using Square = typename S::Square;
  using ChartVector = typename S::ChartVector;
  using ChartSquare = Eigen::Matrix<double, S::kChart, S::kChart, 0, S::kMax - 1, S::kMax - 1>;
  ++best->starts;
  const int budget = std::max(options.max_evaluations_per_start, 1);
  Vector d = start.normalized();
  Vector gradient;
  Square hessian;
  double value = problem.EvaluateSecondOrder(d, &gradient, &hessian);
  int used = 1;
  int small_steps = 0;
  bool out_of_evaluations = false;
  while (true) {
    const typename S::Chart U = ChartAt<N>(d);
    const ChartVector g = U.transpose() * gradient;
    if (!(g.norm() > 0.0)) break;
    const ChartSquare chart_hessian = U.transpose() * hessian * U;
    Eigen::SelfAdjointEigenSolver<ChartSquare> eigen;
    if constexpr (N == 3) {
      eigen.computeDirect(chart_hessian);  // 2 x 2 in closed form
    } else {
      eigen.compute(chart_hessian);
    }
    ChartVector magnitude = eigen.eigenvalues().cwiseAbs();
    const double floor = std::max(magnitude.maxCoeff() * 1e-12, 1e-300);
    magnitude = magnitude.cwiseMax(floor);
    ChartVector step =
        -(eigen.eigenvectors() * (eigen.eigenvectors().transpose() * g).cwiseQuotient(magnitude));
    static const double cap = std::tan(kMaxStepRad);
    if (!(step.norm() <= cap)) step *= cap / step.norm();
    bool accepted = false;
    Vector next_d, next_gradient;
    Square next_hessian;
    for (int halving = 0; halving < kMaxHalvings; ++halving) {
      if (used >= budget) {
        out_of_evaluations = true;
        break;
      }
      next_d = (d + U * step).normalized();
      const double next = problem.EvaluateSecondOrder(next_d, &next_gradient, &next_hessian);
      ++used;
      if (next < value ||
          (next <= value * (1.0 + 1e-14) && next_gradient.norm() < gradient.norm())) {
        accepted = true;
        value = next;
        break;
      }
      // A step this small that makes no progress is round-off: d is the minimum.
      if (step.norm() < kConvergedStepRad) break;
      step *= 0.5;
    }
    if (!accepted) break;  // converged (no progress within round-off) or out of evaluations
    d = next_d;
    gradient = next_gradient;
    hessian = next_hessian;
    if (known != nullptr && std::any_of(known->begin(), known->end(), [&](const auto& minimum) {
          return value >= minimum.second &&
                 (d - minimum.first).squaredNorm() < kJoinedRad * kJoinedRad;
        })) {
      ++best->joined;
      break;
    }
    // After a step below kConvergedStepRad the point is within about its square of the minimum;
    // one more step takes it to round-off, so that answers are smooth in the inputs (a weight fit
    // differentiates them by steps of 1e-6).
    if (step.norm() < kConvergedStepRad && ++small_steps == 2) break;
  }
  // A refined point wins ties against the samples it started from.
  if (value <= best->value ||
      (best->source == Source::kSample && value <= best->value * (1.0 + 1e-12))) {
    best->d = d;
    best->value = value;
    best->source = Source::kRefined;
    best->out_of_evaluations = out_of_evaluations;
  }
  return {d, value};
}

// A point where one finger's internal force vanishes (Q_i d = 0), and the directions that leave it
// (the row space of Q_i, orthonormal columns orthogonal to d).
template <int N>
struct Kink {
  typename Sizes<N>::Vector d;
  double value{kInfinity};
  int finger{-1};
  Eigen::Matrix<double, N, Eigen::Dynamic, 0, Sizes<N>::kMax, Sizes<N>::kMax> exits;
};

// The neighbourhood of a kink point, sampled in polar coordinates. The point is a vertex of the
// surface (a cone on it), and the cost around it can form a moat with several minima within one
// spacing of the coarse sample, whose samples then see only one of them: refinements from that one
// all end in the same minimum. Rings at angles kKinkRingRadii from d, each in the directions of a
// lattice of the exits' sphere (a circle for a hard finger), resolve the moat; a ring point no
// neighbour beats (its lattice neighbours on the ring, and the same direction on the rings inside
// and outside) and within kKinkRingMargin of the best found so far is refined.
template <int N>
void SearchAroundKink(const Normalised<N>& problem, const GripForceSearchOptions& options,
                      const Kink<N>& kink, Outcome<N>* best) {
  using Vector = typename Sizes<N>::Vector;
  const int r = static_cast<int>(kink.exits.cols());
  // The ring's directions in the exits' coordinates, and each one's neighbours on the ring.
  static const std::vector<SurfaceVector> kTwoExits{SurfaceVector::Constant(1, 1.0),
                                                    SurfaceVector::Constant(1, -1.0)};
  static const std::vector<std::vector<int>> kNoNeighbours(2);
  const Lattice* lattice = r == 1 ? nullptr : &LatticeOf(r, kKinkRingDirections << (r - 2), false);
  const std::vector<SurfaceVector>& exit_directions =
      lattice == nullptr ? kTwoExits : lattice->directions;
  const std::vector<std::vector<int>>& ring_neighbours =
      lattice == nullptr ? kNoNeighbours : lattice->neighbours;
  const int m = static_cast<int>(exit_directions.size());
  const int radii = static_cast<int>(kKinkRingRadii.size());
  Eigen::Matrix<double, Eigen::Dynamic, N, 0, Eigen::Dynamic, Sizes<N>::kMax> points(radii * m,
                                                                                     problem.n);
  for (int k = 0; k < m; ++k) {
    const Vector v = kink.exits * exit_directions[k];
    for (int ring = 0; ring < radii; ++ring) {
      const auto [cos_r, sin_r] = kKinkRingCosSin[ring];
      points.row(ring * m + k) = (cos_r * kink.d + sin_r * v).transpose();
    }
  }
  std::vector<double> values(radii * m);
  problem.EvaluateRows(points, values.data());
  const double threshold = best->value * (1.0 + kKinkRingMargin);
  for (int ring = 0; ring < radii; ++ring) {
    for (int k = 0; k < m; ++k) {
      const double value = values[ring * m + k];
      if (!(value <= threshold)) continue;
      bool minimum = std::all_of(ring_neighbours[k].begin(), ring_neighbours[k].end(),
                                 [&](int j) { return value <= values[ring * m + j]; });
      if (ring > 0) minimum = minimum && value <= values[(ring - 1) * m + k];
      if (ring + 1 < radii) minimum = minimum && value <= values[(ring + 1) * m + k];
      if (minimum) Refine(problem, options, Vector(points.row(ring * m + k).transpose()), best);
    }
  }
}

// The way out of a kink point: where C^2 rises out of it in every direction (beta > 0 and
// |M^(-1/2) c_e| <= beta, in the exits' coordinates x: slope c_e . x + beta sqrt(x' M x), M =
// (Q_i E)'(Q_i E)) the point is a local minimum and stays a candidate as it is. Otherwise a minimum
// can lie arbitrarily close to it (closer than any ring of SearchAroundKink, where Newton's steps,
// shortened by grip's curvature 1 / |Q_i d| around the kink, spiral into the kink instead): the
// steepest exit x* = -M^(-1) c_e (for beta > 0; -c_e otherwise) is probed at angles 1e-7 - 0.1 rad
// and the best probe below the kink's value refined.
template <int N>
void LeaveKink(const Normalised<N>& problem, const GripForceSearchOptions& options,
               const Kink<N>& kink, Outcome<N>* best) {
  using Vector = typename Sizes<N>::Vector;
  Vector c;
  double beta = 0.0;
  problem.KinkSlopes(kink.d, kink.finger, &c, &beta);
  constexpr int kMax = Sizes<N>::kMax;
  using ExitVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMax, 1>;
  using ExitSquare = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMax, kMax>;
  const ExitVector c_e = kink.exits.transpose() * c;
  const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMax> QE =
      problem.Q.template middleRows<3>(3 * kink.finger) * kink.exits;
  const ExitSquare M = QE.transpose() * QE;
  ExitVector x = -c_e;
  if (beta > 0.0) {
    const Eigen::LDLT<ExitSquare> ldlt(M);
    if (ldlt.info() != Eigen::Success) return;
    x = -ldlt.solve(c_e);
    // |M^(-1/2) c_e|^2 = c_e' M^(-1) c_e: no exit descends when it is at most beta^2.
    if (!(c_e.dot(-x) > beta * beta)) return;
  }
  if (!(x.norm() > 0.0) || !x.allFinite()) return;
  const Vector v = Vector(kink.exits * x).normalized();
  Vector start;
  double value = kink.value;
  for (double angle = 1e-7; angle < 0.2; angle *= 10.0) {
    const Vector d = std::cos(angle) * kink.d + std::sin(angle) * v;
    const double probe = problem.Evaluate(d, nullptr);
    if (probe < value) {
      value = probe;
      start = d;
    }
  }
  if (value < kink.value) Refine(problem, options, start, best);
}

// The points where one finger's internal force vanishes, where grip(w) is not differentiable and a
// local search can stall short of them (L-BFGS stopped there with a failure code although its point
// was optimal; Newton's steps shrink as the Hessian grows): each is a candidate itself,
// and the neighbourhoods of the kRingKinks best are searched (SearchAroundKink).
template <int N>
void TryKinks(const Normalised<N>& problem, const GripForceSearchOptions& options,
              Outcome<N>* best) {
  using Vector = typename Sizes<N>::Vector;
  const int n = problem.n;
  std::vector<Kink<N>> kinks;
  for (int i = 0; i < kNumFingers; ++i) {
    const Eigen::Matrix<double, 3, N, 0, 3, Sizes<N>::kMax> Qi =
        problem.Q.template middleRows<3>(3 * i);
    const Eigen::JacobiSVD<Eigen::Matrix<double, 3, N, 0, 3, Sizes<N>::kMax>> svd(
        Qi, Eigen::ComputeFullV);
    int rank = 0;
    for (int k = 0; k < svd.singularValues().size(); ++k)
      rank += svd.singularValues()[k] > kKinkSingularValue;
    const int null_dimension = n - rank;
    if (null_dimension == 0 || null_dimension == n) continue;
    std::vector<Vector> candidates;
    const auto null_space = svd.matrixV().rightCols(null_dimension);
    if (null_dimension == 1) {
      candidates = {Vector(null_space), Vector(-null_space)};
    } else {
      // The same search restricted to the null space (orthonormal columns, so Q N stays
      // orthonormal; no further kinks: with two fingers' internal forces zero the third's is zero
      // too).
      Normalised<Eigen::Dynamic> sub;
      sub.n = null_dimension;
      sub.B = problem.B * null_space;
      sub.a = problem.a;
      sub.Q = problem.Q * null_space;
      sub.B0 = problem.B0;
      sub.kp = problem.kp;
      sub.kn = problem.kn;
      sub.piecewise = problem.piecewise;
      sub.Precompute();
      const Outcome<Eigen::Dynamic> restricted = Search(sub, options, {}, false);
      problem.evaluations += sub.evaluations;
      candidates = {Vector(null_space * restricted.d)};
    }
    for (const Vector& d : candidates) {
      Kink<N> kink{d.normalized(), problem.Evaluate(d, nullptr), i, svd.matrixV().leftCols(rank)};
      ++best->kinks;
      if (kink.value <= best->value) {
        best->d = kink.d;
        best->value = kink.value;
        best->source = Source::kKink;
        best->kink_finger = i;
      }
      kinks.push_back(std::move(kink));
    }
  }
  std::stable_sort(kinks.begin(), kinks.end(),
                   [](const Kink<N>& x, const Kink<N>& y) { return x.value < y.value; });
  for (const Kink<N>& kink : kinks) {
    if (kink.value <= best->value * (1.0 + kKinkRingMargin))
      LeaveKink(problem, options, kink, best);
  }
  if (static_cast<int>(kinks.size()) > kRingKinks) kinks.resize(kRingKinks);
  for (const Kink<N>& kink : kinks) SearchAroundKink(problem, options, kink, best);
}

template <int N>
Outcome<N> Search(const Normalised<N>& problem, const GripForceSearchOptions& options,
                  const std::vector<typename Sizes<N>::Vector>& hints, bool try_kinks) {
  using Vector = typename Sizes<N>::Vector;
  const int n = problem.n;
  // With no load and weights independent of the torques' signs, C(-w) = C(w).
  const bool antipodal = problem.a.isZero(0.0) && !problem.piecewise;
  const Lattice& lattice = LatticeOf(n, SampleCount(n, options, problem.piecewise), antipodal);
  const std::vector<Vector>& lattice_directions = TypedDirections<N>(lattice);
  const int lattice_size = static_cast<int>(lattice_directions.size());
  // The directions sampled: the lattice's, then these.
  std::vector<Vector> extras;
  extras.reserve(hints.size() + 1);
  if (!problem.a.isZero(0.0)) {  // the unconstrained optimum's direction
    // (n + n0 is the number of the caller's unknowns, at most kMaxSurfaceDimension)
    using AllMap =
        Eigen::Matrix<double, kNumJoints, Eigen::Dynamic, 0, kNumJoints, kMaxSurfaceDimension>;
    AllMap A(kNumJoints, n + problem.NullDimension());
    A << problem.B, problem.B0;
    const AllMap B_all = A;
    A = problem.kp.asDiagonal() * A;
    SurfaceVector x = A.completeOrthogonalDecomposition().solve(
        JointTorques(-problem.kp.cwiseProduct(problem.a)));
    if (problem.piecewise)
      x = MinimizePiecewiseQuadratic(B_all, problem.a, problem.kp, problem.kn, x);
    const Vector w = x.head(n);
    if (w.norm() > 0.0 && w.allFinite()) extras.push_back(w);
  }
  for (const Vector& h : hints) extras.push_back(h);
  const size_t total = lattice_size + extras.size();
  const auto direction = [&](size_t k) -> const Vector& {
    return static_cast<int>(k) < lattice_size ? lattice_directions[k] : extras[k - lattice_size];
  };

  Outcome<N> best;
  std::vector<double> values(total);
  // (the opposites of an antipodal lattice are not candidates of their own)
  std::vector<double> candidate_values(total, kInfinity);
  problem.EvaluateRows(lattice.rows, values.data());
  for (size_t k = 0; k < total; ++k) {
    if (static_cast<int>(k) < lattice.evaluated) {
      candidate_values[k] = values[k];
    } else if (static_cast<int>(k) < lattice_size) {  // an opposite
      values[k] = values[k - lattice.evaluated];
      continue;
    } else {
      values[k] = candidate_values[k] = problem.Evaluate(direction(k), nullptr);
    }
    if (values[k] < best.value) {
      best.d = direction(k);
      best.value = values[k];
    }
  }
  best.best_sample = best.value;
  best.samples = static_cast<int>(total) - (lattice_size - lattice.evaluated);

  // Starts: the discrete local minima of the lattice (best first, at most twice the starts asked
  // for), the hints, then the best separated samples up to the starts asked for.
  const int count = std::max(options.refine_starts, 1) + std::max(n - 3, 0);
  std::vector<int> minima;
  for (int i = 0; i < lattice.evaluated; ++i) {
    const auto& around = lattice.neighbours[static_cast<size_t>(i)];
    if (std::all_of(around.begin(), around.end(), [&](int j) { return values[i] <= values[j]; }))
      minima.push_back(i);
  }
  std::stable_sort(minima.begin(), minima.end(),
                   [&](int x, int y) { return values[x] < values[y]; });
  if (static_cast<int>(minima.size()) > 2 * count) minima.resize(2 * count);
  std::vector<Vector> starts;
  starts.reserve(minima.size() + extras.size() + count);
  for (int i : minima) starts.push_back(direction(i));
  for (const Vector& d : extras) starts.push_back(d.normalized());
  const int enough = count + static_cast<int>(extras.size());
  const std::vector<Vector> separated =
      static_cast<int>(starts.size()) >= enough
          ? std::vector<Vector>{}
          : SeparatedBestOf<Vector>(total, direction, candidate_values, count,
                                    options.start_separation_rad);
  for (const Vector& d : separated) {
    if (static_cast<int>(starts.size()) >= enough) break;
    if (std::none_of(starts.begin(), starts.end(),
                     [&](const Vector& s0) { return (s0 - d).norm() < 1e-12; })) {
      starts.push_back(d);
    }
  }
  // Each refinement stops where it joins a minimum an earlier one found (kJoinedRad).
  KnownMinima<N> ends;
  for (const Vector& start : starts) ends.push_back(Refine(problem, options, start, &best, &ends));
  if (try_kinks) TryKinks(problem, options, &best);
  return best;
}

// sum_i |Phi_i z|, N.
template <typename Phi>
double GripOf(const Phi& phi, const SurfaceVector& z) {
  double g = 0.0;
  for (int i = 0; i < kNumFingers; ++i) g += (phi.template middleRows<3>(3 * i) * z).norm();
  return g;
}

std::string_view SourceName(Source source) {
  switch (source) {
    case Source::kSample:
      return "a sampled direction";
    case Source::kKink:
      return "a kink direction";
    case Source::kRefined:
      return "a Newton refinement";
  }
  return "unknown";
}

// z = c (Z_w w + Z_t t), the caller's unknowns from the normalised ones.
using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxSurfaceDimension,
                                  kMaxSurfaceDimension>;
using ForceMap = Eigen::Matrix<double, kNumForceComponents, Eigen::Dynamic, 0, kNumForceComponents,
                               kMaxSurfaceDimension>;
struct Coordinates {
  SmallMatrix Z_w;  // n x r
  SmallMatrix Z_t;  // n x n0
  SmallMatrix W_z;  // r x n: w = W_z z
};

template <int N>
GripForceSearchResult Finish(const GripForceSurface& surface, double c,
                             const Normalised<N>& problem, const Outcome<N>& best,
                             const Coordinates& coordinates) {
  typename Sizes<N>::Vector w = best.d / problem.Grip(best.d);
  const bool symmetric = !surface.sign_dependent && surface.a.isZero(0.0);
  if (symmetric) {  // C(z) = C(-z): the squeezing one
    const Vector3 centroid = (surface.p_OC[0] + surface.p_OC[1] + surface.p_OC[2]) / 3.0;
    const ContactForces F = problem.Q * w;
    double squeeze = 0.0;
    for (int i = 0; i < kNumFingers; ++i)
      squeeze += F.segment<3>(3 * i).dot(centroid - surface.p_OC[i]);
    if (squeeze < 0.0) w = -w;
  }
  GripForceSearchResult result;
  SurfaceVector z = coordinates.Z_w * w;
  if (problem.NullDimension() > 0) z += coordinates.Z_t * problem.NullPart(w);
  result.z = (c / GripOf(surface.Phi, z)) * z;  // on the surface in the caller's coordinates
  result.grip_force_error_n = std::abs(GripOf(surface.Phi, result.z) - c);
  SolverReport& report = result.report;
  report.evaluations = static_cast<int>(problem.evaluations);
  // (integers only, so std::to_string: a string stream costs more than a small search)
  std::string& message = report.message;
  message = "best of " + std::to_string(best.samples) + " directions, " +
            std::to_string(best.starts) + " Newton refinements";
  if (best.joined > 0) {
    message += " (" + std::to_string(best.joined) + " stopped on joining a minimum found before)";
  }
  message += " and " + std::to_string(best.kinks) + " kink directions: ";
  message += SourceName(best.source);
  if (best.source == Source::kRefined && best.out_of_evaluations) {
    message += " (its refinement ran out of evaluations)";
  } else if (best.source == Source::kKink) {
    message += " (finger " + std::to_string(best.kink_finger) + "'s internal force zero)";
  }
  if (problem.NullDimension() > 0) {
    message += "; " + std::to_string(problem.NullDimension()) +
               " unknown(s) moving no internal force solved at each point";
  }
  if (!(result.grip_force_error_n <= 1e-9 * c)) {
    report.status = SolverStatus::kFailure;
    report.message = Describe("grip force constraint violated by ", result.grip_force_error_n,
                              " N (", report.message, ")");
  } else if (best.source == Source::kSample) {
    report.status = SolverStatus::kFailure;
    report.message = "no refinement reached the best sampled direction (" + report.message + ")";
  } else if (best.source == Source::kRefined && best.out_of_evaluations) {
    report.status = SolverStatus::kIterationLimit;
  } else {
    report.status = SolverStatus::kConverged;
  }
  return result;
}

template <int N>
GripForceSearchResult Run(const GripForceSurface& surface, double c,
                          const GripForceSearchOptions& options,
                          const std::vector<SurfaceVector>& hints, const ForceMap& U_r,
                          const Coordinates& coordinates) {
  const double scale = surface.sign_dependent
                           ? std::max(surface.k_positive.maxCoeff(), surface.k_negative.maxCoeff())
                           : surface.k_positive.maxCoeff();
  Normalised<N> problem;
  problem.n = static_cast<int>(U_r.cols());
  problem.B = surface.B * coordinates.Z_w;
  problem.B0 = surface.B * coordinates.Z_t;
  problem.a = surface.a / c;
  problem.Q = U_r;
  problem.kp = surface.k_positive / scale;
  problem.kn = (surface.sign_dependent ? surface.k_negative : surface.k_positive) / scale;
  problem.piecewise = surface.sign_dependent;
  problem.Precompute();
  std::vector<typename Sizes<N>::Vector> w_hints;
  for (const SurfaceVector& h : hints) {
    const typename Sizes<N>::Vector w = coordinates.W_z * h;
    if (w.norm() > 0.0 && w.allFinite()) w_hints.push_back(w);
  }
  return Finish(surface, c, problem, Search(problem, options, w_hints, true), coordinates);
}

}  // namespace

GripForceSearchResult SearchGripForceSurface(const GripForceSurface& surface, double grip_force_n,
                                             const GripForceSearchOptions& options,
                                             const std::vector<SurfaceVector>& hints) {
  ValidateGripForce(grip_force_n);
  const int n = static_cast<int>(surface.Phi.cols());
  if (n < 2 || n > kMaxSurfaceDimension || surface.B.cols() != n) {
    throw GraspError("",
                     Describe("grip-force surface: B has ", surface.B.cols(), " and Phi ", n,
                              " columns; both need the same number, 2 to ", kMaxSurfaceDimension));
  }
  for (const SurfaceVector& h : hints) {
    if (h.size() != n)
      throw GraspError("", Describe("grip-force surface hint of size ", h.size(), ", not ", n));
  }
  const JointWeights& kn = surface.sign_dependent ? surface.k_negative : surface.k_positive;
  if (!(surface.k_positive.minCoeff() > 0.0) || !(kn.minCoeff() > 0.0) ||
      !surface.k_positive.allFinite() || !kn.allFinite()) {
    throw GraspError("weights",
                     Describe("must be finite and > 0, got ", surface.k_positive.transpose()));
  }
  // Phi = U Sigma V': w = Sigma V_r' z moves the internal forces U_r w (orthonormal columns), t =
  // V_0' z none.
  // (both sizes dynamic: Eigen 3.4's JacobiSVD sizes its QR workspace wrongly for a fixed number
  // of rows and a dynamic number of columns)
  using PhiMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kNumForceComponents,
                                  kMaxSurfaceDimension>;
  const Eigen::JacobiSVD<PhiMatrix> svd(PhiMatrix(surface.Phi),
                                        Eigen::ComputeThinU | Eigen::ComputeFullV);
  const SurfaceVector sigma = svd.singularValues();
  int rank = 0;
  for (int k = 0; k < sigma.size(); ++k) rank += sigma[k] > 1e-10 * sigma[0];
  if (rank < 2) {
    throw GraspError("", Describe("the internal-force map has rank ", rank, " (singular values ",
                                  sigma.transpose(), "): no grip-force surface to search"));
  }
  Coordinates coordinates;
  coordinates.Z_w = svd.matrixV().leftCols(rank) * sigma.head(rank).cwiseInverse().asDiagonal();
  coordinates.Z_t = svd.matrixV().rightCols(n - rank);
  coordinates.W_z = sigma.head(rank).asDiagonal() * svd.matrixV().leftCols(rank).transpose();
  const ForceMap U_r = svd.matrixU().leftCols(rank);
  if (rank == 3) return Run<3>(surface, grip_force_n, options, hints, U_r, coordinates);
  return Run<Eigen::Dynamic>(surface, grip_force_n, options, hints, U_r, coordinates);
}

namespace surface_search {
std::vector<SurfaceVector> SampleSphere(int n, int count) {
  std::vector<SurfaceVector> directions;
  directions.reserve(count);
  if (n == 2) {
    for (int i = 0; i < count; ++i) {
      const double angle = 2.0 * std::numbers::pi * (i + 0.5) / count;
      directions.emplace_back(Vector2(std::cos(angle), std::sin(angle)));
    }
  } else if (n == 3) {
    for (const Vector3& d : FibonacciDirections(count)) directions.emplace_back(d);
  } else {
    std::mt19937 rng(kSphereSeed);
    std::normal_distribution<double> gauss(0.0, 1.0);
    for (int i = 0; i < count; ++i) {
      SurfaceVector d(n);
      for (int k = 0; k < n; ++k) d[k] = gauss(rng);
      directions.emplace_back(d.normalized());
    }
  }
  return directions;
}

std::vector<SurfaceVector> SeparatedBest(const std::vector<SurfaceVector>& directions,
                                         const std::vector<double>& value, int count,
                                         double min_angle_rad) {
  return SeparatedBestOf<SurfaceVector>(
      directions.size(), [&](size_t i) -> const SurfaceVector& { return directions[i]; }, value,
      count, min_angle_rad);
}

Eigen::MatrixXd ChartBasis(const SurfaceVector& d) { return ChartAt<Eigen::Dynamic>(d); }

}  // namespace surface_search
}  // namespace grasp::core
