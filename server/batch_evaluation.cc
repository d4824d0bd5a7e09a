#include "server/batch_evaluation.h"

#include <algorithm>
#include <string>
#include <unordered_map>
#include <vector>

#include "grasp/core/experiment/experiment.h"
#include "server/error_status.h"
#include "server/proto_conversion.h"
#include "server/request_validation.h"

namespace grasp::server {
namespace {

constexpr int kOk = 0;
constexpr int kCancelled = 1;
constexpr int kInvalidArgument = 3;
constexpr int kInternal = 13;

// A condition's status: its violations bounded as a call's are (error_status.h), so that one
// condition cannot make a response of megabytes.
void SetStatus(v1::ConditionStatus* status, int code, const std::string& message,
               const FieldViolations& violations = {}) {
  status->set_code(code);
  status->set_message(message);
  for (const FieldViolation& v : ListedViolations(violations)) {
    v1::FieldViolation* out = status->add_field_violations();
    out->set_field(v.field);
    out->set_description(v.description);
  }
}

std::string ConditionPath(int i) { return "conditions[" + std::to_string(i) + "]"; }

// One condition's outcome from the core into its result; `i` is its index in the request.
void FillResult(const core::ConditionOutcome& outcome, int i, OptionalPredictionFields fields,
                v1::ConditionResult* out) {
  if (outcome.prediction) {
    ToProto(*outcome.prediction, fields, out->mutable_prediction());
    if (outcome.angular_errors) ToProto(*outcome.angular_errors, out->mutable_angular_errors());
    SetStatus(out->mutable_status(), kOk, "");
    return;
  }
  const core::ConditionFailure& failure = *outcome.failure;
  switch (failure.kind) {
    case core::ConditionFailure::Kind::kInvalid: {
      FieldViolations v;
      for (const core::RuleViolation& r : failure.violations)
        v.push_back({JoinFieldPath(ConditionPath(i), r.field), r.rule});
      SetStatus(out->mutable_status(), kInvalidArgument, ViolationsMessage(v), v);
      return;
    }
    case core::ConditionFailure::Kind::kInternal:
      SetStatus(out->mutable_status(), kInternal, "internal error: " + failure.message);
      return;
    case core::ConditionFailure::Kind::kNotRun:
      SetStatus(out->mutable_status(), kCancelled,
                "not solved: the call was cancelled or its deadline expired");
      return;
  }
}

void FillSummary(const core::ExperimentSummary& in, int rejected, v1::BatchSummary* out) {
  ToProto(in.angular_errors, out->mutable_per_finger(), out->mutable_overall());
  out->set_solved_count(in.solved);
  out->set_stable_count(in.stable);
  out->set_failed_count(in.failed + rejected);
}

// Per subject, in the request's order of first appearance: the core's summary of the conditions
// it ran, the rejected ones counted as failed (a subject whose every condition was rejected too).
void FillSubjectSummaries(const v1::EvaluateConditionsRequest& request,
                          const std::vector<bool>& rejected,
                          const core::ExperimentResult& evaluated,
                          v1::EvaluateConditionsResponse* out) {
  std::vector<std::string> subject_of;
  subject_of.reserve(request.conditions_size());
  for (const v1::BatchCondition& c : request.conditions()) subject_of.push_back(c.subject());
  std::unordered_map<std::string, const core::ExperimentSummary*> core_of;
  for (const core::SubjectSummary& s : evaluated.per_subject) core_of[s.subject] = &s.summary;
  const core::ExperimentSummary none;
  for (const core::SubjectGroup& group : core::GroupBySubject(subject_of)) {
    const int rejected_here = static_cast<int>(std::count_if(
        group.members.begin(), group.members.end(), [&](int i) { return rejected[i]; }));
    v1::SubjectSummary* summary = out->add_per_subject();
    summary->set_subject(group.subject);
    const auto found = core_of.find(group.subject);
    FillSummary(found == core_of.end() ? none : *found->second, rejected_here,
                summary->mutable_summary());
  }
}

}  // namespace

BatchOutcome EvaluateBatch(const v1::EvaluateConditionsRequest& request, ThreadPool& pool,
                           const std::function<bool()>& stop) {
  BatchOutcome outcome;
  const int n = request.conditions_size();
  const v1::BatchOptions& options = request.options();
  const ConditionDefaults defaults = DefaultsOf(options);
  auto* results = outcome.response.mutable_results();
  results->Reserve(n);
  // The conditions that pass validation go to the core; `request_index` maps them back.
  std::vector<core::ExperimentCondition> experiment;
  std::vector<int> request_index;
  // Reserved: growing the vector copies every condition so far (2 KB each, their hands' vectors
  // included), which took 55 ms of a 10,000-condition batch against 4 ms reserved.
  experiment.reserve(n);
  request_index.reserve(n);
  std::vector<bool> rejected_condition(n, false);
  int rejected = 0;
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
      SetStatus(result->mutable_status(), kInvalidArgument, ViolationsMessage(violations),
                violations);
      ++rejected;
      rejected_condition[i] = true;
      continue;
    }
    experiment.push_back(ToCore(in, defaults));
    request_index.push_back(i);
  }

  core::ExperimentOptions run = ExperimentOptionsOf(options);
  run.parallel_for = [&pool, &stop](int count, const std::function<void(int)>& body) {
    pool.ParallelFor(count, body, stop);
  };
  run.should_stop = stop;
  const core::ExperimentResult evaluated = core::EvaluateExperiment(experiment, run);

  const OptionalPredictionFields fields{options.include_hand_jacobian(),
                                        options.include_joint_positions()};
  for (size_t k = 0; k < experiment.size(); ++k) {
    const int i = request_index[k];
    FillResult(evaluated.conditions[k], i, fields, results->Mutable(i));
  }
  outcome.stopped = evaluated.stopped;
  outcome.solved = evaluated.summary.solved;
  FillSummary(evaluated.summary, rejected, outcome.response.mutable_summary());
  FillSubjectSummaries(request, rejected_condition, evaluated, &outcome.response);
  return outcome;
}

}  // namespace grasp::server
