#include "grasp/core/analysis/angle_statistics.h"

#include <cmath>

#include "grasp/core/grasp_error.h"

namespace grasp::core {

AngleStatistics AngleStatistics::FromParts(int count, double mean_rad,
                                           double sum_squared_deviations_rad2) {
  if (count < 0) throw GraspError("count", Describe("must be >= 0, got ", count));
  AngleStatistics s;
  if (count == 0) return s;
  if (!std::isfinite(mean_rad))
    throw GraspError("mean_rad", Describe("must be finite, got ", mean_rad));
  if (!std::isfinite(sum_squared_deviations_rad2) || sum_squared_deviations_rad2 < 0.0) {
    throw GraspError("sum_squared_deviations_rad2",
                     Describe("must be finite and >= 0, got ", sum_squared_deviations_rad2));
  }
  if (count == 1 && sum_squared_deviations_rad2 != 0.0) {
    throw GraspError("sum_squared_deviations_rad2",
                     Describe("must be 0 for a single angle, got ", sum_squared_deviations_rad2));
  }
  s.count_ = count;
  s.mean_rad_ = mean_rad;
  s.m2_rad2_ = sum_squared_deviations_rad2;
  return s;
}

void AngleStatistics::Add(double angle_rad) {
  ++count_;
  const double delta = angle_rad - mean_rad_;
  mean_rad_ += delta / count_;
  m2_rad2_ += delta * (angle_rad - mean_rad_);
}

void AngleStatistics::Merge(const AngleStatistics& other) {
  if (other.count_ == 0) return;
  if (count_ == 0) {
    *this = other;
    return;
  }
  const double na = count_, nb = other.count_;
  const double n = na + nb;
  const double delta = other.mean_rad_ - mean_rad_;
  mean_rad_ += delta * nb / n;
  m2_rad2_ += other.m2_rad2_ + delta * delta * na * nb / n;
  count_ += other.count_;
}

std::optional<double> AngleStatistics::mean_rad() const {
  if (count_ == 0) return std::nullopt;
  return mean_rad_;
}

std::optional<double> AngleStatistics::sd_rad() const {
  if (count_ == 0) return std::nullopt;
  return count_ > 1 ? std::sqrt(m2_rad2_ / (count_ - 1)) : 0.0;
}

}  // namespace grasp::core
