#include "server/pool_backlog.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace grasp::server {

PoolBacklog::PoolBacklog(int workers) : workers_(workers) {
  if (workers < 1)
    throw std::invalid_argument("PoolBacklog: workers must be >= 1, got " +
                                std::to_string(workers));
}

PoolBacklog::Ticket::~Ticket() {
  if (owner_ == nullptr) return;
  std::lock_guard lock(owner_->mutex_);
  owner_->entries_.erase(id_);
}

void PoolBacklog::Ticket::Start() {
  if (owner_ == nullptr) return;
  std::lock_guard lock(owner_->mutex_);
  auto found = owner_->entries_.find(id_);
  if (found != owner_->entries_.end() && !found->second.started)
    found->second.started = Clock::now();
}

double PoolBacklog::WaitSecondsLocked(Clock::time_point now) const {
  double ahead_s = 0.0;
  for (const auto& [id, entry] : entries_) {
    // A running call uses at least one worker; what is left of it is what its estimate has not
    // yet run (never below zero: a call slower than its estimate counts as about to end).
    const double ran_s =
        entry.started ? std::chrono::duration<double>(now - *entry.started).count() : 0.0;
    ahead_s += std::max(0.0, entry.estimated_s - ran_s);
  }
  return ahead_s / workers_;
}

double PoolBacklog::WaitSeconds() const {
  std::lock_guard lock(mutex_);
  return WaitSecondsLocked(Clock::now());
}

std::optional<PoolBacklog::Ticket> PoolBacklog::TryEnter(double estimated_s, double max_wait_s,
                                                         double* wait_s) {
  std::lock_guard lock(mutex_);
  const double wait = WaitSecondsLocked(Clock::now());
  if (wait_s != nullptr) *wait_s = wait;
  if (wait > max_wait_s) return std::nullopt;
  const std::uint64_t id = next_id_++;
  entries_.emplace(id, Entry{std::max(0.0, estimated_s), std::nullopt});
  return Ticket(this, id);
}

}  // namespace grasp::server
