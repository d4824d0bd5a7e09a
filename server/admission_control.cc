#include "server/admission_control.h"

#include <stdexcept>
#include <string>

namespace grasp::server {

AdmissionControl::Ticket::~Ticket() {
  if (owner_ != nullptr) owner_->in_flight_.fetch_sub(units_, std::memory_order_relaxed);
}

AdmissionControl::AdmissionControl(long limit) : limit_(limit) {
  if (limit < 1)
    throw std::invalid_argument("AdmissionControl: limit must be >= 1, got " +
                                std::to_string(limit));
}

std::optional<AdmissionControl::Ticket> AdmissionControl::TryAdmit(long units) {
  if (units < 1) units = 1;
  long current = in_flight_.load(std::memory_order_relaxed);
  do {
    if (current + units > limit_) return std::nullopt;
  } while (!in_flight_.compare_exchange_weak(current, current + units, std::memory_order_relaxed));
  return Ticket(this, units);
}

}  // namespace grasp::server
