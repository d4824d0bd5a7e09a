#pragma once
/// @file
/// Summary statistics of a set of angles as a value that merges: count, mean and the sum of
/// squared deviations from the mean (M2). Two summaries of disjoint sets merge into the summary of
/// their union with the parallel formula of Chan, Golub and LeVeque (1979), so that a batch
/// evaluated in chunks is summarised from the chunks' summaries, not from their elements.

#include <optional>

namespace grasp::core {

class AngleStatistics {
 public:
  /// The summary of no angle.
  AngleStatistics() = default;

  /// A summary from its parts (as a wire message carries them).
  /// @param count number of angles, >= 0.
  /// @param mean_rad their mean, rad; finite (ignored when count is 0).
  /// @param sum_squared_deviations_rad2 M2 = sum (x - mean)^2, rad^2; finite, >= 0 (ignored when
  ///        count is 0; must be 0 when count is 1).
  /// @throws GraspError naming the part and its value otherwise.
  static AngleStatistics FromParts(int count, double mean_rad, double sum_squared_deviations_rad2);

  /// Adds one angle (rad) with Welford's update.
  void Add(double angle_rad);

  /// Adds every angle of `other`, a summary of a disjoint set (Chan et al.: with n = na + nb and
  /// d = mean_b - mean_a, mean = mean_a + d nb / n, M2 = M2_a + M2_b + d^2 na nb / n). Merging
  /// an empty summary changes nothing, bit for bit. In floating point the result equals a single
  /// pass over the union to rounding (about 1e-15 relative for well-scaled angles), not bit for
  /// bit.
  void Merge(const AngleStatistics& other);

  /// Number of angles.
  int count() const { return count_; }
  /// The mean, rad; unset for count 0.
  std::optional<double> mean_rad() const;
  /// The sample standard deviation (n - 1 in the denominator), rad: 0 for count 1, unset for 0.
  std::optional<double> sd_rad() const;
  /// M2 = sum over the angles of (x - mean)^2, rad^2; 0 for count 0 and 1.
  double sum_squared_deviations_rad2() const { return m2_rad2_; }

 private:
  int count_{0};
  double mean_rad_{0.0};
  double m2_rad2_{0.0};
};

}  // namespace grasp::core
