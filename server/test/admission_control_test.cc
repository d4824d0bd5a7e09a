#include "server/admission_control.h"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

namespace grasp::server {
namespace {

TEST(AdmissionControl, AdmitsUpToTheLimitAndGivesUnitsBackWithTheTicket) {
  AdmissionControl admission(10);
  auto a = admission.TryAdmit(6);
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(admission.in_flight(), 6);
  EXPECT_FALSE(admission.TryAdmit(5).has_value());  // 11 > 10
  EXPECT_EQ(admission.in_flight(), 6);              // a refusal takes nothing
  {
    auto b = admission.TryAdmit(4);
    ASSERT_TRUE(b.has_value());
    EXPECT_EQ(admission.in_flight(), 10);
    EXPECT_FALSE(admission.TryAdmit(1).has_value());
  }
  EXPECT_EQ(admission.in_flight(), 6);
  a.reset();
  EXPECT_EQ(admission.in_flight(), 0);
  EXPECT_FALSE(admission.TryAdmit(11).has_value());  // never fits
  EXPECT_TRUE(admission.TryAdmit(10).has_value());
}

TEST(AdmissionControl, MovedTicketsReleaseOnce) {
  AdmissionControl admission(3);
  auto a = admission.TryAdmit(2);
  ASSERT_TRUE(a.has_value());
  {
    AdmissionControl::Ticket moved(std::move(*a));
    a.reset();  // the moved-from ticket gives nothing back
    EXPECT_EQ(admission.in_flight(), 2);
  }
  EXPECT_EQ(admission.in_flight(), 0);
}

TEST(AdmissionControl, NeverOverTheLimitUnderContention) {
  AdmissionControl admission(7);
  std::atomic<long> worst{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < 20000; ++i) {
        if (auto ticket = admission.TryAdmit(1 + i % 3)) {
          const long now = admission.in_flight();
          long seen = worst.load();
          while (now > seen && !worst.compare_exchange_weak(seen, now)) {
          }
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  // (How much the threads overlap depends on the scheduler, so only the bound is checked.)
  EXPECT_LE(worst.load(), 7);
  EXPECT_EQ(admission.in_flight(), 0);
}

TEST(AdmissionControl, RejectsANonPositiveLimit) {
  EXPECT_THROW(AdmissionControl(0), std::invalid_argument);
}

}  // namespace
}  // namespace grasp::server
