#include "client/cpp/batch_chunks.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace grasp::client {
namespace {

// The same running mean and variance as the server's summary, so merged summaries are identical.
struct Accumulator {
  int n = 0;
  double mean = 0.0;
  double m2 = 0.0;
  void Add(double x) {
    ++n;
    const double delta = x - mean;
    mean += delta / n;
    m2 += delta * (x - mean);
  }
  void Fill(v1::AngleStatistics* out) const {
    out->set_count(n);
    out->set_mean_rad(n > 0 ? mean : 0.0);
    out->set_sd_rad(n > 1 ? std::sqrt(m2 / (n - 1)) : 0.0);
  }
};

}  // namespace

std::vector<v1::EvaluateConditionsRequest> SplitBatch(const v1::EvaluateConditionsRequest& request,
                                                      int chunk_size) {
  chunk_size = std::max(chunk_size, 1);
  std::vector<v1::EvaluateConditionsRequest> chunks;
  const int n = request.conditions_size();
  for (int start = 0; start < n || (n == 0 && chunks.empty()); start += chunk_size) {
    v1::EvaluateConditionsRequest& chunk = chunks.emplace_back();
    *chunk.mutable_options() = request.options();
    const int end = std::min(n, start + chunk_size);
    chunk.mutable_conditions()->Reserve(end - start);
    for (int i = start; i < end; ++i) *chunk.add_conditions() = request.conditions(i);
    if (n == 0) break;
  }
  return chunks;
}

v1::BatchSummary SummariseResults(const google::protobuf::RepeatedPtrField<v1::ConditionResult>& results) {
  std::array<Accumulator, 3> per_finger;
  Accumulator overall;
  int solved = 0, stable = 0, failed = 0;
  for (const v1::ConditionResult& r : results) {
    if (r.status().code() != 0) {
      ++failed;
      continue;
    }
    ++solved;
    if (r.prediction().stable()) ++stable;
    if (!r.has_angular_errors()) continue;
    const v1::AngularErrors& e = r.angular_errors();
    const bool has[3] = {e.has_thumb_rad(), e.has_index_rad(), e.has_middle_rad()};
    const double value[3] = {e.thumb_rad(), e.index_rad(), e.middle_rad()};
    for (int i = 0; i < 3; ++i) {
      if (!has[i]) continue;
      per_finger[i].Add(value[i]);
      overall.Add(value[i]);
    }
  }
  v1::BatchSummary summary;
  for (const Accumulator& a : per_finger) a.Fill(summary.add_per_finger());
  overall.Fill(summary.mutable_overall());
  summary.set_solved_count(solved);
  summary.set_stable_count(stable);
  summary.set_failed_count(failed);
  return summary;
}

v1::EvaluateConditionsResponse MergeResponses(const std::vector<v1::EvaluateConditionsResponse>& chunks) {
  v1::EvaluateConditionsResponse merged;
  int total = 0;
  for (const auto& c : chunks) total += c.results_size();
  merged.mutable_results()->Reserve(total);
  for (const auto& c : chunks) {
    for (const auto& r : c.results()) *merged.add_results() = r;
  }
  *merged.mutable_summary() = SummariseResults(merged.results());
  return merged;
}

}  // namespace grasp::client
