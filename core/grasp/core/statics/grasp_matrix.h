#pragma once
/// @file
/// The grasp matrix G of three hard-finger contacts (paper eq. 3-4), its null space (internal
/// forces, section 2.3) and the particular solution of the equilibrium G t = -w_ext (eq. 5-6).

#include "grasp/core/statics/contact.h"
#include "grasp/core/types.h"

namespace grasp::core {

/// Two contacts closer than this (m) are coincident.
inline constexpr double kMinContactSeparation = 1e-6;
/// Three contacts whose triangle has 2*area / (longest edge)^2 below this are collinear.
inline constexpr double kMinContactTriangleShape = 1e-9;

/// Throws unless the three contact points span a triangle: G then has full rank 6.
/// @throws GraspError naming "contacts" when two points coincide or all three are collinear.
void CheckContactLayout(const TripodContacts& contacts);

/// G (6x9) = [I I I; S(p_OC1) S(p_OC2) S(p_OC3)] with S(r) the cross-product matrix, so that
/// G t is the net wrench (force; torque about O) the contact forces t exert on the object.
/// @throws GraspError when the layout is degenerate (see CheckContactLayout).
GraspMatrix ComputeGraspMatrix(const TripodContacts& contacts);

/// An orthonormal basis E (9x3) of ker G: the internal forces. Built from the three pairwise
/// "edge" forces (equal and opposite along the line joining two contacts), orthonormalised by a
/// Householder QR, so every column lies in the contact plane and G E = 0 to rounding.
/// @throws GraspError when the layout is degenerate.
InternalForceBasis ComputeInternalForceBasis(const TripodContacts& contacts);

/// The manipulating forces t_v = -G^+ w_ext (9), N: the minimum-norm contact forces that balance
/// the external wrench w_ext (force N; torque about O, N m). t_v is orthogonal to ker G, so the
/// split of any t into t_v + E y is unique. G must have full row rank.
ContactForces ComputeManipulatingForces(const GraspMatrix& G, const Wrench& w_ext);

}  // namespace grasp::core
