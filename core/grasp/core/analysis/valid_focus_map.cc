#include "grasp/core/analysis/valid_focus_map.h"

#include <cmath>
#include <utility>

#include "grasp/core/grasp_error.h"
#include "grasp/core/input_rules.h"

namespace grasp::core {
namespace {

double Cross2(const Vector2& a, const Vector2& b) { return a.x() * b.y() - a.y() * b.x(); }

}  // namespace

Vector2 FocusGrid::CellCentre(int iu, int iv) const {
  return {u_min_m + (iu + 0.5) * (u_max_m - u_min_m) / u_count,
          v_min_m + (iv + 0.5) * (v_max_m - v_min_m) / v_count};
}

FocusValidity ClassifyFocus(const TripodContacts& contacts, const ContactPlane& plane,
                            const Vector3& p_OF) {
  std::array<Vector2, kNumFingers> u;
  for (int i = 0; i < kNumFingers; ++i) {
    const Vector2 v = plane.InPlane(p_OF - contacts[i].p_OC);
    if (v.norm() < 1e-12) return FocusValidity::kNeither;
    u[i] = v.normalized();
  }
  // sum_i lambda_i u_i = 0 with lambda_i = cross(u_{i+1}, u_{i+2}).
  const std::array<double, kNumFingers> lambda = {Cross2(u[1], u[2]), Cross2(u[2], u[0]),
                                                  Cross2(u[0], u[1])};
  bool friction = true;
  int positive = 0;
  int negative = 0;
  for (int i = 0; i < kNumFingers; ++i) {
    const Vector3 direction = u[i].x() * plane.x_axis + u[i].y() * plane.y_axis;
    const double a = contacts[i].n_O.dot(direction);
    const double tangential = (direction - a * contacts[i].n_O).norm();
    const double push = lambda[i] * a;  // normal component of the force for s = +1
    if (std::abs(lambda[i]) > 1e-12) {
      friction = friction && tangential <= contacts[i].friction_coefficient * std::abs(a);
    }
    if (push > 1e-12) ++positive;
    if (push < -1e-12) ++negative;
  }
  const bool unilateral = positive == kNumFingers || negative == kNumFingers;
  if (unilateral && friction) return FocusValidity::kBoth;
  if (friction) return FocusValidity::kFrictionOnly;
  if (unilateral) return FocusValidity::kUnilateralOnly;
  return FocusValidity::kNeither;
}

void CheckFocusGrid(const FocusGrid& grid, const std::string& prefix, RuleViolations* out) {
  const auto check_range = [&](const char* axis, double min_m, double max_m) {
    if (!std::isfinite(min_m) || !std::isfinite(max_m) || !(min_m < max_m)) {
      out->push_back({Describe(prefix, ".", axis, "_max_m"),
                      Describe(axis, " range must be finite with ", axis, "_min_m < ", axis,
                               "_max_m, got [", min_m, ", ", max_m, "] m")});
      return;
    }
    for (const auto& [bound, value] : {std::pair{"_min_m", min_m}, std::pair{"_max_m", max_m}}) {
      if (std::abs(value) > kMaxPositionM) {
        out->push_back(
            {Describe(prefix, ".", axis, bound),
             Describe("must lie within ", kMaxPositionM, " m of the contact plane's origin, got ",
                      value, " m (a unit mix-up? grid coordinates are in metres)")});
      }
    }
  };
  check_range("u", grid.u_min_m, grid.u_max_m);
  check_range("v", grid.v_min_m, grid.v_max_m);
  for (const auto& [name, count] :
       {std::pair{".u_count", grid.u_count}, std::pair{".v_count", grid.v_count}}) {
    if (count < 1 || count > kMaxFocusGridCount) {
      out->push_back(
          {prefix + name, Describe("must lie in 1..", kMaxFocusGridCount, ", got ", count)});
    }
  }
  const long cells = static_cast<long>(grid.u_count) * grid.v_count;
  if (cells > kMaxFocusGridCells) {
    out->push_back({prefix, Describe("at most ", kMaxFocusGridCells, " cells, got ", cells)});
  }
}

ValidFocusMap ComputeValidFocusMap(const TripodContacts& contacts, const FocusGrid& grid) {
  return *ComputeValidFocusMap(contacts, grid, {});
}

std::optional<ValidFocusMap> ComputeValidFocusMap(const TripodContacts& contacts,
                                                  const FocusGrid& grid,
                                                  const std::function<bool()>& should_stop) {
  RuleViolations violations;
  CheckContacts(contacts, &violations);
  CheckFocusGrid(grid, "grid", &violations);
  ThrowIfAny(std::move(violations));
  ValidFocusMap map;
  map.plane = ComputeContactPlane(contacts);
  map.grid = grid;
  map.cells.resize(static_cast<size_t>(grid.u_count) * grid.v_count);
  for (int iv = 0; iv < grid.v_count; ++iv) {
    if (should_stop && should_stop()) return std::nullopt;
    for (int iu = 0; iu < grid.u_count; ++iu) {
      map.cells[iv * grid.u_count + iu] =
          ClassifyFocus(contacts, map.plane, map.plane.PointAt(grid.CellCentre(iu, iv)));
    }
  }
  return map;
}

}  // namespace grasp::core
