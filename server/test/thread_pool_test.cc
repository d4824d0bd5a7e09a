#include "server/thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <vector>

namespace grasp::server {
namespace {

TEST(ThreadPool, ParallelForRunsEveryIndexOnce) {
  ThreadPool pool(3);
  std::vector<std::atomic<int>> hits(1000);
  const int ran = pool.ParallelFor(
      1000, [&](int i) { hits[i].fetch_add(1); }, [] { return false; });
  EXPECT_EQ(ran, 1000);
  for (const auto& h : hits) EXPECT_EQ(h.load(), 1);
}

TEST(ThreadPool, ParallelLoopsInsidePoolTasksDoNotDeadlock) {
  ThreadPool pool(2);
  std::atomic<int> total{0};
  std::atomic<int> finished{0};
  for (int t = 0; t < 4; ++t) {
    pool.Submit([&] {
      pool.ParallelFor(
          100, [&](int) { total.fetch_add(1); }, [] { return false; });
      finished.fetch_add(1);
    });
  }
  while (finished.load() < 4) std::this_thread::yield();
  EXPECT_EQ(total.load(), 400);
}

TEST(ThreadPool, StopSkipsTheRemainingItems) {
  ThreadPool pool(2);
  std::atomic<int> count{0};
  const int ran = pool.ParallelFor(
      10000, [&](int) { count.fetch_add(1); }, [&] { return count.load() >= 50; });
  EXPECT_GE(ran, 50);
  EXPECT_LT(ran, 10000);
  EXPECT_EQ(ran, count.load());
}

}  // namespace
}  // namespace grasp::server
