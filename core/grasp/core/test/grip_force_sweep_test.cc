#include "grasp/core/analysis/grip_force_sweep.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "grasp/core/grasp_error.h"
#include "grasp/core/statics/external_wrench.h"

namespace grasp::core {
namespace {

TEST(SweepGripForce, EachPredictionIsThePredictionAtThatGripForce) {
  GraspCondition condition;
  condition.weights = PresetWeights(WeightPreset::kHeuristic);
  condition.w_ext = GravityWrench(2.0);
  const std::vector<double> grips = {1.0, 5.0, 20.0};
  const std::vector<Prediction> sweep = SweepGripForce(condition, grips).value();
  ASSERT_EQ(sweep.size(), grips.size());
  for (size_t i = 0; i < grips.size(); ++i) {
    GraspCondition single = condition;
    single.grip_force_n = grips[i];
    const Prediction expected = PredictGrasp(single);
    EXPECT_EQ(sweep[i].solution.forces, expected.solution.forces) << grips[i];
    EXPECT_EQ(sweep[i].posture.q, expected.posture.q);
    EXPECT_NEAR(sweep[i].solution.grip_force_n, grips[i], 1e-9);
  }
}

TEST(SweepGripForce, BadGripForcesAreNamedByTheirIndex) {
  const GraspCondition condition;
  try {
    (void)SweepGripForce(condition, {2.0, -1.0});
    FAIL();
  } catch (const GraspError& e) {
    EXPECT_EQ(e.field(), "grip_forces_n[1]");
  }
  EXPECT_THROW((void)SweepGripForce(condition, {}), GraspError);
}

// The stop callback is polled before the posture and before every grip force's solve; once it says
// stop, nothing more is solved and the sweep returns nothing.
TEST(SweepGripForce, StopsWhenAsked) {
  GraspCondition condition;
  condition.w_ext = GravityWrench(2.0);
  const std::vector<double> grips = {1.0, 2.0, 3.0, 4.0, 5.0};
  int polls = 0;
  EXPECT_TRUE(SweepGripForce(condition, grips, [&] { return ++polls > 100; }).has_value());
  EXPECT_EQ(polls, 1 + static_cast<int>(grips.size()));
  for (int allowed : {0, 1, 3}) {
    polls = 0;
    EXPECT_FALSE(SweepGripForce(condition, grips, [&] { return ++polls > allowed; }).has_value())
        << allowed;
    EXPECT_EQ(polls, allowed + 1);  // not polled again once it said stop
  }
}

// A sweep of soft-finger solves (milliseconds each) stops within about one solve of being told to:
// the CPU a server spends after a call's deadline (issue 15 item 6: 2 s after a 50 ms deadline).
TEST(SweepGripForce, ASoftFingerSweepStopsWithinOneSolveOfTheStop) {
  using Clock = std::chrono::steady_clock;
  GraspCondition condition;
  condition.w_ext = GravityWrench(2.0, Vector3(0.004, -0.003, 0.01));
  for (Contact& c : condition.contacts) {
    c.model = ContactModel::kSoftFinger;
    c.torsional_friction_m = 0.005;
  }
  std::vector<double> grips;
  for (int i = 0; i < 1000; ++i) grips.push_back(1.0 + 0.01 * i);
  // One solve, timed (the first of the sweep).
  const auto one_start = Clock::now();
  ASSERT_TRUE(SweepGripForce(condition, {grips.front()}).has_value());
  const double one_s = std::chrono::duration<double>(Clock::now() - one_start).count();
  const auto start = Clock::now();
  const auto stop_at = start + std::chrono::milliseconds(50);
  EXPECT_FALSE(
      SweepGripForce(condition, grips, [&] { return Clock::now() >= stop_at; }).has_value());
  const double after_s = std::chrono::duration<double>(Clock::now() - stop_at).count();
  std::printf(
      "soft-finger sweep: one point %.1f ms (with the posture), stopped %.1f ms after the stop\n",
      1e3 * one_s, 1e3 * after_s);
  EXPECT_LT(after_s,
            2 * one_s + 0.05);  // the solve under way, and a generous margin for a loaded machine
}

}  // namespace
}  // namespace grasp::core
