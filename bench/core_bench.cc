// Benchmarks of the solver core (Google Benchmark). Run by scripts/bench; see docs/performance.md.
#include <benchmark/benchmark.h>

#include <vector>

#include "grasp/core/analysis/valid_focus_map.h"
#include "grasp/core/hand/default_hand.h"
#include "grasp/core/hand/inverse_kinematics.h"
#include "grasp/core/models/min_torque.h"
#include "grasp/core/models/predict_grasp.h"
#include "grasp/core/statics/external_wrench.h"
#include "grasp/core/statics/grasp_matrix.h"

namespace grasp {
namespace {

struct Example {
  core::TripodContacts contacts = core::ExampleContacts();
  core::HandModel hand = core::DefaultHandModel();
  core::HandPosture posture = core::SolveHandInverseKinematics(
      hand, core::DefaultPalmPose(), contacts, core::DefaultThumbIpAngle());
  core::HandJacobian J = core::ComputeHandJacobian(hand, posture, contacts);
};

const Example& TheExample() {
  static const Example example;
  return example;
}

core::MinTorqueProblem Problem(const core::Wrench& w) {
  const Example& e = TheExample();
  return core::MakeMinTorqueProblem(e.contacts, e.J,
                                    core::PresetWeights(core::WeightPreset::kHeuristic), w);
}

void BM_GraspMatrixAndBasis(benchmark::State& state) {
  const core::TripodContacts contacts = core::ExampleContacts();
  for (auto _ : state) {
    benchmark::DoNotOptimize(core::ComputeGraspMatrix(contacts));
    benchmark::DoNotOptimize(core::ComputeInternalForceBasis(contacts));
  }
}
BENCHMARK(BM_GraspMatrixAndBasis);

void BM_ForwardKinematicsAndJacobian(benchmark::State& state) {
  const Example& e = TheExample();
  for (auto _ : state)
    benchmark::DoNotOptimize(core::ComputeHandJacobian(e.hand, e.posture, e.contacts));
}
BENCHMARK(BM_ForwardKinematicsAndJacobian);

void BM_InverseKinematics(benchmark::State& state) {
  const Example& e = TheExample();
  for (auto _ : state) {
    benchmark::DoNotOptimize(core::SolveHandInverseKinematics(
        e.hand, core::DefaultPalmPose(), e.contacts, core::DefaultThumbIpAngle()));
  }
}
BENCHMARK(BM_InverseKinematics);

void BM_UnconstrainedSolve(benchmark::State& state) {
  const core::MinTorqueProblem p = Problem(core::GravityWrench(2.0));
  for (auto _ : state) benchmark::DoNotOptimize(core::SolveMinTorqueUnconstrained(p));
}
BENCHMARK(BM_UnconstrainedSolve);

void BM_ConstrainedSolve(benchmark::State& state) {
  const core::MinTorqueProblem p =
      Problem(state.range(0) ? core::GravityWrench(2.0) : core::Wrench::Zero());
  for (auto _ : state) benchmark::DoNotOptimize(core::SolveMinTorqueAtGripForce(p, 5.0));
}
BENCHMARK(BM_ConstrainedSolve)->ArgName("gravity")->Arg(0)->Arg(1);

void BM_WholeCondition(benchmark::State& state) {
  // As the server solves it: validation, inverse kinematics, J, the solve, the report.
  core::GraspCondition c;
  c.weights = core::PresetWeights(core::WeightPreset::kHeuristic);
  if (state.range(0)) c.grip_force_n = 5.0;
  for (auto _ : state) benchmark::DoNotOptimize(core::PredictGrasp(c));
}
BENCHMARK(BM_WholeCondition)->ArgName("grip_constrained")->Arg(0)->Arg(1);

void BM_SoftFingers(benchmark::State& state) {
  // The whole condition (Kh, gravity, grip 5 N) with the first range(0) contacts soft fingers.
  core::GraspCondition c;
  c.weights = core::PresetWeights(core::WeightPreset::kHeuristic);
  c.w_ext = core::GravityWrench(2.0);
  c.grip_force_n = 5.0;
  for (int i = 0; i < state.range(0); ++i) {
    c.contacts[i].model = core::ContactModel::kSoftFinger;
    c.contacts[i].torsional_friction_m = 0.004;
  }
  for (auto _ : state) benchmark::DoNotOptimize(core::PredictGrasp(c));
}
BENCHMARK(BM_SoftFingers)->ArgName("soft_contacts")->Arg(0)->Arg(1)->Arg(2)->Arg(3);

void BM_StabilityModels(benchmark::State& state) {
  // The whole condition (Kh, gravity, grip 5 N): 0 stable minimum torque at a 0.2 rad margin (the
  // constraint active), 1 the trade-off at 0.05 N m/rad.
  core::GraspCondition c;
  c.weights = core::PresetWeights(core::WeightPreset::kHeuristic);
  c.w_ext = core::GravityWrench(2.0);
  c.grip_force_n = 5.0;
  c.model = state.range(0) == 0 ? core::GraspModel::kStableMinTorque
                                : core::GraspModel::kTorqueStabilityTradeoff;
  c.stability.margin_rad = 0.2;
  c.stability.weight_nm_per_rad = 0.05;
  for (auto _ : state) benchmark::DoNotOptimize(core::PredictGrasp(c));
}
BENCHMARK(BM_StabilityModels)->ArgName("tradeoff")->Arg(0)->Arg(1);

void BM_ValidFocusMap100x100(benchmark::State& state) {
  const core::TripodContacts contacts = core::ExampleContacts();
  core::FocusGrid grid;  // 100 x 100
  for (auto _ : state) benchmark::DoNotOptimize(core::ComputeValidFocusMap(contacts, grid));
}
BENCHMARK(BM_ValidFocusMap100x100);

void BM_BaselineConditions(benchmark::State& state) {
  // The conditions of bench/make_batch.py 200 and bench/scipy_baseline.py, solved as the baseline
  // solves them: the posture known, J built, the grip-force-constrained minimum (Kh, 5 N) found and
  // reported. Time per condition.
  std::vector<core::GraspCondition> conditions(200);
  std::vector<core::HandPosture> postures;
  for (int i = 0; i < 200; ++i) {
    core::GraspCondition& c = conditions[i];
    c.contacts[0].p_OC.x() = -0.01 + 0.02 * i / 199.0;
    c.weights = core::PresetWeights(core::WeightPreset::kHeuristic);
    c.grip_force_n = 5.0;
    postures.push_back(
        core::SolveHandInverseKinematics(c.hand, c.X_OP, c.contacts, c.thumb_ip_rad));
  }
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(core::PredictGraspAtPosture(conditions[i], postures[i]));
    i = (i + 1) % conditions.size();
  }
}
BENCHMARK(BM_BaselineConditions);

}  // namespace
}  // namespace grasp

BENCHMARK_MAIN();
