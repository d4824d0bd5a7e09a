#include "server/pool_backlog.h"

#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <thread>

namespace grasp::server {
namespace {

TEST(PoolBacklog, TheWaitIsTheWorkAheadOverTheWorkers) {
  PoolBacklog backlog(2);
  EXPECT_EQ(backlog.WaitSeconds(), 0.0);
  double wait = -1;
  std::optional<PoolBacklog::Ticket> fit = backlog.TryEnter(100.0, 2.0, &wait);
  ASSERT_TRUE(fit.has_value()) << "an idle pool takes any call, however long";
  EXPECT_EQ(wait, 0.0);
  EXPECT_NEAR(backlog.WaitSeconds(), 50.0, 1e-9);
  // A second long call would wait 50 s: refused, and told how long.
  EXPECT_FALSE(backlog.TryEnter(100.0, 2.0, &wait).has_value());
  EXPECT_NEAR(wait, 50.0, 1e-9);
  // A call may wait longer when allowed to.
  std::optional<PoolBacklog::Ticket> patient = backlog.TryEnter(1.0, 60.0, &wait);
  ASSERT_TRUE(patient.has_value());
  EXPECT_NEAR(backlog.WaitSeconds(), 50.5, 1e-9);
  patient.reset();
  fit.reset();
  EXPECT_EQ(backlog.WaitSeconds(), 0.0) << "a finished call leaves nothing behind";
}

TEST(PoolBacklog, TimeRunTakesOffTheEstimateButNeverBelowZero) {
  PoolBacklog backlog(1);
  std::optional<PoolBacklog::Ticket> running = backlog.TryEnter(0.2, 1.0, nullptr);
  ASSERT_TRUE(running.has_value());
  std::optional<PoolBacklog::Ticket> queued = backlog.TryEnter(0.3, 1.0, nullptr);
  ASSERT_TRUE(queued.has_value());
  running->Start();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const double wait = backlog.WaitSeconds();
  EXPECT_LT(wait, 0.41);
  EXPECT_GE(wait, 0.3) << "the queued call has not started: all of its estimate is ahead";
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  EXPECT_NEAR(backlog.WaitSeconds(), 0.3, 1e-9)
      << "a call past its estimate counts as about to end";
}

TEST(PoolBacklog, RefusesAPoolWithoutWorkers) {
  EXPECT_THROW(PoolBacklog(0), std::invalid_argument);
}

}  // namespace
}  // namespace grasp::server
