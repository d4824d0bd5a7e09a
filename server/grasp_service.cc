#include "server/grasp_service.h"

#include <atomic>
#include <chrono>
#include <exception>
#include <functional>
#include <memory>

#include "grasp/core/grasp_error.h"
#include "grasp/core/grip_force_sweep.h"
#include "grasp/core/predict_grasp.h"
#include "server/batch_evaluation.h"
#include "server/bearer_token.h"
#include "server/call_log.h"
#include "server/error_status.h"
#include "server/proto_conversion.h"
#include "server/request_validation.h"
#include "server/weight_fitting.h"

namespace grasp::server {
namespace {

double NowSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// What long work polls (from several pool threads at once): true once the call is cancelled or its
// deadline has passed; and the status to answer then.
class CallStop {
 public:
  explicit CallStop(grpc::CallbackServerContext* context) : context_(context), deadline_(context->deadline()) {}
  bool operator()() {
    if (context_->IsCancelled()) return true;
    const bool expired = std::chrono::system_clock::now() >= deadline_;
    if (expired) expired_.store(true);
    return expired;
  }
  grpc::Status Status(const std::string& what) const {
    return expired_.load() ? grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, "deadline expired before " + what)
                    : grpc::Status(grpc::StatusCode::CANCELLED, "the call was cancelled");
  }

 private:
  grpc::CallbackServerContext* context_;
  std::chrono::system_clock::time_point deadline_;
  std::atomic<bool> expired_{false};
};

}  // namespace

GraspServiceImpl::GraspServiceImpl(Options options, ThreadPool& pool, ServiceMetrics* metrics)
    : options_(options), pool_(pool), metrics_(metrics), admission_(options.max_in_flight) {}

std::optional<AdmissionControl::Ticket> GraspServiceImpl::Admit(grpc::CallbackServerContext* context,
                                                                grpc::ServerUnaryReactor* reactor,
                                                                const char* method, int units,
                                                                double started_s) {
  std::optional<AdmissionControl::Ticket> ticket = admission_.TryAdmit(units);
  if (!ticket) {
    context->AddTrailingMetadata(kRetryAfterKey, "100");
    Finish(reactor, method, units, 0, started_s,
           grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                        "server busy: " + std::to_string(admission_.in_flight()) + " conditions in flight, " +
                            std::to_string(units) + " more would pass the limit of " +
                            std::to_string(admission_.limit()) + "; retry after a backoff or on another replica"));
  }
  return ticket;
}

void GraspServiceImpl::Finish(grpc::ServerUnaryReactor* reactor, const char* method,
                              int conditions, int solved, double started_s,
                              const grpc::Status& status) {
  const double latency = NowSeconds() - started_s;
  const int code = static_cast<int>(status.error_code());
  if (metrics_ != nullptr) metrics_->RecordCall(method, code, latency, solved);
  LogCall(method, conditions, latency, code, status.error_message());
  reactor->Finish(status);
}

bool GraspServiceImpl::RejectUnauthenticated(grpc::CallbackServerContext* context,
                                             grpc::ServerUnaryReactor* reactor, const char* method,
                                             double started_s) {
  const std::optional<grpc::Status> rejected = CheckBearerToken(context->client_metadata(), options_.auth_token);
  if (!rejected) return false;
  Finish(reactor, method, 0, 0, started_s, *rejected);
  return true;
}

grpc::ServerUnaryReactor* GraspServiceImpl::PredictGrasp(grpc::CallbackServerContext* context,
                                                         const v1::PredictGraspRequest* request,
                                                         v1::PredictGraspResponse* response) {
  const double started = NowSeconds();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (RejectUnauthenticated(context, reactor, "PredictGrasp", started)) return reactor;
  const auto ticket = Admit(context, reactor, "PredictGrasp", 1, started);
  if (!ticket) return reactor;
  grpc::Status status;
  try {
    const FieldViolations violations = ValidatePredictGraspRequest(*request);
    if (!violations.empty()) {
      status = InvalidArgumentStatus(violations);
    } else {
      const Prediction prediction = grasp::PredictGrasp(ToCore(request->condition(), {}));
      ToProto(prediction, true, response->mutable_prediction());
    }
  } catch (const GraspError& e) {
    status = InvalidArgumentStatus({{JoinFieldPath("condition", e.field()), e.rule()}});
  } catch (const std::exception& e) {
    status = grpc::Status(grpc::StatusCode::INTERNAL, std::string("internal error: ") + e.what());
  }
  Finish(reactor, "PredictGrasp", 1, status.ok() ? 1 : 0, started, status);
  return reactor;
}

grpc::ServerUnaryReactor* GraspServiceImpl::EvaluateConditions(
    grpc::CallbackServerContext* context, const v1::EvaluateConditionsRequest* request,
    v1::EvaluateConditionsResponse* response) {
  const double started = NowSeconds();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (RejectUnauthenticated(context, reactor, "EvaluateConditions", started)) return reactor;
  const int n = request->conditions_size();
  std::optional<AdmissionControl::Ticket> ticket = Admit(context, reactor, "EvaluateConditions", n, started);
  if (!ticket) return reactor;
  // A large request can take longer to arrive and parse than its deadline: nothing more to do.
  if (context->IsCancelled() || std::chrono::system_clock::now() >= context->deadline()) {
    Finish(reactor, "EvaluateConditions", n, 0, started,
           grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, "deadline expired before the batch was solved"));
    return reactor;
  }
  const FieldViolations violations = ValidateBatchRequest(*request, options_.max_batch);
  if (!violations.empty()) {
    Finish(reactor, "EvaluateConditions", n, 0, started, InvalidArgumentStatus(violations));
    return reactor;
  }
  // Solve off the gRPC callback thread; the pool's thread takes part in the parallel loop.
  // The ticket is held until the batch is finished.
  auto held = std::make_shared<AdmissionControl::Ticket>(std::move(*ticket));
  pool_.Submit([this, context, request, response, reactor, started, n, held] {
    CallStop stop(context);
    grpc::Status status;
    int solved = 0;
    try {
      BatchOutcome outcome = EvaluateBatch(*request, pool_, std::ref(stop));
      solved = outcome.solved;
      if (outcome.stopped) {
        status = stop.Status("the batch was solved");
      } else {
        response->Swap(&outcome.response);
      }
    } catch (const std::exception& e) {
      status = grpc::Status(grpc::StatusCode::INTERNAL, std::string("internal error: ") + e.what());
    }
    Finish(reactor, "EvaluateConditions", n, solved, started, status);
  });
  return reactor;
}

grpc::ServerUnaryReactor* GraspServiceImpl::SweepGripForce(grpc::CallbackServerContext* context,
                                                           const v1::SweepGripForceRequest* request,
                                                           v1::SweepGripForceResponse* response) {
  const double started = NowSeconds();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (RejectUnauthenticated(context, reactor, "SweepGripForce", started)) return reactor;
  const int n = request->grip_forces_n_size();
  std::optional<AdmissionControl::Ticket> ticket = Admit(context, reactor, "SweepGripForce", n, started);
  if (!ticket) return reactor;
  if (const FieldViolations violations = ValidateSweepRequest(*request); !violations.empty()) {
    Finish(reactor, "SweepGripForce", n, 0, started, InvalidArgumentStatus(violations));
    return reactor;
  }
  // Up to 1,000 constrained solves (tens of ms): on the pool, not the gRPC thread.
  auto held = std::make_shared<AdmissionControl::Ticket>(std::move(*ticket));
  pool_.Submit([this, context, request, response, reactor, started, n, held] {
    grpc::Status status;
    try {
      if (context->IsCancelled() || std::chrono::system_clock::now() >= context->deadline()) {
        status = grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, "deadline expired before the sweep was solved");
      } else {
        const std::vector<double> grips(request->grip_forces_n().begin(), request->grip_forces_n().end());
        for (const Prediction& p : grasp::SweepGripForce(ToCore(request->condition(), {}), grips)) {
          ToProto(p, true, response->add_predictions());
        }
      }
    } catch (const GraspError& e) {
      status = InvalidArgumentStatus({{JoinFieldPath("condition", e.field()), e.rule()}});
    } catch (const std::exception& e) {
      status = grpc::Status(grpc::StatusCode::INTERNAL, std::string("internal error: ") + e.what());
    }
    Finish(reactor, "SweepGripForce", n, status.ok() ? n : 0, started, status);
  });
  return reactor;
}

grpc::ServerUnaryReactor* GraspServiceImpl::FitWeights(grpc::CallbackServerContext* context,
                                                       const v1::FitWeightsRequest* request,
                                                       v1::FitWeightsResponse* response) {
  const double started = NowSeconds();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (RejectUnauthenticated(context, reactor, "FitWeights", started)) return reactor;
  const int n = request->conditions_size();
  std::optional<AdmissionControl::Ticket> ticket = Admit(context, reactor, "FitWeights", n, started);
  if (!ticket) return reactor;
  if (const FieldViolations violations = ValidateFitWeightsRequest(*request, options_.max_batch);
      !violations.empty()) {
    Finish(reactor, "FitWeights", n, 0, started, InvalidArgumentStatus(violations));
    return reactor;
  }
  // Seconds of work: on the pool, which also spreads each evaluation's predictions.
  auto held = std::make_shared<AdmissionControl::Ticket>(std::move(*ticket));
  pool_.Submit([this, context, request, response, reactor, started, n, held] {
    CallStop stop(context);
    grpc::Status status;
    try {
      FitOutcome outcome = FitWeightsFromRequest(*request, pool_, std::ref(stop));
      if (outcome.stopped) {
        status = stop.Status("the fit finished");
      } else {
        response->Swap(&outcome.response);
      }
    } catch (const GraspError& e) {
      status = InvalidArgumentStatus({{e.field(), e.rule()}});
    } catch (const std::exception& e) {
      status = grpc::Status(grpc::StatusCode::INTERNAL, std::string("internal error: ") + e.what());
    }
    Finish(reactor, "FitWeights", n, status.ok() ? n : 0, started, status);
  });
  return reactor;
}

grpc::ServerUnaryReactor* GraspServiceImpl::ComputeValidFocusMap(
    grpc::CallbackServerContext* context, const v1::ComputeValidFocusMapRequest* request,
    v1::ComputeValidFocusMapResponse* response) {
  const double started = NowSeconds();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (RejectUnauthenticated(context, reactor, "ComputeValidFocusMap", started)) return reactor;
  const auto ticket = Admit(context, reactor, "ComputeValidFocusMap", 1, started);
  if (!ticket) return reactor;
  grpc::Status status;
  try {
    const FieldViolations violations = ValidateFocusMapRequest(*request);
    if (!violations.empty()) {
      status = InvalidArgumentStatus(violations);
    } else {
      TripodContacts contacts;
      for (int i = 0; i < kNumFingers; ++i) contacts[i] = ToCore(request->contacts(i));
      ToProto(grasp::ComputeValidFocusMap(contacts, ToCore(request->grid(), request->has_grid())), response);
    }
  } catch (const GraspError& e) {
    status = InvalidArgumentStatus({{e.field(), e.rule()}});
  } catch (const std::exception& e) {
    status = grpc::Status(grpc::StatusCode::INTERNAL, std::string("internal error: ") + e.what());
  }
  Finish(reactor, "ComputeValidFocusMap", 1, 0, started, status);
  return reactor;
}

}  // namespace grasp::server
