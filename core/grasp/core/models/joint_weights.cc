#include "grasp/core/models/joint_weights.h"

#include <cmath>

#include "grasp/core/grasp_error.h"

namespace grasp::core {

JointWeights PresetWeights(WeightPreset preset) {
  JointWeights k;
  switch (preset) {
    case WeightPreset::kBiomechanical:
      k << 0.3, 0.7, 0.7, 3.1, 7.3, 0.5, 1.0, 5.2, 7.3, 0.5, 1.0, 5.2;
      return k;
    case WeightPreset::kHeuristic:
      k << 0.1, 0.1, 0.5, 1.0, 4.0, 1.0, 2.0, 3.0, 4.0, 1.0, 2.0, 3.0;
      return k;
  }
  throw GraspError("weights", "unknown weight preset");
}

void CheckWeights(const JointWeights& k, const std::string& field_prefix, RuleViolations* out) {
  for (int j = 0; j < kNumJoints; ++j) {
    if (!std::isfinite(k[j]) || k[j] <= 0.0 || k[j] > kMaxJointWeight) {
      out->push_back(
          {Describe(field_prefix, "[", j, "]"),
           Describe("must be finite, > 0 and at most ", kMaxJointWeight, ", got ", k[j])});
    }
  }
}

void ValidateWeights(const JointWeights& k, const std::string& field_prefix) {
  RuleViolations violations;
  CheckWeights(k, field_prefix, &violations);
  ThrowIfAny(std::move(violations));
}

}  // namespace grasp::core
