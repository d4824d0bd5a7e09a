#include "server/grasp_service.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "grasp/core/grasp_error.h"
#include "grasp/core/grip_force_sweep.h"
#include "grasp/core/predict_grasp.h"
#include "grasp/core/valid_focus_map.h"
#include "grasp/core/work_estimate.h"
#include "server/batch_evaluation.h"
#include "server/bearer_token.h"
#include "server/call_log.h"
#include "server/error_status.h"
#include "server/proto_conversion.h"
#include "server/request_validation.h"
#include "server/server_config.h"
#include "server/weight_fitting.h"

namespace grasp::server {
namespace {

// The request's bytes (consumed) parsed into `request`; false when they are not a message of its type.
bool ParseRequest(grpc::ByteBuffer* raw, google::protobuf::Message* request) {
  return grpc::SerializationTraits<google::protobuf::Message>::Deserialize(raw, request).ok();
}

grpc::Status SerializeResponse(const google::protobuf::Message& response, grpc::ByteBuffer* raw) {
  bool own_buffer = false;
  const grpc::Status status = grpc::SerializationTraits<google::protobuf::Message>::Serialize(response, raw, &own_buffer);
  if (status.ok()) return status;
  return ErrorStatus(grpc::StatusCode::INTERNAL, "internal error: the response did not serialise: " +
                     status.error_message(), error_reason::kInternalError);
}

double NowSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

UnaryMethod<v1::PredictGraspRequest, v1::PredictGraspResponse> PredictMethod() {
  return {"PredictGrasp",
          [](const v1::PredictGraspRequest&) { return 1L; },
          nullptr,  // (on gRPC's thread)
          ValidatePredictGraspRequest,
          "condition",
          "the prediction was made",
          /*on_pool=*/false,
          [](const v1::PredictGraspRequest& request, v1::PredictGraspResponse* response, CallStop&) {
            ToProto(grasp::PredictGrasp(ToCore(request.condition(), {})), true, response->mutable_prediction());
            return MethodOutcome{1, false};
          }};
}

UnaryMethod<v1::EvaluateConditionsRequest, v1::EvaluateConditionsResponse> EvaluateMethod(int max_batch,
                                                                                         ThreadPool& pool) {
  return {"EvaluateConditions",
          [](const v1::EvaluateConditionsRequest& request) { return static_cast<long>(request.conditions_size()); },
          [](const v1::EvaluateConditionsRequest& request) {
            const ConditionDefaults defaults = DefaultsOf(request.options());
            double seconds = 0.0;
            for (const v1::BatchCondition& c : request.conditions()) {
              seconds += EstimatedSolveSeconds(SolveShapeOf(c.condition(), defaults));
            }
            return seconds;
          },
          [max_batch](const v1::EvaluateConditionsRequest& request) { return ValidateBatchRequest(request, max_batch); },
          "",
          "the batch was solved",
          /*on_pool=*/true,
          [&pool](const v1::EvaluateConditionsRequest& request, v1::EvaluateConditionsResponse* response,
                  CallStop& stop) {
            // The pool's thread that runs this takes part in the batch's parallel loop.
            BatchOutcome outcome = EvaluateBatch(request, pool, std::ref(stop));
            if (!outcome.stopped) response->Swap(&outcome.response);
            return MethodOutcome{outcome.solved, outcome.stopped};
          }};
}

UnaryMethod<v1::SweepGripForceRequest, v1::SweepGripForceResponse> SweepMethod() {
  return {"SweepGripForce",
          [](const v1::SweepGripForceRequest& request) { return static_cast<long>(request.grip_forces_n_size()); },
          [](const v1::SweepGripForceRequest& request) {
            ConditionDefaults at_a_grip_force;  // every point of a sweep is at one
            at_a_grip_force.grip_force_n = 1.0;
            return request.grip_forces_n_size() * EstimatedSolveSeconds(SolveShapeOf(request.condition(), at_a_grip_force));
          },
          ValidateSweepRequest,
          "condition",
          "the sweep was solved",
          /*on_pool=*/true,  // up to 1,000 constrained solves (a soft-finger sweep: over a second)
          [](const v1::SweepGripForceRequest& request, v1::SweepGripForceResponse* response, CallStop& stop) {
            const std::vector<double> grips(request.grip_forces_n().begin(), request.grip_forces_n().end());
            const std::optional<std::vector<Prediction>> sweep =
                grasp::SweepGripForce(ToCore(request.condition(), {}), grips, std::ref(stop));
            if (!sweep) return MethodOutcome{0, true};
            for (const Prediction& p : *sweep) ToProto(p, true, response->add_predictions());
            return MethodOutcome{request.grip_forces_n_size(), false};
          }};
}

UnaryMethod<v1::FitWeightsRequest, v1::FitWeightsResponse> FitMethod(int max_batch, ThreadPool& pool) {
  return {"FitWeights",
          [](const v1::FitWeightsRequest& request) { return static_cast<long>(request.conditions_size()); },
          [](const v1::FitWeightsRequest& request) {
            // Every evaluation of every start predicts every condition (minimum torque).
            const ConditionDefaults defaults = DefaultsOf(request.options());
            double per_evaluation_s = 0.0;
            for (const v1::BatchCondition& c : request.conditions()) {
              per_evaluation_s += EstimatedSolveSeconds(SolveShapeOf(c.condition(), defaults));
            }
            return per_evaluation_s * static_cast<double>(FitStarts(request) * (FitEvaluationsPerStart(request) + 1));
          },
          [max_batch](const v1::FitWeightsRequest& request) { return ValidateFitWeightsRequest(request, max_batch); },
          "",  // FitWeightsFromRequest names the whole path ("conditions[3].condition...")
          "the fit finished",
          /*on_pool=*/true,  // seconds of work; each evaluation's predictions spread over the pool
          [&pool](const v1::FitWeightsRequest& request, v1::FitWeightsResponse* response, CallStop& stop) {
            FitOutcome outcome = FitWeightsFromRequest(request, pool, std::ref(stop));
            if (!outcome.stopped) response->Swap(&outcome.response);
            return MethodOutcome{outcome.stopped ? 0 : request.conditions_size(), outcome.stopped};
          }};
}

UnaryMethod<v1::ComputeValidFocusMapRequest, v1::ComputeValidFocusMapResponse> FocusMapMethod() {
  return {"ComputeValidFocusMap",
          // Its response holds a byte or so per cell: a thousand cells count as one condition.
          [](const v1::ComputeValidFocusMapRequest& request) {
            const FocusGrid grid = ToCore(request.grid(), request.has_grid());
            return std::max(1L, static_cast<long>(grid.u_count) * grid.v_count / 1000);
          },
          nullptr,  // (on gRPC's thread)
          ValidateFocusMapRequest,
          "",
          "the map was computed",
          /*on_pool=*/false,
          [](const v1::ComputeValidFocusMapRequest& request, v1::ComputeValidFocusMapResponse* response,
             CallStop& stop) {
            Warnings normalised;  // the map has no warnings: a normal made unit changes nothing it shows
            const TripodContacts contacts = ToCore(request.contacts(), &normalised);
            const std::optional<ValidFocusMap> map =
                grasp::ComputeValidFocusMap(contacts, ToCore(request.grid(), request.has_grid()), std::ref(stop));
            if (!map) return MethodOutcome{0, true};
            ToProto(*map, response);
            return MethodOutcome{0, false};
          }};
}

}  // namespace

// One call in flight: the reactor gRPC drives. It holds the call's admission ticket until gRPC is
// done with the call (the response sent, or the call cancelled), then deletes itself. It owns the
// request's bytes until they are parsed, and the parsed request and the response until then.
class GraspServiceImpl::Call final : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
 public:
  // `on_request` runs once the request's bytes have arrived (true) or the call ended without
  // them (false).
  Call(grpc::CallbackServerContext* call_context, const char* method_name, std::function<void(Call*, bool)> on_request)
      : context(call_context), method(method_name), started_s(NowSeconds()), stop(call_context),
        on_request_(std::move(on_request)) {}
  void ReadRequest() { StartRead(&request_bytes); }
  void OnReadDone(bool ok) override { on_request_(this, ok); }
  void OnDone() override { delete this; }

  grpc::CallbackServerContext* const context;
  const char* const method;
  // The work it claims, known once the request is parsed (0 until then, in the log).
  long units{0};
  const double started_s;
  CallStop stop;
  std::optional<AdmissionControl::Ticket> ticket;
  // Its place in the pool's backlog, from admission until its work is done (pool methods only).
  std::optional<PoolBacklog::Ticket> backlog;
  grpc::ByteBuffer request_bytes;
  grpc::ByteBuffer response_bytes;
  std::unique_ptr<google::protobuf::Message> request;
  std::unique_ptr<google::protobuf::Message> response;

 private:
  std::function<void(Call*, bool)> on_request_;
};

GraspServiceImpl::GraspServiceImpl(Options options, ThreadPool& pool, ServiceMetrics* metrics)
    : options_(options),
      pool_(pool),
      metrics_(metrics),
      admission_(options.max_in_flight),
      backlog_(pool.size()),
      predict_(PredictMethod()),
      evaluate_(EvaluateMethod(options.max_batch, pool)),
      sweep_(SweepMethod()),
      fit_(FitMethod(options.max_batch, pool)),
      focus_map_(FocusMapMethod()) {
  AddUnaryMethod(predict_);
  AddUnaryMethod(evaluate_);
  AddUnaryMethod(sweep_);
  AddUnaryMethod(fit_);
  AddUnaryMethod(focus_map_);
}

template <typename Request, typename Response>
void GraspServiceImpl::AddUnaryMethod(const UnaryMethod<Request, Response>& method) {
  method_paths_.push_back(std::string("/") + v1::GraspService::service_full_name() + "/" + method.name);
  const int index = static_cast<int>(method_paths_.size()) - 1;
  // Registered as a stream: gRPC reads no message of a stream before the handler asks for it.
  AddMethod(new grpc::internal::RpcServiceMethod(method_paths_.back().c_str(),
                                                 grpc::internal::RpcMethod::BIDI_STREAMING, nullptr));
  MarkMethodRawCallback(index, new grpc::internal::CallbackBidiHandler<grpc::ByteBuffer, grpc::ByteBuffer>(
                                   [this, &method](grpc::CallbackServerContext* context) {
                                     return Start(method, context);
                                   }));
}

template <typename Request, typename Response>
GraspServiceImpl::Call* GraspServiceImpl::Start(const UnaryMethod<Request, Response>& method,
                                                grpc::CallbackServerContext* context) {
  auto* call = new Call(context, method.name, [this, &method](Call* c, bool arrived) {
    if (!arrived) {
      Finish(c, ErrorStatus(grpc::StatusCode::INVALID_ARGUMENT, "the call ended before its request message arrived",
                            error_reason::kMalformedRequest, {{"type", Request::descriptor()->full_name()}}),
             0);
      return;
    }
    Serve(method, c);
  });
  // On the metadata alone: an unauthenticated call's body is never read.
  if (std::optional<grpc::Status> rejected = CheckBearerToken(context->client_metadata(), options_.auth_token)) {
    Finish(call, *rejected, 0);
    return call;
  }
  call->ReadRequest();
  return call;
}

template <typename Request, typename Response>
void GraspServiceImpl::Serve(const UnaryMethod<Request, Response>& method, Call* call) {
  call->request = std::make_unique<Request>();
  call->response = std::make_unique<Response>();
  auto* request = static_cast<Request*>(call->request.get());
  auto* response = static_cast<Response*>(call->response.get());
  const size_t request_bytes = call->request_bytes.Length();
  const bool parsed = ParseRequest(&call->request_bytes, request);
  call->request_bytes.Clear();  // the parsed request holds it from here
  if (!parsed) {
    const std::string type = Request::descriptor()->full_name();
    Finish(call,
           ErrorStatus(grpc::StatusCode::INVALID_ARGUMENT,
                       "the request is not a valid " + type + ": its " + std::to_string(request_bytes) +
                           " bytes do not parse as one",
                       error_reason::kMalformedRequest, {{"type", type}}),
           0);
    return;
  }
  call->units = method.units(*request);
  // A large request can take longer to arrive and parse than its deadline: nothing more to do.
  if (call->stop()) {
    Finish(call, call->stop.Status(method.done_what), 0);
    return;
  }
  // Before admission: a request over a limit is INVALID_ARGUMENT (never worth retrying), not busy.
  if (const FieldViolations violations = method.validate(*request); !violations.empty()) {
    Finish(call, InvalidArgumentStatus(violations), 0);
    return;
  }
  std::optional<AdmissionControl::Ticket> admitted = admission_.TryAdmit(call->units);
  if (!admitted) {
    const std::string in_flight = std::to_string(admission_.in_flight());
    const std::string units = std::to_string(call->units);
    const std::string limit = std::to_string(admission_.limit());
    RefuseBusy(call, in_flight + " conditions in flight, " + units + " more would pass the limit of " + limit,
               {{"in_flight", in_flight}, {"requested", units}, {"limit", limit}});
    return;
  }
  call->ticket.emplace(std::move(*admitted));
  if (method.on_pool) {
    // Work that could not start soon is refused now, not left to wait (perhaps to its deadline)
    // behind long calls.
    const double to_deadline_s =
        std::chrono::duration<double>(call->context->deadline() - std::chrono::system_clock::now()).count();
    const double max_wait_s = std::min(options_.max_queue_wait_s, to_deadline_s);
    double wait_s = 0.0;
    std::optional<PoolBacklog::Ticket> entered = backlog_.TryEnter(method.estimated_seconds(*request), max_wait_s, &wait_s);
    if (!entered) {
      char wait[32], most[32];
      std::snprintf(wait, sizeof wait, "%.2f", wait_s);
      std::snprintf(most, sizeof most, "%.2f", max_wait_s);
      RefuseBusy(call,
                 std::string("the workers have an estimated ") + wait + " s of work ahead, longer than the " + most +
                     " s this call may wait" + (max_wait_s < options_.max_queue_wait_s ? " (its deadline)" : ""),
                 {{"wait_s", wait}, {"max_wait_s", most}});
      return;
    }
    call->backlog.emplace(std::move(*entered));
  }
  auto work = [this, &method, call, request, response] {
    if (call->backlog) call->backlog->Start();
    MethodOutcome outcome;
    grpc::Status status;
    try {
      if (call->stop()) {
        outcome.stopped = true;
      } else {
        outcome = method.run(*request, response, call->stop);
      }
      if (outcome.stopped) status = call->stop.Status(method.done_what);
    } catch (const GraspError& e) {
      FieldViolations violations;
      for (const RuleViolation& v : e.violations()) {
        violations.push_back({JoinFieldPath(method.core_field_prefix, v.field), v.rule});
      }
      status = InvalidArgumentStatus(violations);
    } catch (const std::exception& e) {
      status = ErrorStatus(grpc::StatusCode::INTERNAL, std::string("internal error: ") + e.what(),
                           error_reason::kInternalError);
    }
    if (status.ok()) status = CheckResponseSize(*response);
    if (status.ok()) status = SerializeResponse(*response, &call->response_bytes);
    call->backlog.reset();  // the workers are done with it
    Finish(call, status, status.ok() ? outcome.solved : 0);
  };
  if (method.on_pool) {
    pool_.Submit(std::move(work));
  } else {
    work();
  }
}

void GraspServiceImpl::RefuseBusy(Call* call, const std::string& why,
                                  const std::map<std::string, std::string>& metadata) {
  const std::string delay_ms = std::to_string(kBusyRetryDelay.count());
  call->context->AddTrailingMetadata(kRetryAfterKey, delay_ms);
  call->context->AddTrailingMetadata(kRetryPushbackKey, delay_ms);
  Finish(call,
         ErrorStatus(grpc::StatusCode::RESOURCE_EXHAUSTED,
                     "server busy: " + why + "; retry after a backoff or on another replica", error_reason::kServerBusy,
                     metadata, kBusyRetryDelay),
         0);
}

grpc::Status GraspServiceImpl::CheckResponseSize(google::protobuf::Message& response) const {
  // gRPC would fail to send it and the client get a bare RESOURCE_EXHAUSTED while the log and the
  // metrics said OK: say it here, where both record what the client receives.
  const size_t bytes = response.ByteSizeLong();
  const size_t limit = static_cast<size_t>(MaxMessageBytes(options_.max_batch));
  if (bytes <= limit) return grpc::Status::OK;
  response.Clear();
  return ErrorStatus(grpc::StatusCode::RESOURCE_EXHAUSTED,
                     "the response would be " + std::to_string(bytes) + " bytes, over the send limit of " +
                         std::to_string(limit) + " bytes: send fewer conditions per call (or shorter ids)",
                     error_reason::kResponseTooLarge,
                     {{"response_bytes", std::to_string(bytes)}, {"limit_bytes", std::to_string(limit)}});
}

void GraspServiceImpl::Finish(Call* call, const grpc::Status& status, int solved) {
  const double latency = NowSeconds() - call->started_s;
  const int code = static_cast<int>(status.error_code());
  if (metrics_ != nullptr) metrics_->RecordCall(call->method, code, latency, status.ok() ? solved : 0);
  LogCall(call->method, static_cast<int>(call->units), latency, code, status.error_message());
  if (status.ok()) {
    call->StartWriteAndFinish(&call->response_bytes, grpc::WriteOptions(), status);
  } else {
    call->Finish(status);
  }
}

}  // namespace grasp::server
