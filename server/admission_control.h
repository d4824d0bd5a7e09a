#pragma once
/// @file
/// A bound on the work a server holds: conditions admitted (being solved or waiting for a worker)
/// over all calls. A call that would go over the bound is refused at once, so overload shows as
/// fast RESOURCE_EXHAUSTED answers instead of a queue, and latency and memory stay bounded.

#include <atomic>
#include <optional>

namespace grasp::server {

class AdmissionControl {
 public:
  /// A claim on `conditions` units; gives them back when destroyed. Move-only.
  class Ticket {
   public:
    Ticket(Ticket&& other) noexcept : owner_(other.owner_), units_(other.units_) {
      other.owner_ = nullptr;
    }
    Ticket& operator=(Ticket&&) = delete;
    Ticket(const Ticket&) = delete;
    ~Ticket();

   private:
    friend class AdmissionControl;
    Ticket(AdmissionControl* owner, long units) : owner_(owner), units_(units) {}
    AdmissionControl* owner_;
    long units_;
  };

  /// @param limit conditions admitted at once, >= 1.
  /// @throws std::invalid_argument when limit < 1.
  explicit AdmissionControl(long limit);

  /// A ticket for `units` (>= 1) when they fit under the limit, else nullopt. Thread-safe.
  std::optional<Ticket> TryAdmit(long units);

  long limit() const { return limit_; }
  long in_flight() const { return in_flight_.load(std::memory_order_relaxed); }

 private:
  const long limit_;
  std::atomic<long> in_flight_{0};
};

}  // namespace grasp::server
