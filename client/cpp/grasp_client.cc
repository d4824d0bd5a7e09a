#include "client/cpp/grasp_client.h"

#include <atomic>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include "client/cpp/batch_chunks.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace grasp::client {
namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

int MaxMessageBytes(int chunk_size) {
  // The server's own rule: 4 KiB per condition plus 1 MiB.
  const long bytes = 4096L * std::max(chunk_size, 1) + (1L << 20);
  return static_cast<int>(std::min<long>(bytes, 1L << 30));
}

}  // namespace

std::shared_ptr<grpc::ChannelCredentials> MakeChannelCredentials(const TlsOptions& tls) {
  if (!tls.enabled) return grpc::InsecureChannelCredentials();
  grpc::SslCredentialsOptions ssl;
  if (!tls.ca_file.empty()) ssl.pem_root_certs = ReadFile(tls.ca_file);
  if (tls.cert_file.empty() != tls.key_file.empty()) {
    throw std::runtime_error("TLS: give both the client certificate and its key, or neither");
  }
  if (!tls.cert_file.empty()) {
    ssl.pem_cert_chain = ReadFile(tls.cert_file);
    ssl.pem_private_key = ReadFile(tls.key_file);
  }
  return grpc::SslCredentials(ssl);
}

GraspClient::GraspClient(ClientOptions options) : options_(std::move(options)) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(MaxMessageBytes(options_.chunk_size));
  args.SetMaxSendMessageSize(MaxMessageBytes(options_.chunk_size));
  args.SetLoadBalancingPolicyName("round_robin");
  channel_ = grpc::CreateCustomChannel(options_.address, MakeChannelCredentials(options_.tls), args);
  stub_ = v1::GraspService::NewStub(channel_);
}

void GraspClient::PrepareContext(grpc::ClientContext* context) const {
  if (!options_.bearer_token.empty()) context->AddMetadata("authorization", "Bearer " + options_.bearer_token);
}

grpc::Status GraspClient::WithRetries(const std::function<grpc::Status(grpc::ClientContext*)>& call) {
  auto backoff = options_.initial_backoff;
  grpc::Status status;
  for (int attempt = 1;; ++attempt) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + options_.deadline);
    PrepareContext(&context);
    status = call(&context);
    if (status.error_code() != grpc::StatusCode::UNAVAILABLE || attempt >= options_.max_attempts) {
      return status;
    }
    std::this_thread::sleep_for(backoff);
    backoff *= 2;
  }
}

grpc::Status GraspClient::PredictGrasp(const v1::PredictGraspRequest& request,
                                       v1::PredictGraspResponse* response) {
  return WithRetries([&](grpc::ClientContext* context) {
    return stub_->PredictGrasp(context, request, response);
  });
}

grpc::Status GraspClient::EvaluateConditions(const v1::EvaluateConditionsRequest& request,
                                             v1::EvaluateConditionsResponse* response,
                                             const ProgressCallback& progress) {
  const std::vector<v1::EvaluateConditionsRequest> chunks = SplitBatch(request, options_.chunk_size);
  std::vector<v1::EvaluateConditionsResponse> results(chunks.size());
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::mutex mutex;
  grpc::Status first_error;
  int done = 0;
  auto worker = [&] {
    for (int k = next.fetch_add(1); k < static_cast<int>(chunks.size()) && !failed;
         k = next.fetch_add(1)) {
      const grpc::Status status = WithRetries([&](grpc::ClientContext* context) {
        results[k].Clear();
        return stub_->EvaluateConditions(context, chunks[k], &results[k]);
      });
      std::lock_guard lock(mutex);
      if (!status.ok()) {
        if (!failed.exchange(true)) {
          first_error = grpc::Status(status.error_code(),
                                     "chunk " + std::to_string(k + 1) + " of " +
                                         std::to_string(chunks.size()) + ": " + status.error_message(),
                                     status.error_details());
        }
        return;
      }
      ++done;
      if (progress) progress(done, static_cast<int>(chunks.size()));
    }
  };
  const int threads = std::max(1, std::min<int>(options_.max_in_flight, static_cast<int>(chunks.size())));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (failed) return first_error;
  *response = chunks.size() == 1 ? std::move(results.front()) : MergeResponses(results);
  return grpc::Status::OK;
}

grpc::Status GraspClient::CheckHealth(const std::string& service, bool* serving) {
  auto health = grpc::health::v1::Health::NewStub(channel_);
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  const grpc::Status status = WithRetries([&](grpc::ClientContext* context) {
    return health->Check(context, request, &response);
  });
  *serving = status.ok() && response.status() == grpc::health::v1::HealthCheckResponse::SERVING;
  return status;
}

}  // namespace grasp::client
