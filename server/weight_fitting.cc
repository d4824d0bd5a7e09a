#include "server/weight_fitting.h"

#include <optional>
#include <string>
#include <vector>

#include "grasp/core/average_posture.h"
#include "grasp/core/grasp_error.h"
#include "grasp/core/weight_fit.h"
#include "server/field_violation.h"
#include "server/proto_conversion.h"
#include "server/request_validation.h"

namespace grasp::server {
namespace {

void Fill(const JointWeights& k, v1::CustomWeights* out) {
  out->mutable_values()->Assign(k.data(), k.data() + kNumJoints);
}

void Fill(const AngleStatistics& a, v1::AngleStatistics* out) {
  out->set_count(a.count);
  out->set_mean_rad(a.mean_rad);
  out->set_sd_rad(a.sd_rad);
}

std::string ConditionPath(int i, const std::string& field) {
  return JoinFieldPath("conditions[" + std::to_string(i) + "].condition", field);
}

}  // namespace

FitOutcome FitWeightsFromRequest(const v1::FitWeightsRequest& request, ThreadPool& pool,
                                 const std::function<bool()>& stop) {
  FitOutcome outcome;
  const v1::BatchOptions& options = request.options();
  const ConditionDefaults defaults = DefaultsOf(options);
  const int n = request.conditions_size();
  std::vector<WeightFitSample> samples(n);
  std::vector<GraspCondition> conditions(n);
  std::vector<bool> uses_average(n, false);
  const bool average_mode = options.posture_mode() == v1::POSTURE_MODE_AVERAGE;
  for (int i = 0; i < n; ++i) {
    const v1::BatchCondition& in = request.conditions(i);
    conditions[i] = ToCore(in.condition(), defaults);
    conditions[i].model = GraspModel::kMinimumTorque;
    conditions[i].weights_negative.reset();
    for (int f = 0; f < kNumFingers; ++f) samples[i].observed.segment<3>(3 * f) = ToCore(in.observed().forces_n(f));
    uses_average[i] = average_mode && !in.condition().has_full_hand();
  }
  const AveragePosture average = average_mode ? ComputeAveragePosture(conditions, uses_average) : AveragePosture{};

  // Postures: per condition in parallel; the first failure (in request order) is reported.
  std::vector<std::optional<GraspError>> failures(n);
  const int posed = pool.ParallelFor(
      n,
      [&](int i) {
        try {
          ValidateGraspCondition(conditions[i]);
          samples[i].condition = conditions[i];
          if (uses_average[i]) {
            if (!average.posture) throw GraspError("", average.error);
            samples[i].posture = *average.posture;
            samples[i].J = average.J;
          } else {
            samples[i].posture = PostureOf(conditions[i]);
            samples[i].J = ComputeHandJacobian(conditions[i].hand, samples[i].posture, conditions[i].contacts);
          }
        } catch (const GraspError& e) {
          failures[i] = e;
        }
      },
      stop);
  if (posed < n) {
    outcome.stopped = true;
    return outcome;
  }
  for (int i = 0; i < n; ++i) {
    if (failures[i]) throw GraspError(ConditionPath(i, failures[i]->field()), failures[i]->rule());
  }

  WeightFitOptions fit;
  if (options.has_weights()) fit.base = ToCoreWeights(options.weights(), {}).positive;
  if (request.free_joints_size() > 0) {
    fit.free.fill(false);
    for (int j : request.free_joints()) fit.free[j] = true;
  }
  for (int s = 0; s < request.extra_starts_size(); ++s) {
    WeightFitStart start;
    start.name = "extra[" + std::to_string(s) + "]";
    for (int j = 0; j < kNumJoints; ++j) start.weights[j] = request.extra_starts(s).values(j);
    fit.extra_starts.push_back(start);
  }
  fit.angle_mode = options.angle_mode() == v1::ANGLE_MODE_3D ? AngularErrorMode::k3d : AngularErrorMode::kInPlane;
  fit.max_evaluations_per_start =
      request.max_evaluations_per_start() > 0 ? request.max_evaluations_per_start() : kDefaultFitEvaluations;
  fit.parallel_for = [&pool](int count, const std::function<void(int)>& body) { pool.ParallelFor(count, body, [] { return false; }); };
  fit.should_stop = stop;

  WeightFitResult result;
  try {
    result = FitWeights(samples, fit);
  } catch (const GraspError& e) {
    // The core names samples[i]; the caller knows them as conditions[i].
    std::string field = e.field();
    if (field.rfind("samples[", 0) == 0) field.replace(0, 7, "conditions");
    throw GraspError(field, e.rule());
  }
  if (result.stopped) {
    outcome.stopped = true;
    return outcome;
  }
  v1::FitWeightsResponse& r = outcome.response;
  Fill(result.weights, r.mutable_weights());
  r.set_mean_error_rad(result.mean_error_rad);
  for (const AngleStatistics& a : result.summary.per_finger) Fill(a, r.add_per_finger());
  Fill(result.summary.overall, r.mutable_overall());
  r.set_evaluations(result.evaluations);
  r.set_best_run(result.best_run);
  for (const WeightFitRun& run : result.runs) {
    v1::WeightFitRun* out = r.add_runs();
    out->set_name(run.name);
    Fill(run.initial, out->mutable_initial());
    Fill(run.fitted, out->mutable_fitted());
    out->set_initial_mean_error_rad(run.initial_error_rad);
    out->set_final_mean_error_rad(run.final_error_rad);
    out->set_evaluations(run.evaluations);
    out->set_status(ToProto(run.status));
  }
  return outcome;
}

}  // namespace grasp::server
