#include "server/grasp_service.h"

#include <google/protobuf/arena.h>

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

#include "server/bearer_token.h"
#include "server/call_log.h"
#include "server/call_stop.h"
#include "server/error_status.h"
#include "server/server_config.h"
#include "server/short_call_arena.h"
#include "server/unary_methods.h"

namespace grasp::server {
namespace {

// The request's bytes (consumed) parsed into `request`; false when they are not a message of its
// type.
bool ParseRequest(grpc::ByteBuffer* raw, google::protobuf::Message* request) {
  return grpc::SerializationTraits<google::protobuf::Message>::Deserialize(raw, request).ok();
}

grpc::Status SerializeResponse(const google::protobuf::Message& response, grpc::ByteBuffer* raw) {
  bool own_buffer = false;
  const grpc::Status status =
      grpc::SerializationTraits<google::protobuf::Message>::Serialize(response, raw, &own_buffer);
  if (status.ok()) return status;
  return ErrorStatus(grpc::StatusCode::INTERNAL,
                     "internal error: the response did not serialise: " + status.error_message(),
                     error_reason::kInternalError);
}

double NowSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

// One call in flight: the reactor gRPC drives. It holds the call's admission ticket until gRPC is
// done with the call (the response sent, or the call cancelled), then deletes itself. It owns the
// request's bytes until they are parsed, and the parsed request and the response until then.
class GraspServiceImpl::Call final
    : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
 public:
  // `on_request` runs once the request's bytes have arrived (true) or the call ended without
  // them (false).
  Call(grpc::CallbackServerContext* call_context, const char* method_name,
       std::function<void(Call*, bool)> on_request)
      : context(call_context),
        method(method_name),
        started_s(NowSeconds()),
        stop(call_context),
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
  // For work run on gRPC's thread (short calls): the request and response live on this arena, one
  // block instead of an allocation per message and repeated field. Work for the pool keeps them on
  // the heap, in `heap_request` and `heap_response`, where the domain call's own response is
  // swapped in without a copy.
  std::optional<google::protobuf::Arena> arena;
  std::unique_ptr<google::protobuf::Message> heap_request;
  std::unique_ptr<google::protobuf::Message> heap_response;

 private:
  std::function<void(Call*, bool)> on_request_;
};

GraspServiceImpl::GraspServiceImpl(Options options, ThreadPool& pool, ServiceMetrics* metrics)
    : options_(options),
      pool_(pool),
      metrics_(metrics),
      admission_(options.max_in_flight),
      backlog_(pool.size()),
      methods_(options.max_batch, pool) {
  methods_.ForEach([this](const auto& method) { AddUnaryMethod(method); });
}

template <typename Request, typename Response>
void GraspServiceImpl::AddUnaryMethod(const UnaryMethod<Request, Response>& method) {
  method_paths_.push_back(std::string("/") + v1::GraspService::service_full_name() + "/" +
                          method.name);
  const int index = static_cast<int>(method_paths_.size()) - 1;
  // Registered as a stream: gRPC reads no message of a stream before the handler asks for it.
  AddMethod(new grpc::internal::RpcServiceMethod(
      method_paths_.back().c_str(), grpc::internal::RpcMethod::BIDI_STREAMING, nullptr));
  MarkMethodRawCallback(index,
                        new grpc::internal::CallbackBidiHandler<grpc::ByteBuffer, grpc::ByteBuffer>(
                            [this, &method](grpc::CallbackServerContext* context) {
                              return Start(method, context);
                            }));
}

template <typename Request, typename Response>
GraspServiceImpl::Call* GraspServiceImpl::Start(const UnaryMethod<Request, Response>& method,
                                                grpc::CallbackServerContext* context) {
  auto* call = new Call(context, method.name, [this, &method](Call* c, bool arrived) {
    if (!arrived) {
      Finish(c,
             ErrorStatus(grpc::StatusCode::INVALID_ARGUMENT,
                         "the call ended before its request message arrived",
                         error_reason::kMalformedRequest,
                         {{"type", Request::descriptor()->full_name()}}),
             0);
      return;
    }
    Serve(method, c);
  });
  // On the metadata alone: an unauthenticated call's body is never read.
  if (std::optional<grpc::Status> rejected =
          CheckBearerToken(context->client_metadata(), options_.auth_token)) {
    Finish(call, *rejected, 0);
    return call;
  }
  call->ReadRequest();
  return call;
}

template <typename Request, typename Response>
void GraspServiceImpl::Serve(const UnaryMethod<Request, Response>& method, Call* call) {
  if (!method.on_pool) call->arena.emplace(ShortCallArenaOptions());
  google::protobuf::Arena* arena = call->arena ? &*call->arena : nullptr;
  auto* request = google::protobuf::Arena::CreateMessage<Request>(arena);
  auto* response = google::protobuf::Arena::CreateMessage<Response>(arena);
  if (arena == nullptr) {
    call->heap_request.reset(request);
    call->heap_response.reset(response);
  }
  const size_t request_bytes = call->request_bytes.Length();
  const bool parsed = ParseRequest(&call->request_bytes, request);
  call->request_bytes.Clear();  // the parsed request holds it from here
  if (!parsed) {
    Finish(call, MalformedRequestStatus(Request::descriptor()->full_name(), request_bytes), 0);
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
    RefuseBusy(
        call,
        in_flight + " conditions in flight, " + units + " more would pass the limit of " + limit,
        {{"in_flight", in_flight}, {"requested", units}, {"limit", limit}});
    return;
  }
  call->ticket.emplace(std::move(*admitted));
  if (method.on_pool) {
    // Work that could not start soon is refused now, not left to wait (perhaps to its deadline)
    // behind long calls.
    const double to_deadline_s =
        std::chrono::duration<double>(call->context->deadline() - std::chrono::system_clock::now())
            .count();
    const double max_wait_s = std::min(options_.max_queue_wait_s, to_deadline_s);
    double wait_s = 0.0;
    std::optional<PoolBacklog::Ticket> entered =
        backlog_.TryEnter(method.estimated_seconds(*request), max_wait_s, &wait_s);
    if (!entered) {
      char wait[32], most[32];
      std::snprintf(wait, sizeof wait, "%.2f", wait_s);
      std::snprintf(most, sizeof most, "%.2f", max_wait_s);
      RefuseBusy(call,
                 std::string("the workers have an estimated ") + wait +
                     " s of work ahead, longer than the " + most + " s this call may wait" +
                     (max_wait_s < options_.max_queue_wait_s ? " (its deadline)" : ""),
                 {{"wait_s", wait}, {"max_wait_s", most}});
      return;
    }
    call->backlog.emplace(std::move(*entered));
  }
  auto work = [this, &method, call, request, response] {
    if (call->backlog) call->backlog->Start();
    MethodOutcome outcome;
    grpc::Status status;
    if (call->stop()) {
      outcome.stopped = true;
    } else {
      status = RunUnaryMethod(method, *request, response, std::ref(call->stop), &outcome);
    }
    if (outcome.stopped) status = call->stop.Status(method.done_what);
    // A long call's response can be large: its size is checked before it is serialised (beyond
    // 2 GB it would not serialise at all). A short call's is checked on its bytes, its size not
    // worked out twice.
    if (status.ok() && method.on_pool) status = CheckResponseSize(response->ByteSizeLong());
    if (status.ok()) status = SerializeResponse(*response, &call->response_bytes);
    if (status.ok() && !method.on_pool) status = CheckResponseSize(call->response_bytes.Length());
    if (!status.ok()) call->response_bytes.Clear();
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
                     "server busy: " + why + "; retry after a backoff or on another replica",
                     error_reason::kServerBusy, metadata, kBusyRetryDelay),
         0);
}

grpc::Status GraspServiceImpl::CheckResponseSize(size_t bytes) const {
  // gRPC would fail to send it and the client get a bare RESOURCE_EXHAUSTED while the log and the
  // metrics said OK: say it here, where both record what the client receives.
  const size_t limit = static_cast<size_t>(MaxMessageBytes(options_.max_batch));
  if (bytes <= limit) return grpc::Status::OK;
  return ErrorStatus(
      grpc::StatusCode::RESOURCE_EXHAUSTED,
      "the response would be " + std::to_string(bytes) + " bytes, over the send limit of " +
          std::to_string(limit) + " bytes: send fewer conditions per call (or shorter ids)",
      error_reason::kResponseTooLarge,
      {{"response_bytes", std::to_string(bytes)}, {"limit_bytes", std::to_string(limit)}});
}

void GraspServiceImpl::Finish(Call* call, const grpc::Status& status, int solved) {
  const double latency = NowSeconds() - call->started_s;
  const int code = static_cast<int>(status.error_code());
  if (metrics_ != nullptr)
    metrics_->RecordCall(call->method, code, latency, status.ok() ? solved : 0);
  LogCall(call->method, static_cast<int>(call->units), latency, code, status.error_message());
  if (status.ok()) {
    call->StartWriteAndFinish(&call->response_bytes, grpc::WriteOptions(), status);
  } else {
    call->Finish(status);
  }
}

}  // namespace grasp::server
