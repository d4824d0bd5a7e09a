#pragma once
/// @file
/// The work queued for and running on the worker pool, in estimated CPU seconds, so that a call
/// that could not start soon is refused at once instead of waiting, possibly to its deadline,
/// behind long calls (two fits held both workers of a 2-core server for minutes while a
/// 100-condition batch waited). The conditions bound of AdmissionControl bounds memory; this
/// bounds the wait.

#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>

namespace grasp::server {

class PoolBacklog {
 public:
  using Clock = std::chrono::steady_clock;

  /// A call's place in the backlog: its estimate counts until it is destroyed; from Start() on,
  /// the time it has run is taken off its estimate. Move-only.
  class Ticket {
   public:
    Ticket(Ticket&& other) noexcept : owner_(other.owner_), id_(other.id_) {
      other.owner_ = nullptr;
    }
    Ticket& operator=(Ticket&&) = delete;
    Ticket(const Ticket&) = delete;
    ~Ticket();
    /// The call's work has begun on a worker.
    void Start();

   private:
    friend class PoolBacklog;
    Ticket(PoolBacklog* owner, std::uint64_t id) : owner_(owner), id_(id) {}
    PoolBacklog* owner_;
    std::uint64_t id_;
  };

  /// @param workers threads of the pool (>= 1): the backlog drains at this many CPU seconds per
  /// second.
  explicit PoolBacklog(int workers);

  /// Estimated seconds until a call entering now would start: the work ahead of it (what is
  /// queued, and what is left of what runs) divided by the workers.
  double WaitSeconds() const;

  /// A ticket for work of `estimated_s` CPU seconds when the wait ahead of it is at most
  /// `max_wait_s`, else nullopt; `wait_s` (may be null) gets the wait either way. Thread-safe.
  std::optional<Ticket> TryEnter(double estimated_s, double max_wait_s, double* wait_s);

 private:
  struct Entry {
    double estimated_s;
    std::optional<Clock::time_point> started;
  };
  double WaitSecondsLocked(Clock::time_point now) const;

  const int workers_;
  mutable std::mutex mutex_;
  std::map<std::uint64_t, Entry> entries_;
  std::uint64_t next_id_{0};
};

}  // namespace grasp::server
