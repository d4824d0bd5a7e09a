#pragma once
/// @file
/// Where the force focus may lie for the internal forces to satisfy the contact constraints, with
/// no external force (paper 2.4, Fig. 3).

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "grasp/core/statics/contact.h"
#include "grasp/core/statics/contact_plane.h"
#include "grasp/core/types.h"

namespace grasp::core {

/// Which constraints internal forces with a given focus can satisfy.
enum class FocusValidity {
  kBoth,            ///< unilateral and friction (Fig. 3 dark grey)
  kFrictionOnly,    ///< inside all three friction double cones, but some finger would pull
  kUnilateralOnly,  ///< every finger pushes, but some force leaves its friction cone
  kNeither,
};

/// The classification of one focus p_OF (m, in O; projected onto the contact plane). The internal
/// forces with focus F point along u_i = F - p_OCi; their magnitudes are fixed up to one common
/// factor s lambda_i by sum_i lambda_i u_i = 0, and either sign s may be chosen. Friction (a double
/// cone, sign-free): every non-zero force has |tangential| <= mu |normal|. Unilateral: for one
/// sign s, every force has a positive normal component. A focus on a contact point is kNeither.
FocusValidity ClassifyFocus(const TripodContacts& contacts, const ContactPlane& plane,
                            const Vector3& p_OF);

/// A regular grid in the contact plane's coordinates (ContactPlane::InPlane around its origin).
struct FocusGrid {
  double u_min_m{-0.06};
  double u_max_m{0.06};
  double v_min_m{-0.06};
  double v_max_m{0.06};
  int u_count{100};
  int v_count{100};
  /// Coordinates of cell (iu, iv): cell centres, so the grid covers [min, max].
  Vector2 CellCentre(int iu, int iv) const;
};

struct ValidFocusMap {
  ContactPlane plane;
  FocusGrid grid;
  /// v_count rows of u_count cells: cells[iv * u_count + iu].
  std::vector<FocusValidity> cells;
  FocusValidity at(int iu, int iv) const { return cells[iv * grid.u_count + iu]; }
};

/// Most cells along one side of a grid.
inline constexpr int kMaxFocusGridCount = 4096;
/// Most cells of a grid (0.2 s of work in the dev build, a 1 MB answer).
inline constexpr long kMaxFocusGridCells = 1000000;

/// The grid rules: each range finite with min < max (violation named `prefix` + ".u_max_m" or
/// ".v_max_m"), each bound within kMaxPositionM of the plane's origin (named by the bound,
/// ".u_min_m"
/// ...: beyond it a cell's centre can overflow, and a focus that far is a unit mix-up), counts in
/// 1..kMaxFocusGridCount (".u_count", ".v_count") and at most kMaxFocusGridCells cells (`prefix`).
void CheckFocusGrid(const FocusGrid& grid, const std::string& prefix, RuleViolations* out);

/// The map of `grid` for `contacts`.
/// @throws GraspError for invalid contacts, a degenerate layout, or a grid that breaks
/// CheckFocusGrid (fields below "grid").
ValidFocusMap ComputeValidFocusMap(const TripodContacts& contacts, const FocusGrid& grid);

/// The same, polling `should_stop` before each row of cells (up to 4,096 of them): nullopt once it
/// returns true.
std::optional<ValidFocusMap> ComputeValidFocusMap(const TripodContacts& contacts,
                                                  const FocusGrid& grid,
                                                  const std::function<bool()>& should_stop);

}  // namespace grasp::core
