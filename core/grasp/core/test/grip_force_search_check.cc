// The full check of the grip-force search (issue 14 item 3, issue 22 item 1), built optimised
// whatever the build type and run by the test command (ctest grip_force_search_full_check):
// seeded random conditions (random_grip_conditions.h), each CONVERGED, never costlier than a dense
// direction sample plus a compass-search refinement by more than 1e-9 relative, and, for hard
// fingers, the same forces to 1e-9 relative with K x 1e-3 and K x 1e6. The conditions are shared
// among `threads` workers. Usage: grasp_grip_force_search_check [hard_conditions=100000]
// [soft_conditions=1000] [threads=all]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "grasp/core/grasp_error.h"
#include "grasp/core/test/random_grip_conditions.h"

namespace grasp::core {
namespace {

std::mutex failures_mutex;
int failures = 0;

void Fail(const std::string& what) {
  const std::lock_guard lock(failures_mutex);
  if (++failures <= 20) std::fprintf(stderr, "FAIL %s\n", what.c_str());
}

// Runs check(0), ..., check(count - 1) on `threads` workers.
void RunOnWorkers(int count, int threads, void (*check)(unsigned)) {
  std::atomic<int> next{0};
  std::vector<std::thread> workers;
  for (int w = 0; w < threads; ++w) {
    workers.emplace_back([&] {
      for (int i = next++; i < count; i = next++) check(static_cast<unsigned>(i));
    });
  }
  for (std::thread& worker : workers) worker.join();
}

void CheckHard(unsigned seed) {
  const test::RandomGripCondition c = test::MakeRandomGripCondition(seed);
  const MinTorqueProblem p = test::HardProblem(c);
  const GripForceSolution s = SolveMinTorqueAtGripForce(p, c.grip_force_n);
  const std::string id = Describe("hard seed ", seed);
  if (s.report.status != SolverStatus::kConverged) Fail(id + ": " + s.report.message);
  const double cost = MinTorqueCost(p, s.y);
  const double dense = test::DenseHardMinimum(p, c.grip_force_n, 1000, seed);
  if (!(cost <= dense * (1.0 + 1e-9))) Fail(Describe(id, ": cost ", cost, " > dense ", dense));
  const ContactForces t = p.t_v + p.E * s.y;
  for (double scale : {1e-3, 1e6}) {
    const GripForceSolution scaled =
        SolveMinTorqueAtGripForce(test::HardProblem(c, scale), c.grip_force_n);
    if (scaled.report.status != SolverStatus::kConverged)
      Fail(Describe(id, " K x ", scale, ": ", scaled.report.message));
    const double difference = (p.t_v + p.E * scaled.y - t).norm() / t.norm();
    if (!(difference <= 1e-9))
      Fail(Describe(id, " K x ", scale, ": forces differ by ", difference, " relative"));
  }
}

void CheckSoft(unsigned seed) {
  const int soft = 1 + static_cast<int>(seed % 3);
  const test::RandomGripCondition c = test::MakeRandomGripCondition(1000000 + seed, soft);
  const SoftFingerProblem p = test::SoftProblem(c);
  const SoftFingerSolution s = SolveSoftFingerMinTorque(p, c.grip_force_n);
  const std::string id = Describe("soft seed ", seed, " (", soft, " soft)");
  if (s.report.status != SolverStatus::kConverged) Fail(id + ": " + s.report.message);
  const double cost = SoftFingerCost(p, s.z);
  const double dense = test::DenseSoftMinimum(p, c.grip_force_n, 2000 << soft, seed);
  if (!(cost <= dense * (1.0 + 1e-9)))
    Fail(Describe(id, ": cost ", cost, " > dense ", dense, ": ", s.report.message));
}

}  // namespace
}  // namespace grasp::core

int main(int argc, char** argv) {
  const int hard = argc > 1 ? std::atoi(argv[1]) : 100000;
  const int soft = argc > 2 ? std::atoi(argv[2]) : 1000;
  const int threads = argc > 3 ? std::atoi(argv[3])
                               : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const auto start = std::chrono::steady_clock::now();
  grasp::core::RunOnWorkers(hard, threads, grasp::core::CheckHard);
  const auto middle = std::chrono::steady_clock::now();
  grasp::core::RunOnWorkers(soft, threads, grasp::core::CheckSoft);
  const auto end = std::chrono::steady_clock::now();
  std::printf(
      "%d hard conditions in %.1f s, %d soft conditions in %.1f s (%d threads): %d failures\n",
      hard, std::chrono::duration<double>(middle - start).count(), soft,
      std::chrono::duration<double>(end - middle).count(), threads, grasp::core::failures);
  return grasp::core::failures == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
