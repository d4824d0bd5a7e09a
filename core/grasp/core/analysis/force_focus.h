#pragma once
/// @file
/// The force focus (paper 2.3): where the lines of action of the contact forces meet in the
/// contact plane.

#include "grasp/core/statics/contact.h"
#include "grasp/core/types.h"

namespace grasp::core {

struct ForceFocus {
  /// False when fewer than two forces have an in-plane component or all are parallel.
  bool defined{false};
  /// p_OF: the least-squares intersection of the in-plane force lines, m, in O (in the plane).
  Vector3 p_OF{Vector3::Zero()};
  /// Root-mean-square distance from p_OF to the lines used, m (0 when they are concurrent).
  double residual_m{0.0};
  /// How many lines were used (a force with no in-plane component has no line).
  int lines_used{0};
};

/// The least-squares intersection of the lines through each contact point along the in-plane part
/// of its force (in-plane = in the plane of the three contacts, horizontal in the paper's
/// experiment). A line is used when its in-plane force exceeds 1e-9 of the largest; the lines are
/// parallel when the normal matrix's smallest eigenvalue is below 1e-9 (of at most 3).
/// @throws GraspError when the layout is degenerate.
ForceFocus ComputeForceFocus(const TripodContacts& contacts, const ContactForces& t);

}  // namespace grasp::core
