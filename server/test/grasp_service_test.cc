// The service in process, through a real channel: each RPC and each error path.
#include <google/protobuf/util/message_differencer.h>
#include <grpcpp/generic/generic_stub.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <future>
#include <limits>
#include <numbers>
#include <thread>

#include "grasp/core/models/predict_grasp.h"
#include "server/error_status.h"
#include "server/proto_conversion.h"
#include "server/server_config.h"
#include "tests/support/example_requests.h"
#include "tests/support/in_process_server.h"

namespace grasp::server {
namespace {

using google::protobuf::util::MessageDifferencer;

grpc::Status Predict(test::InProcessServer& server, const v1::PredictGraspRequest& request,
                     v1::PredictGraspResponse* response) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  return server.stub().PredictGrasp(&context, request, response);
}

grpc::Status Evaluate(test::InProcessServer& server, const v1::EvaluateConditionsRequest& request,
                      v1::EvaluateConditionsResponse* response,
                      std::chrono::milliseconds deadline = std::chrono::seconds(60)) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + deadline);
  return server.stub().EvaluateConditions(&context, request, response);
}

grpc::Status Fit(test::InProcessServer& server, const v1::FitWeightsRequest& request,
                 v1::FitWeightsResponse* response) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
  return server.stub().FitWeights(&context, request, response);
}

TEST(GraspService, PredictGraspReturnsTheCoresPrediction) {
  test::InProcessServer server;
  v1::PredictGraspRequest request;
  *request.mutable_condition() = test::ExampleConditionMessage();
  request.mutable_condition()->mutable_object_weight()->set_weight_n(2.0);
  request.mutable_condition()->set_grip_force_n(4.0);
  v1::PredictGraspResponse response;
  ASSERT_TRUE(Predict(server, request, &response).ok());
  core::GraspCondition core_condition;
  core_condition.w_ext = core::GravityWrench(2.0);
  core_condition.grip_force_n = 4.0;
  v1::Prediction expected;
  ToProto(core::PredictGrasp(core_condition), kEveryPredictionField, &expected);
  EXPECT_TRUE(MessageDifferencer::Equals(response.prediction(), expected))
      << response.prediction().DebugString();
  EXPECT_EQ(response.prediction().posture().hand_jacobian().values_size(), 9 * 12);
  EXPECT_EQ(response.prediction().fingers_size(), 3);
}

// A prediction carries the hand's joint positions (5 a finger, its fingertip at its contact); a
// batch only when asked, then the same as the single prediction's.
TEST(GraspService, JointPositionsComeWithAPredictionAndWithABatchThatAsks) {
  test::InProcessServer server;
  v1::PredictGraspRequest request;
  *request.mutable_condition() = test::ExampleConditionMessage();
  v1::PredictGraspResponse single;
  ASSERT_TRUE(Predict(server, request, &single).ok());
  for (int f = 0; f < 3; ++f) {
    const v1::FingerPrediction& finger = single.prediction().fingers(f);
    ASSERT_EQ(finger.joint_positions_m_size(), 5);
    const v1::Vector3& tip = finger.joint_positions_m(4);
    const v1::Vector3& contact = request.condition().contacts(f).position_m();
    EXPECT_LT(std::hypot(tip.x() - contact.x(), tip.y() - contact.y(), tip.z() - contact.z()), 1e-9)
        << "finger " << f;
  }
  v1::EvaluateConditionsRequest batch;
  *batch.add_conditions()->mutable_condition() = request.condition();
  v1::EvaluateConditionsResponse without, with;
  ASSERT_TRUE(Evaluate(server, batch, &without).ok());
  EXPECT_EQ(without.results(0).prediction().fingers(0).joint_positions_m_size(), 0);
  batch.mutable_options()->set_include_joint_positions(true);
  ASSERT_TRUE(Evaluate(server, batch, &with).ok());
  for (int f = 0; f < 3; ++f) {
    EXPECT_TRUE(MessageDifferencer::Equals(with.results(0).prediction().fingers(f),
                                           single.prediction().fingers(f)))
        << "finger " << f;
  }
}

// The core's warnings reach the wire: no load, and a near-unit normal made unit (a normal further
// off is refused naming it), in a single prediction and in a batch condition's.
TEST(GraspService, WarningsReachTheWireAndANearUnitNormalIsNormalised) {
  test::InProcessServer server;
  v1::PredictGraspRequest request;
  *request.mutable_condition() = test::ExampleConditionMessage();
  v1::PredictGraspResponse unloaded;
  ASSERT_TRUE(Predict(server, request, &unloaded).ok());
  ASSERT_EQ(unloaded.prediction().warnings_size(), 1);
  EXPECT_EQ(unloaded.prediction().warnings(0).reason(), v1::WARNING_REASON_NO_LOAD);

  request.mutable_condition()->mutable_object_weight()->set_weight_n(2.0);
  v1::PredictGraspResponse exact;
  ASSERT_TRUE(Predict(server, request, &exact).ok());
  EXPECT_EQ(exact.prediction().warnings_size(), 0);
  v1::Vector3* n = request.mutable_condition()->mutable_contacts(1)->mutable_normal();
  n->set_x(n->x() * (1 + 5e-4));
  n->set_y(n->y() * (1 + 5e-4));
  n->set_z(n->z() * (1 + 5e-4));
  v1::PredictGraspResponse near;
  ASSERT_TRUE(Predict(server, request, &near).ok());
  ASSERT_EQ(near.prediction().warnings_size(), 1);
  EXPECT_EQ(near.prediction().warnings(0).reason(), v1::WARNING_REASON_NORMAL_NORMALISED);
  EXPECT_EQ(near.prediction().warnings(0).field(), "contacts[1].normal");
  for (int f = 0; f < 3; ++f) {
    EXPECT_NEAR(near.prediction().fingers(f).force_n().y(),
                exact.prediction().fingers(f).force_n().y(), 1e-12);
  }

  n->set_x(n->x() * 1.01);
  n->set_y(n->y() * 1.01);
  n->set_z(n->z() * 1.01);
  v1::PredictGraspResponse refused;
  const grpc::Status status = Predict(server, request, &refused);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("condition.contacts[1].normal"), std::string::npos)
      << status.error_message();

  v1::EvaluateConditionsRequest batch = test::ExampleBatch(3);
  v1::Vector3* batch_n =
      batch.mutable_conditions(2)->mutable_condition()->mutable_contacts(0)->mutable_normal();
  batch_n->set_x(batch_n->x() * (1 - 4e-4));
  batch_n->set_y(batch_n->y() * (1 - 4e-4));
  batch_n->set_z(batch_n->z() * (1 - 4e-4));
  v1::EvaluateConditionsResponse response;
  ASSERT_TRUE(Evaluate(server, batch, &response).ok());
  EXPECT_EQ(response.results(0).prediction().warnings_size(), 0);
  ASSERT_EQ(response.results(2).prediction().warnings_size(), 1);
  EXPECT_EQ(response.results(2).prediction().warnings(0).reason(),
            v1::WARNING_REASON_NORMAL_NORMALISED);
  EXPECT_EQ(response.results(2).prediction().warnings(0).field(), "contacts[0].normal");
}

TEST(GraspService, TheVirtualFingerModelIsOfferedPerConditionAndPerBatch) {
  test::InProcessServer server;
  v1::PredictGraspRequest request;
  *request.mutable_condition() = test::ExampleConditionMessage();
  request.mutable_condition()->set_model(v1::MODEL_VIRTUAL_FINGER);
  v1::PredictGraspResponse response;
  // It needs a grip force.
  grpc::Status status = Predict(server, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("grip force"), std::string::npos) << status.error_message();
  request.mutable_condition()->set_grip_force_n(5.0);
  ASSERT_TRUE(Predict(server, request, &response).ok());
  EXPECT_EQ(response.prediction().model(), v1::MODEL_VIRTUAL_FINGER);
  core::GraspCondition core_condition = server::ToCore(request.condition(), {});
  ASSERT_EQ(core_condition.model, core::GraspModel::kVirtualFinger);
  v1::Prediction expected;
  server::ToProto(core::PredictGrasp(core_condition), kEveryPredictionField, &expected);
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(response.prediction(), expected));

  // A batch's model applies to conditions that name none; a condition's own wins.
  v1::EvaluateConditionsRequest batch = test::ExampleBatch(2);
  batch.mutable_options()->set_model(v1::MODEL_VIRTUAL_FINGER);
  batch.mutable_conditions(1)->mutable_condition()->set_model(v1::MODEL_MIN_TORQUE);
  v1::EvaluateConditionsResponse results;
  ASSERT_TRUE(Evaluate(server, batch, &results).ok());
  EXPECT_EQ(results.results(0).prediction().model(), v1::MODEL_VIRTUAL_FINGER);
  EXPECT_EQ(results.results(1).prediction().model(), v1::MODEL_MIN_TORQUE);
  batch.mutable_options()->set_model(static_cast<v1::Model>(77));
  EXPECT_EQ(Evaluate(server, batch, &results).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST(GraspService, SweepGripForceReturnsTheCoresPredictionAtEachGripForce) {
  test::InProcessServer server;
  v1::SweepGripForceRequest request;
  *request.mutable_condition() = test::ExampleConditionMessage();
  request.mutable_condition()->mutable_object_weight()->set_weight_n(2.0);
  for (double g : {1.0, 10.0, 40.0}) request.add_grip_forces_n(g);
  v1::SweepGripForceResponse response;
  grpc::ClientContext context;
  ASSERT_TRUE(server.stub().SweepGripForce(&context, request, &response).ok());
  ASSERT_EQ(response.predictions_size(), 3);
  for (int i = 0; i < 3; ++i) {
    core::GraspCondition core_condition = server::ToCore(request.condition(), {});
    core_condition.grip_force_n = request.grip_forces_n(i);
    v1::Prediction expected;
    server::ToProto(core::PredictGrasp(core_condition), kEveryPredictionField, &expected);
    EXPECT_TRUE(MessageDifferencer::Equals(response.predictions(i), expected)) << i;
  }
  // Bad lists name the offending entry.
  request.set_grip_forces_n(1, -2.0);
  grpc::ClientContext bad;
  const grpc::Status status = server.stub().SweepGripForce(&bad, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("grip_forces_n[1]"), std::string::npos)
      << status.error_message();
  request.clear_grip_forces_n();
  grpc::ClientContext empty;
  EXPECT_EQ(server.stub().SweepGripForce(&empty, request, &response).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
}

TEST(GraspService, SignDependentWeightsReachTheCoreFromConditionsAndBatchOptions) {
  test::InProcessServer server;
  v1::PredictGraspRequest request;
  *request.mutable_condition() = test::ExampleConditionMessage();
  request.mutable_condition()->mutable_object_weight()->set_weight_n(2.0);
  core::JointWeights positive = core::PresetWeights(core::WeightPreset::kBiomechanical);
  core::JointWeights negative = 3.0 * positive;
  ToProto(TorqueWeights{positive, negative}, request.mutable_condition()->mutable_weights());
  v1::PredictGraspResponse response;
  ASSERT_TRUE(Predict(server, request, &response).ok());
  core::GraspCondition core_condition;
  core_condition.w_ext = core::GravityWrench(2.0);
  core_condition.weights = positive;
  core_condition.weights_negative = negative;
  v1::Prediction expected;
  ToProto(core::PredictGrasp(core_condition), kEveryPredictionField, &expected);
  EXPECT_TRUE(MessageDifferencer::Equals(response.prediction(), expected));
  // Not the symmetric answer.
  core_condition.weights_negative.reset();
  v1::Prediction symmetric;
  ToProto(core::PredictGrasp(core_condition), kEveryPredictionField, &symmetric);
  EXPECT_GT(std::abs(symmetric.cost_nm() - response.prediction().cost_nm()), 1e-6);

  // As a batch option, for conditions without weights of their own.
  v1::EvaluateConditionsRequest batch = test::ExampleBatch(1);
  batch.mutable_conditions(0)->mutable_condition()->clear_weights();
  batch.mutable_options()->set_gravity(true);
  ToProto(TorqueWeights{positive, negative}, batch.mutable_options()->mutable_weights());
  v1::EvaluateConditionsResponse results;
  ASSERT_TRUE(Evaluate(server, batch, &results).ok());
  ASSERT_EQ(results.results(0).status().code(), 0);
  core::GraspCondition from_batch = ToCore(batch.conditions(0).condition(), {});
  from_batch.w_ext = core::GravityWrench(core::DefaultObjectWeight());
  from_batch.weights = positive;
  from_batch.weights_negative = negative;
  from_batch.grip_force_n = 5.0;
  EXPECT_NEAR(results.results(0).prediction().cost_nm(),
              core::PredictGrasp(from_batch).solution.cost, 1e-12);
}

// A fit request whose observed forces the model made with `truth` (gravity on, grip force free
// except on every third condition).
v1::FitWeightsRequest FitRequestGeneratedWith(const core::JointWeights& truth, int n) {
  v1::FitWeightsRequest request;
  const v1::EvaluateConditionsRequest batch = test::ExampleBatch(n);
  for (int i = 0; i < n; ++i) {
    v1::BatchCondition* c = request.add_conditions();
    *c = batch.conditions(i);
    c->mutable_condition()->mutable_contacts(2)->mutable_position_m()->set_y(
        c->condition().contacts(2).position_m().y() + 0.002 * std::sin(i));
    if (i % 3 == 0) c->mutable_condition()->set_grip_force_n(4.0 + i);
    core::GraspCondition core_condition = ToCore(c->condition(), {});
    core_condition.w_ext = core::GravityWrench(core::DefaultObjectWeight());
    core_condition.weights = truth;
    const core::Prediction p = core::PredictGrasp(core_condition);
    c->clear_observed();
    for (int f = 0; f < 3; ++f)
      ToProto(core::FingerForce(p.solution.forces, core::kAllFingers[f]),
              c->mutable_observed()->add_forces_n());
  }
  request.mutable_options()->set_gravity(true);
  return request;
}

TEST(GraspService, FitWeightsRecoversTheWeightsThatMadeTheForces) {
  test::InProcessServer server;
  core::JointWeights truth = core::PresetWeights(core::WeightPreset::kHeuristic);
  truth.segment<4>(4) = Eigen::Vector4d(2.5, 0.4, 3.0, 1.0);
  v1::FitWeightsRequest request = FitRequestGeneratedWith(truth, 8);
  request.mutable_options()->mutable_weights()->set_preset(v1::WEIGHT_PRESET_KH);
  for (int j : {4, 5, 6, 7}) request.add_free_joints(j);
  v1::FitWeightsResponse response;
  const grpc::Status status = Fit(server, request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_LT(response.mean_error_rad(), 0.1 * std::numbers::pi / 180.0);
  ASSERT_EQ(response.weights().values_size(), 12);
  for (int j = 0; j < 12; ++j) {
    if (j < 4 || j > 7) {
      EXPECT_EQ(response.weights().values(j), truth[j]) << j;  // fixed at Kh
    }
  }
  ASSERT_EQ(response.runs_size(), 3);
  EXPECT_EQ(response.runs(0).name(), "Kb");
  for (const v1::WeightFitRun& run : response.runs()) {
    EXPECT_LE(run.final_mean_error_rad(), run.initial_mean_error_rad()) << run.name();
  }
  // By derivatives, on these smooth generated forces: the best run converged without the
  // derivative-free search.
  EXPECT_FALSE(response.runs(response.best_run()).derivative_free_search());
  EXPECT_EQ(response.runs(response.best_run()).status(), v1::SOLVER_STATUS_CONVERGED);
  // The standard errors: 12, zero for the fixed weights. A free weight with a finite one is the
  // truth's (the forces are the model's own: the residuals are at rounding, and so is the error);
  // an infinite one says the data do not determine it.
  ASSERT_EQ(response.log_weight_standard_errors_size(), 12);
  int determined = 0;
  for (int j = 0; j < 12; ++j) {
    const double se = response.log_weight_standard_errors(j);
    if (j < 4 || j > 7) {
      EXPECT_EQ(se, 0.0) << j;
    } else if (std::isfinite(se)) {
      ++determined;
      EXPECT_GT(se, 0.0) << j;
      EXPECT_LT(se, 1e-3) << j;
      EXPECT_NEAR(std::log(response.weights().values(j) / truth[j]), 0.0, 1e-3) << j;
    }
  }
  // Some is, and some is not: the fit found other weights than the truth's (the index finger's
  // third at 1.37 where the truth has 3) with the same predictions to 0.1 deg.
  EXPECT_GE(determined, 1);
  EXPECT_LE(determined, 3);
  ASSERT_EQ(response.per_finger_size(), 3);
  EXPECT_EQ(response.overall().count(), 24);
  EXPECT_DOUBLE_EQ(response.overall().mean_rad(), response.mean_error_rad());
  // The fitted weights, sent back through EvaluateConditions, give the same error.
  v1::EvaluateConditionsRequest check;
  *check.mutable_conditions() = request.conditions();
  *check.mutable_options() = request.options();
  *check.mutable_options()->mutable_weights()->mutable_custom() = response.weights();
  for (auto& c : *check.mutable_conditions()) c.mutable_condition()->clear_weights();
  v1::EvaluateConditionsResponse evaluated;
  ASSERT_TRUE(Evaluate(server, check, &evaluated).ok());
  EXPECT_NEAR(evaluated.summary().overall().mean_rad(), response.mean_error_rad(), 1e-9);
}

TEST(GraspService, FitWeightsStallEvaluationsEndAStartsDerivativeFreeSearch) {
  test::InProcessServer server;
  // Forces from a known K, each turned in a way no K explains: the derivative-free search runs.
  v1::FitWeightsRequest request =
      FitRequestGeneratedWith(core::PresetWeights(core::WeightPreset::kHeuristic), 6);
  for (int i = 0; i < request.conditions_size(); ++i) {
    for (int f = 0; f < 3; ++f) {
      v1::Vector3* force = request.mutable_conditions(i)->mutable_observed()->mutable_forces_n(f);
      const double angle = 0.3 * std::sin(1.0 + 3.0 * i + f), x = force->x(), y = force->y();
      force->set_x(std::cos(angle) * x - std::sin(angle) * y);
      force->set_y(std::sin(angle) * x + std::cos(angle) * y);
    }
  }
  request.set_max_evaluations_per_start(600);
  const auto fit = [&](int stall_evaluations) {
    request.set_stall_evaluations(stall_evaluations);
    v1::FitWeightsResponse response;
    const grpc::Status status = Fit(server, request, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response;
  };
  const v1::FitWeightsResponse quick = fit(10);
  const v1::FitWeightsResponse by_default = fit(0);  // the core's 200
  const v1::FitWeightsResponse full = fit(600);      // at least the budget: never
  ASSERT_EQ(quick.runs_size(), 3);
  ASSERT_EQ(by_default.runs_size(), 3);
  ASSERT_EQ(full.runs_size(), 3);
  int stalled = 0, sooner = 0;
  for (int r = 0; r < 3; ++r) {
    EXPECT_FALSE(full.runs(r).stalled()) << full.runs(r).name();
    // The request's 10, not the default: that start ended sooner than it does by default.
    sooner += quick.runs(r).evaluations() < by_default.runs(r).evaluations() ? 1 : 0;
    if (!quick.runs(r).stalled()) continue;
    ++stalled;
    EXPECT_TRUE(quick.runs(r).derivative_free_search()) << quick.runs(r).name();
    EXPECT_EQ(quick.runs(r).status(), v1::SOLVER_STATUS_ITERATION_LIMIT) << quick.runs(r).name();
    EXPECT_LT(quick.runs(r).evaluations(), full.runs(r).evaluations()) << quick.runs(r).name();
  }
  EXPECT_GT(stalled, 0) << "no start stalled: the test tests nothing";
  EXPECT_GT(sooner, 0) << "stall_evaluations did not reach the fit";
}

TEST(GraspService, FitWeightsPerSubjectFitsEachSubjectsConditionsAlone) {
  test::InProcessServer server;
  core::JointWeights truth = core::PresetWeights(core::WeightPreset::kHeuristic);
  truth.segment<4>(4) = Eigen::Vector4d(2.5, 0.4, 3.0, 1.0);
  v1::FitWeightsRequest request = FitRequestGeneratedWith(truth, 9);
  request.mutable_options()->mutable_weights()->set_preset(v1::WEIGHT_PRESET_KH);
  for (int j : {4, 5, 6, 7}) request.add_free_joints(j);
  request.set_max_evaluations_per_start(300);
  for (int i = 0; i < 9; ++i)
    request.mutable_conditions(i)->set_subject(i == 8 ? "" : (i % 2 == 0 ? "b" : "a"));
  request.set_per_subject(true);
  v1::FitWeightsResponse response;
  const grpc::Status status = Fit(server, request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(response.per_subject_size(), 2);
  EXPECT_EQ(response.per_subject(0).subject(), "b");  // in the order they first appear
  EXPECT_EQ(response.per_subject(1).subject(), "a");
  for (const v1::SubjectWeightFit& fit : response.per_subject()) {
    EXPECT_EQ(fit.condition_count(), 4);
    ASSERT_EQ(fit.weights().values_size(), 12);
    EXPECT_EQ(fit.weights().values(0), truth[0]);  // fixed at Kh
    EXPECT_LT(fit.mean_error_rad(), 0.1 * std::numbers::pi / 180.0) << fit.subject();
    ASSERT_EQ(fit.per_finger_size(), 3);
    EXPECT_EQ(fit.overall().count(), 12);
    EXPECT_GT(fit.evaluations(), 0);
  }
  // The subject's fit is the fit of its conditions alone.
  v1::FitWeightsRequest only_a = request;
  only_a.clear_conditions();
  only_a.set_per_subject(false);
  for (const v1::BatchCondition& c : request.conditions()) {
    if (c.subject() == "a") *only_a.add_conditions() = c;
  }
  v1::FitWeightsResponse alone;
  grpc::ClientContext again;
  ASSERT_TRUE(server.stub().FitWeights(&again, only_a, &alone).ok());
  EXPECT_TRUE(MessageDifferencer::Equals(alone.weights(), response.per_subject(1).weights()));
  // Without any subject named, per_subject is refused, naming it.
  for (auto& c : *request.mutable_conditions()) c.clear_subject();
  grpc::ClientContext unnamed;
  const grpc::Status refused = server.stub().FitWeights(&unnamed, request, &response);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(refused.error_message().find("per_subject"), std::string::npos);
}

TEST(GraspService, FitWeightsRefusesWhatItCannotFitNamingTheField) {
  test::InProcessServer server;
  v1::FitWeightsRequest request =
      FitRequestGeneratedWith(core::PresetWeights(core::WeightPreset::kHeuristic), 3);
  request.mutable_conditions(1)->clear_observed();
  request.add_free_joints(12);
  request.add_extra_starts()->add_values(1.0);
  request.mutable_conditions(2)->mutable_condition()->set_model(v1::MODEL_VIRTUAL_FINGER);
  v1::FitWeightsResponse response;
  grpc::ClientContext context;
  grpc::Status status = server.stub().FitWeights(&context, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  for (const char* field : {"conditions[1].observed", "free_joints[0]", "extra_starts[0].values",
                            "conditions[2].condition.model"}) {
    EXPECT_NE(status.error_message().find(field), std::string::npos)
        << field << ": " << status.error_message();
  }
  // A contact the hand cannot reach fails the whole fit, named.
  request = FitRequestGeneratedWith(core::PresetWeights(core::WeightPreset::kHeuristic), 3);
  request.mutable_conditions(2)
      ->mutable_condition()
      ->mutable_contacts(0)
      ->mutable_position_m()
      ->set_x(0.5);
  grpc::ClientContext unreachable;
  status = server.stub().FitWeights(&unreachable, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("conditions[2].condition.contacts[0]"), std::string::npos)
      << status.error_message();
  // A fit that would need more than the per-call limit of predictions is refused up front:
  // 12 conditions x 19 starts x 100,001 evaluations is 22.8 million.
  request = FitRequestGeneratedWith(core::PresetWeights(core::WeightPreset::kHeuristic), 12);
  request.set_max_evaluations_per_start(100000);
  for (int s = 0; s < 16; ++s) {
    auto* start = request.add_extra_starts();
    for (int j = 0; j < 12; ++j) start->add_values(1.0);
  }
  grpc::ClientContext huge;
  status = server.stub().FitWeights(&huge, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("predictions"), std::string::npos)
      << status.error_message();
  // A deadline too short for the fit ends it.
  request = FitRequestGeneratedWith(core::PresetWeights(core::WeightPreset::kHeuristic), 6);
  request.set_max_evaluations_per_start(100000);
  grpc::ClientContext hurried;
  hurried.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(300));
  EXPECT_EQ(server.stub().FitWeights(&hurried, request, &response).error_code(),
            grpc::StatusCode::DEADLINE_EXCEEDED);
}

TEST(GraspService, TheStabilityModelsAreOfferedAndReportInfeasibility) {
  test::InProcessServer server;
  v1::PredictGraspRequest request;
  *request.mutable_condition() = test::ExampleConditionMessage();
  request.mutable_condition()->mutable_object_weight()->set_weight_n(2.0);
  request.mutable_condition()->set_grip_force_n(5.0);
  request.mutable_condition()->set_model(v1::MODEL_STABLE_MIN_TORQUE);
  request.mutable_condition()->mutable_stability()->set_margin_rad(0.15);
  v1::PredictGraspResponse response;
  ASSERT_TRUE(Predict(server, request, &response).ok());
  EXPECT_EQ(response.prediction().model(), v1::MODEL_STABLE_MIN_TORQUE);
  core::GraspCondition core_condition = ToCore(request.condition(), {});
  ASSERT_EQ(core_condition.stability.margin_rad, 0.15);
  v1::Prediction expected;
  ToProto(core::PredictGrasp(core_condition), kEveryPredictionField, &expected);
  EXPECT_TRUE(MessageDifferencer::Equals(response.prediction(), expected));
  for (const auto& f : response.prediction().fingers())
    EXPECT_GE(f.constraints().friction_angle_margin_rad(), 0.15 - 1e-12);

  // A margin no internal force can keep (mu = 1: atan(mu) = 0.785 rad) is reported, not an error.
  request.mutable_condition()->mutable_stability()->set_margin_rad(0.78);
  request.mutable_condition()->mutable_contacts(1)->mutable_normal()->set_x(0.6);
  request.mutable_condition()->mutable_contacts(1)->mutable_normal()->set_y(-0.8);
  request.mutable_condition()->mutable_contacts(1)->mutable_normal()->set_z(0.0);
  ASSERT_TRUE(Predict(server, request, &response).ok());
  EXPECT_EQ(response.prediction().solver_status(), v1::SOLVER_STATUS_INFEASIBLE);
  EXPECT_NE(response.prediction().solver_message().find("no stable solution"), std::string::npos);

  // The trade-off, from the batch options; a bad margin is named.
  v1::EvaluateConditionsRequest batch = test::ExampleBatch(2);
  batch.mutable_options()->set_model(v1::MODEL_TORQUE_STABILITY_TRADEOFF);
  batch.mutable_options()->mutable_stability()->set_weight_nm_per_rad(0.05);
  v1::EvaluateConditionsResponse results;
  ASSERT_TRUE(Evaluate(server, batch, &results).ok());
  EXPECT_EQ(results.results(0).prediction().model(), v1::MODEL_TORQUE_STABILITY_TRADEOFF);
  ConditionDefaults defaults = DefaultsOf(batch.options());
  EXPECT_EQ(defaults.stability.weight_nm_per_rad, 0.05);
  EXPECT_NEAR(results.results(1).prediction().cost_nm(),
              core::PredictGrasp(ToCore(batch.conditions(1).condition(), defaults)).solution.cost,
              1e-15);
  batch.mutable_options()->mutable_stability()->set_margin_rad(2.0);
  const grpc::Status status = Evaluate(server, batch, &results);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("options.stability.margin_rad"), std::string::npos)
      << status.error_message();
  // Without a grip force these models are refused like the virtual finger.
  request.mutable_condition()->clear_grip_force_n();
  EXPECT_EQ(Predict(server, request, &response).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST(GraspService, SoftFingerContactsCarryNormalTorquesWithinTheirTorsionalLimit) {
  test::InProcessServer server;
  v1::PredictGraspRequest request;
  *request.mutable_condition() = test::ExampleConditionMessage();
  request.mutable_condition()->mutable_object_weight()->set_weight_n(2.0);
  request.mutable_condition()->set_grip_force_n(5.0);
  for (int i : {0, 2}) {
    request.mutable_condition()->mutable_contacts(i)->set_model(v1::CONTACT_MODEL_SOFT_FINGER);
    request.mutable_condition()->mutable_contacts(i)->set_torsional_friction_m(0.004);
  }
  v1::PredictGraspResponse response;
  ASSERT_TRUE(Predict(server, request, &response).ok());
  core::GraspCondition core_condition = ToCore(request.condition(), {});
  ASSERT_EQ(core_condition.contacts[0].model, core::ContactModel::kSoftFinger);
  ASSERT_EQ(core_condition.contacts[1].model, core::ContactModel::kHardFinger);
  v1::Prediction expected;
  ToProto(core::PredictGrasp(core_condition), kEveryPredictionField, &expected);
  EXPECT_TRUE(MessageDifferencer::Equals(response.prediction(), expected));
  const auto& fingers = response.prediction().fingers();
  EXPECT_EQ(fingers[1].normal_torque_nm(), 0.0);
  EXPECT_TRUE(fingers[1].constraints().torsional_holds());
  EXPECT_GT(std::abs(fingers[0].normal_torque_nm()) + std::abs(fingers[2].normal_torque_nm()),
            1e-6);
  for (int i : {0, 2}) {
    EXPECT_NEAR(
        fingers[i].constraints().torsional_margin_nm(),
        0.004 * fingers[i].constraints().normal_force_n() - std::abs(fingers[i].normal_torque_nm()),
        1e-15);
  }
  // Only minimum torque models them; an unknown contact model is named.
  request.mutable_condition()->set_model(v1::MODEL_VIRTUAL_FINGER);
  grpc::Status status = Predict(server, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("condition.model"), std::string::npos)
      << status.error_message();
  request.mutable_condition()->set_model(v1::MODEL_MIN_TORQUE);
  request.mutable_condition()->mutable_contacts(1)->set_model(static_cast<v1::ContactModel>(9));
  request.mutable_condition()->mutable_contacts(2)->set_torsional_friction_m(0.5);
  status = Predict(server, request, &response);
  EXPECT_NE(status.error_message().find("condition.contacts[1].model"), std::string::npos)
      << status.error_message();
  EXPECT_NE(status.error_message().find("condition.contacts[2].torsional_friction_m"),
            std::string::npos)
      << status.error_message();
}

TEST(GraspService, InvalidRequestGetsInvalidArgumentWithEveryViolation) {
  test::InProcessServer server;
  v1::PredictGraspRequest request;
  *request.mutable_condition() = test::ExampleConditionMessage();
  request.mutable_condition()->mutable_contacts(1)->mutable_normal()->set_x(0.0);
  request.mutable_condition()->mutable_contacts(1)->mutable_normal()->set_y(0.0);
  request.mutable_condition()->mutable_contacts(2)->set_friction_coefficient(-1.0);
  v1::PredictGraspResponse response;
  const grpc::Status status = Predict(server, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("condition.contacts[1].normal"), std::string::npos)
      << status.error_message();
  const v1::BadRequest details = BadRequestOf(status);
  ASSERT_TRUE(ErrorInfoOf(status).has_value());
  EXPECT_EQ(ErrorInfoOf(status)->reason(), "INVALID_FIELDS");
  ASSERT_EQ(details.field_violations_size(), 2);
  EXPECT_EQ(details.field_violations(0).field(), "condition.contacts[1].normal");
  EXPECT_EQ(details.field_violations(1).field(), "condition.contacts[2].friction_coefficient");
  EXPECT_EQ(Predict(server, v1::PredictGraspRequest(), &response).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
}

// Bytes that are not a request message get INVALID_ARGUMENT naming the type (reason
// MALFORMED_REQUEST), on every method: the handlers parse the request themselves, where gRPC
// 1.51's callback API answered UNIMPLEMENTED with no details.
TEST(GraspService, BytesThatDoNotParseAreInvalidArgumentNamingTheRequestType) {
  test::InProcessServer server;
  grpc::GenericStub generic(server.channel());
  const std::string garbage("\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\x01",
                            12);  // a tag past the varint limit
  for (const std::string method : {"PredictGrasp", "EvaluateConditions", "SweepGripForce",
                                   "FitWeights", "ComputeValidFocusMap"}) {
    SCOPED_TRACE(method);
    grpc::Slice slice(garbage);
    const grpc::ByteBuffer request(&slice, 1);
    grpc::ByteBuffer response;
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    std::promise<grpc::Status> done;
    generic.UnaryCall(&context, "/grasp.v1.GraspService/" + method, grpc::StubOptions(), &request,
                      &response, [&done](grpc::Status status) { done.set_value(status); });
    const grpc::Status status = done.get_future().get();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << status.error_message();
    EXPECT_NE(status.error_message().find("not a valid grasp.v1." + method + "Request"),
              std::string::npos)
        << status.error_message();
    ASSERT_TRUE(ErrorInfoOf(status).has_value());
    EXPECT_EQ(ErrorInfoOf(status)->reason(), "MALFORMED_REQUEST");
  }
  // The same channel then serves a well-formed request.
  v1::PredictGraspRequest valid;
  *valid.mutable_condition() = test::ExampleConditionMessage();
  v1::PredictGraspResponse answer;
  EXPECT_TRUE(Predict(server, valid, &answer).ok());
}

TEST(GraspService, UnreachableContactIsInvalidArgumentNamingTheContact) {
  test::InProcessServer server;
  v1::PredictGraspRequest request;
  *request.mutable_condition() = test::ExampleConditionMessage();
  request.mutable_condition()->mutable_contacts(1)->mutable_position_m()->set_y(0.4);
  v1::PredictGraspResponse response;
  const grpc::Status status = Predict(server, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const v1::BadRequest details = BadRequestOf(status);
  ASSERT_EQ(details.field_violations_size(), 1);
  EXPECT_EQ(details.field_violations(0).field(), "condition.contacts[1]");
  EXPECT_NE(details.field_violations(0).description().find("index cannot reach"),
            std::string::npos);

  // Every RPC names what the core refuses by its path from the request's root, the same way.
  v1::SweepGripForceRequest sweep;
  *sweep.mutable_condition() = request.condition();
  sweep.add_grip_forces_n(5.0);
  v1::SweepGripForceResponse swept;
  grpc::ClientContext context;
  const grpc::Status sweep_status = server.stub().SweepGripForce(&context, sweep, &swept);
  EXPECT_EQ(sweep_status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const v1::BadRequest sweep_details = BadRequestOf(sweep_status);
  ASSERT_EQ(sweep_details.field_violations_size(), 1);
  EXPECT_EQ(sweep_details.field_violations(0).field(), "condition.contacts[1]");
}

TEST(GraspService, ManyLongViolationsStillArriveAsInvalidArgument) {
  // Ten conditions sharing one 10 kB id: nine duplicates whose rule quotes the id. Listed in full
  // they would pass gRPC's metadata limit and reach the client as RESOURCE_EXHAUSTED.
  test::InProcessServer server;
  v1::EvaluateConditionsRequest request = test::ExampleBatch(10);
  for (v1::BatchCondition& c : *request.mutable_conditions()) c.set_id(std::string(10000, 'a'));
  v1::EvaluateConditionsResponse response;
  const grpc::Status status = Evaluate(server, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << status.error_message();
  EXPECT_LE(status.error_message().size() + status.error_details().size(), server::kMaxStatusBytes);
  EXPECT_EQ(BadRequestOf(status).field_violations(0).field(), "conditions[1].id");
}

TEST(GraspService, OneBadConditionDoesNotFailTheBatch) {
  test::InProcessServer server;
  v1::EvaluateConditionsRequest request = test::ExampleBatch(4);
  request.mutable_conditions(1)->mutable_condition()->mutable_contacts(0)->set_friction_coefficient(
      0.0);
  request.mutable_conditions(2)
      ->mutable_condition()
      ->mutable_contacts(2)
      ->mutable_position_m()
      ->set_x(0.3);
  v1::EvaluateConditionsResponse response;
  ASSERT_TRUE(Evaluate(server, request, &response).ok());
  ASSERT_EQ(response.results_size(), 4);
  EXPECT_EQ(response.results(0).status().code(), 0);
  EXPECT_EQ(response.results(1).status().code(), 3);
  EXPECT_EQ(response.results(1).status().field_violations(0).field(),
            "conditions[1].condition.contacts[0].friction_coefficient");
  EXPECT_EQ(response.results(2).status().code(), 3);
  EXPECT_EQ(response.results(2).status().field_violations(0).field(),
            "conditions[2].condition.contacts[2]");
  EXPECT_EQ(response.results(3).status().code(), 0);
  EXPECT_EQ(response.summary().solved_count(), 2);
  EXPECT_EQ(response.summary().failed_count(), 2);
  EXPECT_EQ(response.summary().overall().count(), 6);  // two conditions x three fingers observed
  for (int i = 0; i < response.results_size(); ++i)
    EXPECT_EQ(response.results(i).id(), "c" + std::to_string(i));
}

// A condition breaking dozens of rules gets a bounded status, as a call does: the first few in
// its message, at most 20 listed, then one entry counting the rest.
TEST(GraspService, ABatchConditionsViolationsAreBoundedAsACallsAre) {
  test::InProcessServer server;
  v1::EvaluateConditionsRequest request = test::ExampleBatch(2);
  v1::GraspCondition* bad = request.mutable_conditions(1)->mutable_condition();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < 3; ++i) {
    v1::Contact* c = bad->mutable_contacts(i);
    c->mutable_position_m()->set_x(nan);
    c->mutable_position_m()->set_y(nan);
    c->mutable_position_m()->set_z(nan);
    c->set_friction_coefficient(nan);
    c->mutable_normal()->set_x(nan);
    c->mutable_normal()->set_y(nan);
    c->mutable_normal()->set_z(nan);
  }
  v1::Weights* w = bad->mutable_weights();
  for (int j = 0; j < 12; ++j) w->mutable_custom()->add_values(nan);
  for (int f = 0; f < 3; ++f) {  // a full hand with every joint angle NaN: 12 more
    v1::FingerSpec* finger = bad->mutable_full_hand()->add_fingers();
    for (int j = 0; j < 4; ++j) {
      finger->add_joint_rows()->set_a_m(0.02);
      finger->add_joint_angles_rad(nan);
    }
  }
  v1::EvaluateConditionsResponse response;
  ASSERT_TRUE(Evaluate(server, request, &response).ok());
  const v1::ConditionStatus& status = response.results(1).status();
  ASSERT_EQ(status.code(), grpc::StatusCode::INVALID_ARGUMENT);
  ASSERT_EQ(status.field_violations_size(), 21) << status.DebugString();
  EXPECT_NE(status.field_violations(20).description().find("more violations, not listed"),
            std::string::npos);
  EXPECT_NE(status.message().find("more (see details)"), std::string::npos) << status.message();
  EXPECT_LE(status.message().size(), 1024u);
  EXPECT_EQ(response.results(0).status().code(), 0) << "the good condition is solved";
}

TEST(GraspService, BatchPredictionsEqualSinglePredictionsAndErrorsAreTheAngles) {
  test::InProcessServer server;
  const v1::EvaluateConditionsRequest request = test::ExampleBatch(5);
  v1::EvaluateConditionsResponse response;
  ASSERT_TRUE(Evaluate(server, request, &response).ok());
  for (int i = 0; i < 5; ++i) {
    v1::PredictGraspRequest single;
    *single.mutable_condition() = request.conditions(i).condition();
    single.mutable_condition()->mutable_weights()->set_preset(v1::WEIGHT_PRESET_KH);
    single.mutable_condition()->set_grip_force_n(5.0);
    v1::PredictGraspResponse one;
    ASSERT_TRUE(Predict(server, single, &one).ok());
    v1::Prediction expected = one.prediction();
    expected.mutable_posture()
        ->clear_hand_jacobian();  // batches omit J and the joints unless asked
    for (v1::FingerPrediction& f : *expected.mutable_fingers()) f.clear_joint_positions_m();
    EXPECT_TRUE(MessageDifferencer::Equals(response.results(i).prediction(), expected));
    // The thumb's error is the in-plane angle between the observed and predicted forces.
    const v1::Vector3& F = one.prediction().fingers(0).force_n();
    const v1::Vector3& O = request.conditions(i).observed().forces_n(0);
    const double angle =
        std::abs(std::atan2(F.x() * O.y() - F.y() * O.x(), F.x() * O.x() + F.y() * O.y()));
    EXPECT_NEAR(response.results(i).angular_errors().thumb_rad(), angle, 1e-12);
  }
}

TEST(GraspService, BatchResultsDoNotDependOnTheNumberOfThreads) {
  const v1::EvaluateConditionsRequest request = test::ExampleBatch(64);
  v1::EvaluateConditionsResponse one, four;
  test::InProcessServer single(1), several(4);
  ASSERT_TRUE(Evaluate(single, request, &one).ok());
  ASSERT_TRUE(Evaluate(several, request, &four).ok());
  EXPECT_TRUE(MessageDifferencer::Equals(one, four));
}

TEST(GraspService, BatchOverTheLimitIsRefusedWithAStatusThatSaysSo) {
  test::InProcessServer server(2, 10);
  v1::EvaluateConditionsResponse response;
  const grpc::Status status = Evaluate(server, test::ExampleBatch(11), &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("at most 10 conditions"), std::string::npos);
  EXPECT_EQ(Evaluate(server, v1::EvaluateConditionsRequest(), &response).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  // Limits are checked before admission: over the batch limit is never "busy" (which clients
  // retry), even where the batch would not fit the in-flight bound either.
  test::InProcessServer tight(2, 10, 10);
  const grpc::Status over = Evaluate(tight, test::ExampleBatch(11), &response);
  EXPECT_EQ(over.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << over.error_message();
}

// A response over the send limit is found before it is sent: a clear, final error (no retry
// hint) instead of gRPC's bare failure to send after the log and metrics said OK.
TEST(GraspService, AResponseOverTheSendLimitIsAClearErrorNotAFailedSend) {
  constexpr int kBatch = 1000;
  test::InProcessServer server(2, kBatch);
  v1::EvaluateConditionsRequest request = test::ExampleBatch(kBatch);
  for (int i = 0; i < kBatch; ++i)
    request.mutable_conditions(i)->set_id(std::to_string(i) + std::string(4500, 'x'));
  const size_t limit = static_cast<size_t>(MaxMessageBytes(kBatch));
  ASSERT_LT(request.ByteSizeLong(), limit) << "the request itself must fit";
  v1::EvaluateConditionsResponse response;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
  const grpc::Status status = server.stub().EvaluateConditions(&context, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << status.error_message();
  EXPECT_NE(status.error_message().find("over the send limit of " + std::to_string(limit)),
            std::string::npos)
      << status.error_message();
  ASSERT_TRUE(ErrorInfoOf(status).has_value());
  EXPECT_EQ(ErrorInfoOf(status)->reason(), "RESPONSE_TOO_LARGE");
  EXPECT_FALSE(RetryDelayOf(status).has_value()) << "not worth retrying as it is";
  EXPECT_EQ(context.GetServerTrailingMetadata().count(GraspServiceImpl::kRetryAfterKey), 0u);
  // Half the ids' length fits.
  for (int i = 0; i < kBatch; ++i)
    request.mutable_conditions(i)->set_id(std::to_string(i) + std::string(1000, 'x'));
  EXPECT_TRUE(Evaluate(server, request, &response, std::chrono::seconds(120)).ok());
}

TEST(GraspService, WorkBeyondTheInFlightLimitIsRefusedAtOnceAsBusy) {
  // Limit 10 conditions at once: a batch of 11 can never be admitted; one of 10 can.
  test::InProcessServer server(2, 100, 10);
  v1::EvaluateConditionsResponse response;
  grpc::ClientContext context;
  const grpc::Status busy =
      server.stub().EvaluateConditions(&context, test::ExampleBatch(11), &response);
  EXPECT_EQ(busy.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(busy.error_message().find("server busy"), std::string::npos) << busy.error_message();
  EXPECT_NE(busy.error_message().find("limit of 10"), std::string::npos) << busy.error_message();
  const auto& trailers = context.GetServerTrailingMetadata();
  ASSERT_EQ(trailers.count(server::GraspServiceImpl::kRetryAfterKey), 1u);
  ASSERT_EQ(trailers.count(server::GraspServiceImpl::kRetryPushbackKey), 1u);
  EXPECT_EQ(trailers.find(server::GraspServiceImpl::kRetryPushbackKey)->second, "100");
  // The standard details too: ErrorInfo SERVER_BUSY with the numbers, RetryInfo 100 ms.
  const std::optional<v1::ErrorInfo> info = ErrorInfoOf(busy);
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->reason(), "SERVER_BUSY");
  EXPECT_EQ(info->metadata().at("requested"), "11");
  EXPECT_EQ(info->metadata().at("limit"), "10");
  EXPECT_EQ(RetryDelayOf(busy), std::chrono::milliseconds(100));
  EXPECT_TRUE(Evaluate(server, test::ExampleBatch(10), &response).ok());
  // The refused call took nothing: the limit is whole again once the admitted call is done. A
  // call's ticket is held until gRPC has sent its response (the reactor's OnDone), which may come
  // a moment after the client has read it: allow that moment, not more.
  grpc::Status again;
  for (int attempt = 0; attempt < 100; ++attempt) {
    again = Evaluate(server, test::ExampleBatch(10), &response);
    if (again.error_code() != grpc::StatusCode::RESOURCE_EXHAUSTED) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(again.ok()) << again.error_message();
}

// On a one-thread server a batch that kept running would hold the only worker, so a small call
// right after it is answered promptly only if the server really stopped the first one. "Promptly"
// is relative to this build's speed (the sanitizer build is several times slower): well under the
// time the abandoned batch would still have needed.
double SecondsPerCondition(test::InProcessServer& server) {
  const auto start = std::chrono::steady_clock::now();
  v1::EvaluateConditionsResponse warm;
  EXPECT_TRUE(Evaluate(server, test::ExampleBatch(40), &warm).ok());
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / 40;
}

void ExpectServerFreeSoonAfter(test::InProcessServer& server, double seconds_per_condition,
                               int abandoned_conditions) {
  const auto start = std::chrono::steady_clock::now();
  v1::EvaluateConditionsResponse small;
  ASSERT_TRUE(Evaluate(server, test::ExampleBatch(2), &small).ok());
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(waited, 0.2 * seconds_per_condition * abandoned_conditions)
      << "the server seems to have kept working on the abandoned batch";
}

// Work that could not start soon is refused at once as busy, not left to wait: a fit with a
// budget of minutes holds the pool's backlog, so a second fit and a 100-condition batch are
// refused within moments (before, they waited behind it, a batch to its deadline); once the fit
// is cancelled the batch is served.
TEST(GraspService, WorkThatCouldNotStartSoonIsRefusedAtOnceAsBusy) {
  test::InProcessServer server(2);
  // 30 conditions x 3 starts x 100,001 evaluations, every weight free: minutes of work.
  v1::FitWeightsRequest long_fit =
      FitRequestGeneratedWith(core::PresetWeights(core::WeightPreset::kHeuristic), 30);
  long_fit.set_max_evaluations_per_start(100000);
  for (auto& c : *long_fit.mutable_conditions())
    c.mutable_observed()->mutable_forces_n(0)->set_z(0.3);  // no exact fit
  grpc::ClientContext fit_context;
  fit_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(300));
  v1::FitWeightsResponse fit_response;
  auto fit = std::async(std::launch::async, [&] {
    return server.stub().FitWeights(&fit_context, long_fit, &fit_response);
  });
  const v1::EvaluateConditionsRequest batch = test::ExampleBatch(100);
  v1::EvaluateConditionsResponse response;
  grpc::Status refused;
  double refused_after_s = 0.0;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < give_up &&
         fit.wait_for(std::chrono::milliseconds(20)) == std::future_status::timeout) {
    const auto start = std::chrono::steady_clock::now();
    refused = Evaluate(server, batch, &response, std::chrono::seconds(60));
    refused_after_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (refused.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) break;
  }
  ASSERT_EQ(fit.wait_for(std::chrono::seconds(0)), std::future_status::timeout)
      << "the fit ended before the batch was refused: " << fit.get().error_message();
  ASSERT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << refused.error_message();
  std::printf("behind a long fit, a 100-condition batch refused after %.1f ms: %s\n",
              1e3 * refused_after_s, refused.error_message().c_str());
  EXPECT_LT(refused_after_s, 1.0) << "refused at once, not after waiting";
  EXPECT_NE(refused.error_message().find("of work ahead"), std::string::npos)
      << refused.error_message();
  ASSERT_TRUE(ErrorInfoOf(refused).has_value());
  EXPECT_EQ(ErrorInfoOf(refused)->reason(), "SERVER_BUSY");
  EXPECT_TRUE(RetryDelayOf(refused).has_value()) << "a busy refusal says when to retry";
  // A second long fit as well.
  grpc::ClientContext second_context;
  v1::FitWeightsResponse second_response;
  EXPECT_EQ(server.stub().FitWeights(&second_context, long_fit, &second_response).error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED);
  // The fit cancelled, the workers are free again and the batch is served.
  fit_context.TryCancel();
  EXPECT_EQ(fit.get().error_code(), grpc::StatusCode::CANCELLED);
  grpc::Status served;
  for (int i = 0; i < 100 && !served.ok(); ++i) {
    served = Evaluate(server, batch, &response);
    if (!served.ok()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(served.ok()) << served.error_message();
}

TEST(GraspService, ExpiredDeadlineStopsTheWork) {
  test::InProcessServer server(1);
  const double per_condition = SecondsPerCondition(server);
  const v1::EvaluateConditionsRequest request = test::ExampleBatch(10000);  // seconds of work
  v1::EvaluateConditionsResponse response;
  const grpc::Status status = Evaluate(server, request, &response, std::chrono::milliseconds(100));
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  ExpectServerFreeSoonAfter(server, per_condition, 10000);
}

TEST(GraspService, CancelledCallStopsTheWork) {
  test::InProcessServer server(1);
  const double per_condition = SecondsPerCondition(server);
  const v1::EvaluateConditionsRequest request = test::ExampleBatch(10000);
  v1::EvaluateConditionsResponse response;
  grpc::ClientContext context;
  std::thread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    context.TryCancel();
  });
  const grpc::Status status = server.stub().EvaluateConditions(&context, request, &response);
  canceller.join();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED);
  ExpectServerFreeSoonAfter(server, per_condition, 10000);
}

TEST(GraspService, AMaximalBatchFitsTheMessageLimits) {
  // A full-hand condition with every field set, repeated up to the batch limit, fits the limit.
  v1::EvaluateConditionsRequest request = test::ExampleBatch(1);
  v1::GraspCondition* c = request.mutable_conditions(0)->mutable_condition();
  for (int f = 0; f < 3; ++f) {
    v1::FingerSpec* finger = c->mutable_full_hand()->add_fingers();
    finger->mutable_base_pose()->mutable_position_m()->set_x(0.123456789);
    finger->mutable_base_pose()->mutable_orientation()->set_w(0.123456789);
    for (int j = 0; j < 4; ++j) {
      v1::DhRow* row = finger->add_joint_rows();
      row->set_a_m(0.123456789);
      row->set_alpha_rad(0.123456789);
      row->set_d_m(0.123456789);
      row->set_theta_rad(0.123456789);
      finger->add_joint_angles_rad(0.123456789);
    }
  }
  c->mutable_weights()->mutable_custom()->mutable_values()->Resize(12, 0.123456789);
  request.mutable_conditions(0)->set_id(std::string(36, 'x'));
  const size_t per_condition = request.conditions(0).ByteSizeLong() + 4;
  EXPECT_LT(per_condition * 10000 + request.options().ByteSizeLong(),
            static_cast<size_t>(MaxMessageBytes(10000)));
  // And a response condition with its Jacobian and joint positions.
  test::InProcessServer server;
  v1::EvaluateConditionsRequest example = test::ExampleBatch(1);
  example.mutable_options()->set_include_hand_jacobian(true);
  example.mutable_options()->set_include_joint_positions(true);
  v1::EvaluateConditionsResponse response;
  ASSERT_TRUE(Evaluate(server, example, &response).ok());
  v1::ConditionResult result = response.results(0);
  result.set_id(std::string(36, 'x'));
  EXPECT_LT((result.ByteSizeLong() + 4) * 10000 + 1000,
            static_cast<size_t>(MaxMessageBytes(10000)));
}

}  // namespace
}  // namespace grasp::server

namespace grasp::server {
namespace {

TEST(GraspService, ValidFocusMapIsTheCoresMap) {
  test::InProcessServer server;
  v1::ComputeValidFocusMapRequest request;
  *request.mutable_contacts() = test::ExampleConditionMessage().contacts();
  request.mutable_grid()->set_u_min_m(-0.05);
  request.mutable_grid()->set_u_max_m(0.05);
  request.mutable_grid()->set_v_min_m(-0.08);
  request.mutable_grid()->set_v_max_m(0.04);
  request.mutable_grid()->set_u_count(40);
  request.mutable_grid()->set_v_count(30);
  v1::ComputeValidFocusMapResponse response;
  grpc::ClientContext context;
  ASSERT_TRUE(server.stub().ComputeValidFocusMap(&context, request, &response).ok());
  const core::ValidFocusMap map =
      core::ComputeValidFocusMap(core::ExampleContacts(), ToCore(request.grid(), true));
  v1::ComputeValidFocusMapResponse expected;
  ToProto(map, &expected);
  EXPECT_TRUE(MessageDifferencer::Equals(response, expected));
  EXPECT_EQ(response.cells_size(), 1200);

  request.mutable_grid()->set_u_count(0);
  request.mutable_contacts(0)->set_friction_coefficient(-1);
  grpc::ClientContext bad;
  const grpc::Status status = server.stub().ComputeValidFocusMap(&bad, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const v1::BadRequest details = BadRequestOf(status);
  ASSERT_EQ(details.field_violations_size(), 2);
  EXPECT_EQ(details.field_violations(0).field(), "contacts[0].friction_coefficient");
  EXPECT_EQ(details.field_violations(1).field(), "grid.u_count");
}

}  // namespace
}  // namespace grasp::server
