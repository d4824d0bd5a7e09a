// AngleStatistics as a mergeable value: a single pass against a two-pass reference in long
// double, and merges of random splits against a single pass over the whole.
#include "grasp/core/analysis/angle_statistics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "grasp/core/analysis/angular_error.h"
#include "grasp/core/grasp_error.h"

namespace grasp::core {
namespace {

AngleStatistics Of(const std::vector<double>& angles, size_t begin, size_t end) {
  AngleStatistics s;
  for (size_t i = begin; i < end; ++i) s.Add(angles[i]);
  return s;
}

void ExpectRelativelyNear(double actual, double expected, double relative) {
  EXPECT_LE(std::abs(actual - expected), relative * std::abs(expected))
      << actual << " vs " << expected;
}

std::vector<double> RandomAngles(std::mt19937& rng, int n) {
  // Angular errors cluster: a spread of a few degrees around a mean of tens of degrees.
  std::normal_distribution<double> angle(0.4, 0.05);
  std::vector<double> angles(n);
  for (double& a : angles) a = std::abs(angle(rng));
  return angles;
}

TEST(AngleStatistics, EmptyHasCountZeroAndNoMeanOrSd) {
  const AngleStatistics s;
  EXPECT_EQ(s.count(), 0);
  EXPECT_FALSE(s.mean_rad().has_value());
  EXPECT_FALSE(s.sd_rad().has_value());
  EXPECT_EQ(s.sum_squared_deviations_rad2(), 0.0);
  EXPECT_FALSE(AngleStatistics::FromParts(0, 5.0, 7.0).mean_rad().has_value());
}

TEST(AngleStatistics, OneAngleHasItsValueAsMeanAndSdZero) {
  AngleStatistics s;
  s.Add(0.25);
  EXPECT_EQ(s.count(), 1);
  EXPECT_EQ(*s.mean_rad(), 0.25);
  EXPECT_EQ(*s.sd_rad(), 0.0);
}

TEST(AngleStatistics, SinglePassMatchesATwoPassReference) {
  std::mt19937 rng(3);
  const std::vector<double> angles = RandomAngles(rng, 1001);
  long double sum = 0.0L;
  for (double a : angles) sum += a;
  const long double mean = sum / angles.size();
  long double m2 = 0.0L;
  for (double a : angles) m2 += (a - mean) * (a - mean);
  const AngleStatistics s = Of(angles, 0, angles.size());
  ExpectRelativelyNear(*s.mean_rad(), static_cast<double>(mean), 1e-14);
  ExpectRelativelyNear(s.sum_squared_deviations_rad2(), static_cast<double>(m2), 1e-12);
  ExpectRelativelyNear(*s.sd_rad(), std::sqrt(static_cast<double>(m2 / (angles.size() - 1))),
                       1e-12);
}

TEST(AngleStatistics, MergingRandomSplitsEqualsASinglePassToRounding) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = std::uniform_int_distribution<int>(0, 300)(rng);
    const std::vector<double> angles = RandomAngles(rng, n);
    const AngleStatistics whole = Of(angles, 0, angles.size());
    // Cut points anywhere, repeated cuts giving empty parts and single elements too.
    std::vector<size_t> cuts = {0, static_cast<size_t>(n)};
    const int parts = std::uniform_int_distribution<int>(1, 12)(rng);
    for (int p = 0; p < parts; ++p)
      cuts.push_back(std::uniform_int_distribution<size_t>(0, n)(rng));
    std::sort(cuts.begin(), cuts.end());
    AngleStatistics merged;
    for (size_t c = 0; c + 1 < cuts.size(); ++c) merged.Merge(Of(angles, cuts[c], cuts[c + 1]));
    ASSERT_EQ(merged.count(), whole.count());
    if (n == 0) {
      EXPECT_FALSE(merged.mean_rad().has_value());
      continue;
    }
    ExpectRelativelyNear(*merged.mean_rad(), *whole.mean_rad(), 1e-12);
    ExpectRelativelyNear(*merged.sd_rad(), *whole.sd_rad(), 1e-12);
    ExpectRelativelyNear(merged.sum_squared_deviations_rad2(), whole.sum_squared_deviations_rad2(),
                         1e-12);
  }
}

TEST(AngleStatistics, MergingAnEmptyPartChangesNothingBitForBit) {
  std::mt19937 rng(5);
  const std::vector<double> angles = RandomAngles(rng, 17);
  const AngleStatistics whole = Of(angles, 0, angles.size());
  AngleStatistics left = whole;
  left.Merge(AngleStatistics{});
  AngleStatistics right;
  right.Merge(whole);
  for (const AngleStatistics& s : {left, right}) {
    EXPECT_EQ(s.count(), whole.count());
    EXPECT_EQ(*s.mean_rad(), *whole.mean_rad());
    EXPECT_EQ(s.sum_squared_deviations_rad2(), whole.sum_squared_deviations_rad2());
  }
}

TEST(AngleStatistics, MergingSingleAnglesOneByOneEqualsAdding) {
  std::mt19937 rng(8);
  const std::vector<double> angles = RandomAngles(rng, 50);
  AngleStatistics merged;
  for (size_t i = 0; i < angles.size(); ++i) merged.Merge(Of(angles, i, i + 1));
  const AngleStatistics whole = Of(angles, 0, angles.size());
  EXPECT_EQ(merged.count(), 50);
  ExpectRelativelyNear(*merged.mean_rad(), *whole.mean_rad(), 1e-12);
  ExpectRelativelyNear(*merged.sd_rad(), *whole.sd_rad(), 1e-12);
}

TEST(AngleStatistics, FromPartsRoundTripsAndRejectsImpossibleParts) {
  std::mt19937 rng(2);
  const std::vector<double> angles = RandomAngles(rng, 9);
  const AngleStatistics s = Of(angles, 0, angles.size());
  const AngleStatistics back =
      AngleStatistics::FromParts(s.count(), *s.mean_rad(), s.sum_squared_deviations_rad2());
  EXPECT_EQ(*back.mean_rad(), *s.mean_rad());
  EXPECT_EQ(*back.sd_rad(), *s.sd_rad());
  EXPECT_THROW(AngleStatistics::FromParts(-1, 0.0, 0.0), GraspError);
  EXPECT_THROW(AngleStatistics::FromParts(3, NAN, 0.0), GraspError);
  EXPECT_THROW(AngleStatistics::FromParts(3, 0.1, -1e-3), GraspError);
  EXPECT_THROW(AngleStatistics::FromParts(1, 0.1, 1e-3), GraspError);
}

TEST(AngularErrorSummary, MergesPerFingerAndPooled) {
  const std::vector<FingerAngularErrors> errors = {{0.1, 0.2, std::nullopt},
                                                   {0.3, 0.4, 0.5},
                                                   {0.5, std::nullopt, 0.7},
                                                   {std::nullopt, 0.9, 0.2}};
  const AngularErrorSummary whole = SummariseAngularErrors(errors);
  AngularErrorSummary merged = SummariseAngularErrors({errors[0]});
  merged.Merge(SummariseAngularErrors({errors[1], errors[2]}));
  merged.Merge(SummariseAngularErrors({}));
  merged.Merge(SummariseAngularErrors({errors[3]}));
  for (int f = 0; f < kNumFingers; ++f) {
    EXPECT_EQ(merged.per_finger[f].count(), whole.per_finger[f].count());
    ExpectRelativelyNear(*merged.per_finger[f].mean_rad(), *whole.per_finger[f].mean_rad(), 1e-12);
    ExpectRelativelyNear(*merged.per_finger[f].sd_rad(), *whole.per_finger[f].sd_rad(), 1e-12);
  }
  EXPECT_EQ(merged.overall.count(), 9);
  ExpectRelativelyNear(*merged.overall.sd_rad(), *whole.overall.sd_rad(), 1e-12);
}

}  // namespace
}  // namespace grasp::core
