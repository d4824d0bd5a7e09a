#include "server/local_engine.h"

#include <algorithm>
#include <functional>
#include <optional>
#include <thread>
#include <utility>

#include "server/error_status.h"
#include "server/unary_methods.h"

namespace grasp::server {
namespace {

int PoolThreads(int threads) {
  return threads > 0 ? threads
                     : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

LocalAnswer AnswerOf(const grpc::Status& status) {
  return {
      static_cast<int>(status.error_code()), status.error_message(), status.error_details(), {}};
}

}  // namespace

LocalEngine::LocalEngine(int threads, int max_batch)
    : pool_(PoolThreads(threads)), methods_(max_batch, pool_) {}

LocalAnswer LocalEngine::Call(std::string_view method, const std::string& request) {
  std::optional<LocalAnswer> answer;
  methods_.ForEach([&](const auto& m) {
    if (!answer && method == m.name) answer = Serve(m, request);
  });
  if (answer) return std::move(*answer);
  return AnswerOf(
      grpc::Status(grpc::StatusCode::UNIMPLEMENTED,
                   "grasp.v1.GraspService has no method \"" + std::string(method) + "\""));
}

template <typename Request, typename Response>
LocalAnswer LocalEngine::Serve(const UnaryMethod<Request, Response>& method,
                               const std::string& request_bytes) {
  Request request;
  if (!request.ParseFromString(request_bytes)) {
    return AnswerOf(
        MalformedRequestStatus(Request::descriptor()->full_name(), request_bytes.size()));
  }
  if (const FieldViolations violations = method.validate(request); !violations.empty()) {
    return AnswerOf(InvalidArgumentStatus(violations));
  }
  Response response;
  MethodOutcome outcome;
  // Nothing stops a call in process: the caller waits for it (as a server's call without a
  // deadline).
  const grpc::Status status = RunUnaryMethod(
      method, request, &response, [] { return false; }, &outcome);
  if (!status.ok()) return AnswerOf(status);
  LocalAnswer answer;
  if (!response.SerializeToString(&answer.response)) {
    return AnswerOf(ErrorStatus(grpc::StatusCode::INTERNAL,
                                "internal error: the response did not serialise",
                                error_reason::kInternalError));
  }
  return answer;
}

}  // namespace grasp::server
