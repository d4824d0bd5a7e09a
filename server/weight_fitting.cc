#include "server/weight_fitting.h"

#include <string>
#include <vector>

#include "grasp/core/experiment/experiment.h"
#include "grasp/core/experiment/subject_fits.h"
#include "grasp/core/experiment/weight_fit.h"
#include "grasp/core/grasp_error.h"
#include "server/field_violation.h"
#include "server/proto_conversion.h"
#include "server/request_validation.h"

namespace grasp::server {
namespace {

// The core's conditions and samples mirror the request's: item i is conditions[i], and the
// fields inside an item ("condition.contacts[0]", "observed") are named as in a BatchCondition.
core::GraspError WithRequestPath(const core::IndexedGraspError& e) {
  return core::GraspError(
      JoinFieldPath("conditions[" + std::to_string(e.index()) + "]", e.item_field()), e.rule());
}

core::WeightFitOptions FitOptionsOf(const v1::FitWeightsRequest& request) {
  core::WeightFitOptions fit;
  const v1::BatchOptions& options = request.options();
  if (options.has_weights()) fit.base = ToCoreWeights(options.weights(), {}).positive;
  if (request.free_joints_size() > 0) {
    fit.free.fill(false);
    for (int j : request.free_joints()) fit.free[j] = true;
  }
  for (int s = 0; s < request.extra_starts_size(); ++s) {
    core::WeightFitStart start;
    start.name = "extra[" + std::to_string(s) + "]";
    for (int j = 0; j < core::kNumJoints; ++j) start.weights[j] = request.extra_starts(s).values(j);
    fit.extra_starts.push_back(start);
  }
  fit.angle_mode = ExperimentOptionsOf(options).angle_mode;
  fit.max_evaluations_per_start = static_cast<int>(FitEvaluationsPerStart(request));
  if (request.stall_evaluations() > 0) fit.stall_evaluations = request.stall_evaluations();
  return fit;
}

}  // namespace

FitOutcome FitWeightsFromRequest(const v1::FitWeightsRequest& request, ThreadPool& pool,
                                 const std::function<bool()>& stop) {
  FitOutcome outcome;
  const ConditionDefaults defaults = DefaultsOf(request.options());
  std::vector<core::ExperimentCondition> conditions;
  conditions.reserve(request.conditions_size());
  for (const v1::BatchCondition& in : request.conditions())
    conditions.push_back(ToCore(in, defaults));
  const auto parallel_for = [&pool](int count, const std::function<void(int)>& body) {
    pool.ParallelFor(count, body, [] { return false; });
  };

  core::ExperimentOptions posing = ExperimentOptionsOf(request.options());
  posing.parallel_for = parallel_for;
  posing.should_stop = stop;
  core::WeightFitOptions fit = FitOptionsOf(request);
  fit.parallel_for = parallel_for;
  fit.should_stop = stop;
  core::WeightFitResult result;
  std::optional<std::vector<core::WeightFitSample>> samples;
  try {
    samples = core::MakeWeightFitSamples(conditions, posing);
    if (!samples) {
      outcome.stopped = true;
      return outcome;
    }
    result = core::FitWeights(*samples, fit);
  } catch (const core::IndexedGraspError& e) {
    throw WithRequestPath(e);
  }
  if (result.stopped) {
    outcome.stopped = true;
    return outcome;
  }
  std::vector<core::SubjectWeightFit> per_subject;
  if (request.per_subject()) {
    std::vector<std::string> subjects;
    for (const v1::BatchCondition& in : request.conditions()) subjects.push_back(in.subject());
    try {
      per_subject = core::FitWeightsPerSubject(*samples, subjects, fit);
    } catch (const core::IndexedGraspError& e) {
      throw WithRequestPath(e);
    }
    if (!per_subject.empty() && per_subject.back().fit.stopped) {
      outcome.stopped = true;
      return outcome;
    }
  }
  v1::FitWeightsResponse& r = outcome.response;
  ToProto(result.weights, r.mutable_weights());
  r.set_mean_error_rad(result.mean_error_rad);
  ToProto(result.summary, r.mutable_per_finger(), r.mutable_overall());
  r.set_evaluations(result.evaluations);
  r.set_best_run(result.best_run);
  for (const core::WeightFitRun& run : result.runs) {
    v1::WeightFitRun* out = r.add_runs();
    out->set_name(run.name);
    ToProto(run.initial, out->mutable_initial());
    ToProto(run.fitted, out->mutable_fitted());
    out->set_initial_mean_error_rad(run.initial_error_rad);
    out->set_final_mean_error_rad(run.final_error_rad);
    out->set_evaluations(run.evaluations);
    out->set_status(ToProto(run.status));
    out->set_derivative_free_search(run.derivative_free_search);
    out->set_stalled(run.stalled);
  }
  if (result.log_weight_standard_errors) {
    for (double se : *result.log_weight_standard_errors) r.add_log_weight_standard_errors(se);
  }
  for (const core::SubjectWeightFit& s : per_subject) {
    v1::SubjectWeightFit* out = r.add_per_subject();
    out->set_subject(s.subject);
    out->set_condition_count(s.conditions);
    ToProto(s.fit.weights, out->mutable_weights());
    out->set_mean_error_rad(s.fit.mean_error_rad);
    ToProto(s.fit.summary, out->mutable_per_finger(), out->mutable_overall());
    out->set_evaluations(s.fit.evaluations);
    if (s.fit.log_weight_standard_errors) {
      for (double se : *s.fit.log_weight_standard_errors) out->add_log_weight_standard_errors(se);
    }
  }
  return outcome;
}

}  // namespace grasp::server
