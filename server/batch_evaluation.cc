#include "server/batch_evaluation.h"

#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "grasp/core/angular_error.h"
#include "grasp/core/average_posture.h"
#include "grasp/core/contact_plane.h"
#include "grasp/core/external_wrench.h"
#include "grasp/core/grasp_error.h"
#include "grasp/core/predict_grasp.h"
#include "server/proto_conversion.h"
#include "server/request_validation.h"

namespace grasp::server {
namespace {

constexpr int kOk = 0;
constexpr int kCancelled = 1;
constexpr int kInvalidArgument = 3;
constexpr int kInternal = 13;

void SetStatus(v1::ConditionStatus* status, int code, const std::string& message,
               const FieldViolations& violations = {}) {
  status->set_code(code);
  status->set_message(message);
  for (const FieldViolation& v : violations) {
    v1::FieldViolation* out = status->add_field_violations();
    out->set_field(v.field);
    out->set_description(v.description);
  }
}


void FillAngularErrors(const v1::ObservedForces& observed, const GraspCondition& condition,
                       const Prediction& prediction, AngularErrorMode mode,
                       v1::AngularErrors* out) {
  ContactForces t;
  for (int i = 0; i < kNumFingers; ++i) t.segment<3>(3 * i) = ToCore(observed.forces_n(i));
  const FingerAngularErrors errors = ComputeAngularErrors(
      ComputeContactPlane(condition.contacts), t, prediction.solution.forces, mode);
  if (errors[0]) out->set_thumb_rad(*errors[0]);
  if (errors[1]) out->set_index_rad(*errors[1]);
  if (errors[2]) out->set_middle_rad(*errors[2]);
}

void Summarise(BatchOutcome* outcome) {
  std::vector<FingerAngularErrors> errors;
  v1::BatchSummary* summary = outcome->response.mutable_summary();
  int stable = 0, failed = 0;
  for (const v1::ConditionResult& r : outcome->response.results()) {
    if (r.status().code() != kOk) {
      ++failed;
      continue;
    }
    if (r.prediction().stable()) ++stable;
    if (r.has_angular_errors()) {
      const v1::AngularErrors& e = r.angular_errors();
      errors.push_back({e.has_thumb_rad() ? std::optional(e.thumb_rad()) : std::nullopt,
                        e.has_index_rad() ? std::optional(e.index_rad()) : std::nullopt,
                        e.has_middle_rad() ? std::optional(e.middle_rad()) : std::nullopt});
    }
  }
  const AngularErrorSummary s = SummariseAngularErrors(errors);
  auto fill = [](const AngleStatistics& a, v1::AngleStatistics* out) {
    out->set_count(a.count);
    out->set_mean_rad(a.mean_rad);
    out->set_sd_rad(a.sd_rad);
  };
  for (const AngleStatistics& a : s.per_finger) fill(a, summary->add_per_finger());
  fill(s.overall, summary->mutable_overall());
  summary->set_solved_count(outcome->solved);
  summary->set_stable_count(stable);
  summary->set_failed_count(failed);
}

}  // namespace

BatchOutcome EvaluateBatch(const v1::EvaluateConditionsRequest& request, ThreadPool& pool,
                           const std::function<bool()>& stop) {
  BatchOutcome outcome;
  const int n = request.conditions_size();
  const v1::BatchOptions& options = request.options();
  const ConditionDefaults defaults = DefaultsOf(options);
  const AngularErrorMode mode = options.angle_mode() == v1::ANGLE_MODE_3D ? AngularErrorMode::k3d
                                                                          : AngularErrorMode::kInPlane;
  auto* results = outcome.response.mutable_results();
  results->Reserve(n);
  std::vector<GraspCondition> conditions(n);
  std::vector<bool> valid(n, false), uses_average(n, false);
  const bool average_mode = options.posture_mode() == v1::POSTURE_MODE_AVERAGE;
  for (int i = 0; i < n; ++i) {
    // Checking and converting 10,000 conditions takes tens of ms: stop here too when asked.
    if (i % 256 == 255 && stop && stop()) {
      outcome.stopped = true;
      return outcome;
    }
    const v1::BatchCondition& in = request.conditions(i);
    v1::ConditionResult* result = results->Add();
    result->set_id(in.id());
    const FieldViolations violations = ValidateBatchCondition(in, i);
    if (!violations.empty()) {
      SetStatus(result->mutable_status(), kInvalidArgument, SummariseViolations(violations), violations);
      continue;
    }
    conditions[i] = ToCore(in.condition(), defaults);
    valid[i] = true;
    uses_average[i] = average_mode && !in.condition().has_full_hand();
  }
  const AveragePosture average =
      average_mode ? ComputeAveragePosture(conditions, uses_average) : AveragePosture{};

  std::vector<int> todo;
  for (int i = 0; i < n; ++i) {
    if (valid[i]) todo.push_back(i);
  }
  std::atomic<int> solved{0};
  pool.ParallelFor(
      static_cast<int>(todo.size()),
      [&](int k) {
        const int i = todo[k];
        v1::ConditionResult* result = results->Mutable(i);
        const GraspCondition& condition = conditions[i];
        const std::string prefix = "conditions[" + std::to_string(i) + "].condition";
        try {
          Prediction prediction;
          if (uses_average[i]) {
            if (!average.posture) throw GraspError("", average.error);
            prediction = PredictGraspWithJacobian(condition, *average.posture, average.J);
          } else {
            prediction = PredictGrasp(condition);
          }
          ToProto(prediction, options.include_hand_jacobian(), result->mutable_prediction());
          if (request.conditions(i).has_observed()) {
            FillAngularErrors(request.conditions(i).observed(), condition, prediction, mode,
                              result->mutable_angular_errors());
          }
          SetStatus(result->mutable_status(), kOk, "");
          solved.fetch_add(1, std::memory_order_relaxed);
        } catch (const GraspError& e) {
          const FieldViolations v = {{JoinFieldPath(prefix, e.field()), e.rule()}};
          SetStatus(result->mutable_status(), kInvalidArgument, SummariseViolations(v), v);
        } catch (const std::exception& e) {
          SetStatus(result->mutable_status(), kInternal, std::string("internal error: ") + e.what());
        }
      },
      stop);
  outcome.solved = solved.load();
  for (int i : todo) {
    v1::ConditionResult* result = results->Mutable(i);
    if (!result->has_status()) {
      outcome.stopped = true;
      SetStatus(result->mutable_status(), kCancelled, "not solved: the call was cancelled or its deadline expired");
    }
  }
  Summarise(&outcome);
  return outcome;
}

}  // namespace grasp::server
