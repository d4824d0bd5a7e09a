#pragma once
/// @file
/// The diagonal weight matrix K of the minimum-torque cost ||K tau|| (paper 2.6, 4.2, Table 2).

#include <string>

#include "grasp/core/grasp_error.h"
#include "grasp/core/types.h"

namespace grasp::core {

/// The weight presets of Table 2.
enum class WeightPreset {
  /// Kb: k_j = 1 / (m_j PCSA_j), moment arm times physiological cross-sectional area.
  kBiomechanical,
  /// Kh: the paper's heuristic modification of Kb.
  kHeuristic,
};

/// The 12 diagonal entries of a preset (dimensionless as published), thumb 1..4, index 1..4,
/// middle 1..4.
JointWeights PresetWeights(WeightPreset preset);

/// Largest accepted joint weight (dimensionless; the presets' are below 10). The scale of K does
/// not change a prediction, but its cost ||K tau|| overflows for weights near 1e308.
inline constexpr double kMaxJointWeight = 1e6;

/// Appends a violation named `field_prefix` + "[j]" to `out` for each entry not finite, > 0 and at
/// most kMaxJointWeight.
void CheckWeights(const JointWeights& k, const std::string& field_prefix, RuleViolations* out);

/// CheckWeights, then @throws GraspError with every violation.
void ValidateWeights(const JointWeights& k, const std::string& field_prefix = "weights");

}  // namespace grasp::core
