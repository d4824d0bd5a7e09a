// Solves the bundled example grasp with the default hand and prints what a user wants to see.
//   grasp-solve-example [--gravity] [--grip-force N] [--weights kb|kh]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <numbers>
#include <string>

#include "grasp/core/models/predict_grasp.h"
#include "grasp/core/statics/external_wrench.h"

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

void Print(const grasp::core::GraspCondition& condition, const grasp::core::Prediction& p) {
  const grasp::core::GraspSolution& s = p.solution;
  std::printf("%-7s %27s %9s %9s %9s %5s %5s\n", "finger", "force (N, in O)", "|F| N", "normal N",
              "margin N", "push", "cone");
  for (grasp::core::Finger f : grasp::core::kAllFingers) {
    const int i = grasp::core::FingerIndex(f);
    const grasp::core::Vector3 F = grasp::core::FingerForce(s.forces, f);
    const auto& c = s.constraints[i];
    std::printf("%-7s (%7.3f, %7.3f, %7.3f) %9.3f %9.3f %9.3f %5s %5s\n",
                std::string(grasp::core::FingerName(f)).c_str(), F.x(), F.y(), F.z(), F.norm(),
                c.normal_force_n, c.friction_margin_n, c.unilateral_holds ? "yes" : "NO",
                c.friction_holds ? "yes" : "NO");
  }
  if (s.focus.defined) {
    std::printf("force focus: (%.1f, %.1f, %.1f) mm in O, residual %.2g mm\n",
                1e3 * s.focus.p_OF.x(), 1e3 * s.focus.p_OF.y(), 1e3 * s.focus.p_OF.z(),
                1e3 * s.focus.residual_m);
  } else {
    std::printf("force focus: undefined (parallel or missing force lines)\n");
  }
  std::printf("grip force: %.4f N   cost ||K tau||: %.6f N m   stable: %s   solver: %s\n",
              s.grip_force_n, s.cost, s.stable ? "yes" : "no",
              std::string(grasp::core::SolverStatusName(s.status)).c_str());
  std::printf("joint torques (N m) and angles (deg), joints 1..4:\n");
  for (grasp::core::Finger f : grasp::core::kAllFingers) {
    const int i = grasp::core::FingerIndex(f);
    std::printf("  %-7s tau", std::string(grasp::core::FingerName(f)).c_str());
    for (int j = 0; j < 4; ++j) std::printf(" %8.4f", s.joint_torques[4 * i + j]);
    std::printf("   q");
    for (int j = 0; j < 4; ++j) std::printf(" %7.2f", kRadToDeg * p.posture.q[4 * i + j]);
    std::printf("\n");
  }
  (void)condition;
}

}  // namespace

int main(int argc, char** argv) {
  grasp::core::GraspCondition condition;  // the example contacts, default hand and palm pose, Kb
  bool gravity = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--gravity") {
      gravity = true;
    } else if (arg == "--grip-force" && i + 1 < argc) {
      condition.grip_force_n = std::atof(argv[++i]);
    } else if (arg == "--weights" && i + 1 < argc) {
      const std::string w = argv[++i];
      condition.weights =
          grasp::core::PresetWeights(w == "kh" ? grasp::core::WeightPreset::kHeuristic
                                               : grasp::core::WeightPreset::kBiomechanical);
    } else {
      std::fprintf(stderr, "usage: %s [--gravity] [--grip-force N] [--weights kb|kh]\n", argv[0]);
      return 2;
    }
  }
  if (gravity) condition.w_ext = grasp::core::GravityWrench(grasp::core::DefaultObjectWeight());
  try {
    std::printf(
        "example grasp: %s, %s weights, grip force %s\n",
        gravity ? "gravity on (2 N object)" : "no gravity",
        condition.weights == grasp::core::PresetWeights(grasp::core::WeightPreset::kHeuristic)
            ? "Kh"
            : "Kb",
        condition.grip_force_n ? (std::to_string(*condition.grip_force_n) + " N").c_str() : "free");
    Print(condition, grasp::core::PredictGrasp(condition));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
