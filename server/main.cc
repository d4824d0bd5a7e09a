// grasp-server: serves grasp.v1.GraspService with health, reflection and Prometheus metrics.
#include <google/protobuf/util/json_util.h>
#include <grpc/support/log.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/server_builder_option.h>
#include <grpcpp/impl/server_builder_plugin.h>
#include <prometheus/exposer.h>
#include <prometheus/registry.h>
#include <sys/resource.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "server/accept_guard.h"
#include "server/batch_evaluation.h"
#include "server/bearer_token.h"
#include "server/call_log.h"
#include "server/error_status.h"
#include "server/grasp_service.h"
#include "server/health_service.h"
#include "server/http_gateway.h"
#include "server/http_mapping.h"
#include "server/metrics_exposer.h"
#include "server/request_validation.h"
#include "server/server_config.h"
#include "server/service_metrics.h"
#include "server/thread_pool.h"
#include "server/tls_certificate.h"

namespace {

using grasp::server::LogField;

constexpr const char* kServiceName = "grasp.v1.GraspService";

// Linking grpc++_reflection registers its plugin with every ServerBuilder from a static
// initializer; this option takes it out again when reflection is switched off.
class WithoutReflection final : public grpc::ServerBuilderOption {
 public:
  void UpdateArguments(grpc::ChannelArguments*) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override {
    std::erase_if(*plugins, [](const auto& p) { return p->name() == "proto_server_reflection"; });
  }
};

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The file's text, refused naming the flag and the file unless it holds a PEM block whose label
// ends with `label` ("CERTIFICATE", "PRIVATE KEY"): gRPC only logs "Invalid cert chain file".
std::string ReadPem(const std::string& flag, const std::string& path, const std::string& label) {
  std::string text;
  try {
    text = ReadFile(path);
  } catch (const std::exception&) {
    throw std::runtime_error(flag + " " + path + ": cannot read it");
  }
  if (text.find(label + "-----") == std::string::npos ||
      text.find("-----BEGIN ") == std::string::npos) {
    throw std::runtime_error(flag + " " + path + ": no PEM " + label + " in it");
  }
  return text;
}

// Plaintext, TLS, or mutual TLS (client certificates required and verified against a CA).
std::shared_ptr<grpc::ServerCredentials> MakeServerCredentials(
    const grasp::server::ServerConfig& c) {
  if (c.tls_cert_file.empty()) return grpc::InsecureServerCredentials();
  grpc::SslServerCredentialsOptions options;
  options.pem_key_cert_pairs.push_back({ReadPem("--tls-key", c.tls_key_file, "PRIVATE KEY"),
                                        ReadPem("--tls-cert", c.tls_cert_file, "CERTIFICATE")});
  // Said at start, so that operators learn it before clients fail their handshakes.
  if (const auto not_after =
          grasp::server::CertificateNotAfter(options.pem_key_cert_pairs.back().cert_chain)) {
    const std::string warning =
        grasp::server::ExpiryWarning(*not_after, std::chrono::system_clock::now());
    if (!warning.empty()) {
      grasp::server::LogWarn("certificate_expiry",
                             {{"file", c.tls_cert_file}, {"certificate", warning}});
    }
  }
  if (!c.tls_client_ca_file.empty()) {
    options.pem_root_certs = ReadPem("--tls-client-ca", c.tls_client_ca_file, "CERTIFICATE");
    options.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  return grpc::SslServerCredentials(options);
}

// --evaluate FILE: the batch in process, the response as proto3 JSON on stdout.
int EvaluateFile(const grasp::server::ServerConfig& config, int threads) {
  std::ifstream in(config.evaluate_file);
  if (!in) {
    std::fprintf(stderr, "grasp-server: cannot read %s\n", config.evaluate_file.c_str());
    return 3;
  }
  std::ostringstream text;
  text << in.rdbuf();
  grasp::v1::EvaluateConditionsRequest request;
  const auto parsed = google::protobuf::util::JsonStringToMessage(text.str(), &request);
  if (!parsed.ok()) {
    std::fprintf(stderr, "grasp-server: %s: %s\n", config.evaluate_file.c_str(),
                 std::string(parsed.message()).c_str());
    return 3;
  }
  const auto violations = grasp::server::ValidateBatchRequest(request, config.max_batch);
  if (!violations.empty()) {
    std::fprintf(stderr, "grasp-server: %s\n",
                 grasp::server::ViolationsMessage(violations).c_str());
    return 3;
  }
  grasp::server::ThreadPool pool(threads);
  const grasp::server::BatchOutcome outcome =
      grasp::server::EvaluateBatch(request, pool, [] { return false; });
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  (void)google::protobuf::util::MessageToJsonString(outcome.response, &json, options);
  std::fputs(json.c_str(), stdout);
  std::fputs("\n", stdout);
  return 0;
}

// gRPC 1.51 stops accepting for good once accept() fails with EMFILE (grpc#20418): take every
// descriptor the hard limit allows, so that it takes far more connections to get there (and the
// accept guard, accept_guard.h, refuses those that would take the last ones).
void RaiseDescriptorLimit() {
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) == 0 && limit.rlim_cur < limit.rlim_max) {
    limit.rlim_cur = limit.rlim_max;
    setrlimit(RLIMIT_NOFILE, &limit);
  }
}

// gRPC's own log lines (a failed TLS handshake, for one) through the service's log: gRPC would
// otherwise write them to stderr itself, synchronously, and stall with it.
void LogGrpc(gpr_log_func_args* args) {
  const std::vector<grasp::server::LogField> fields = {
      {"source",
       std::string(args->file != nullptr ? args->file : "?") + ":" + std::to_string(args->line)},
      {"message", args->message != nullptr ? args->message : ""}};
  if (args->severity == GPR_LOG_SEVERITY_ERROR) {
    grasp::server::LogError("grpc", fields);
  } else {
    grasp::server::LogInfo("grpc", fields);
  }
}

// Serves (or evaluates a file) with the parsed configuration; the process's exit code.
int Run(const grasp::server::ServerConfig& config) {
  const int threads = config.threads > 0
                          ? config.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (!config.evaluate_file.empty()) return EvaluateFile(config, threads);

  // Block the shutdown signals in every thread; one thread waits for them with sigwait, so that
  // Shutdown is never called from a signal handler.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  RaiseDescriptorLimit();
  if (!grasp::server::InstallAcceptGuard()) {
    grasp::server::LogWarn(
        "accept_guard_missing",
        {{"error",
          "accept4 is not this executable's: running out of descriptors would stop "
          "gRPC accepting for good (grpc#20418)"}});
  }
  grasp::server::ThreadPool pool(threads);

  auto registry = std::make_shared<prometheus::Registry>();
  grasp::server::ServiceMetrics metrics(*registry);
  auto dropped_log_lines = std::make_shared<grasp::server::CallbackCounter>(
      "grasp_log_lines_dropped_total",
      "Log lines dropped because stderr took them slower than they came",
      [] { return static_cast<double>(grasp::server::DroppedLogLines()); });
  std::unique_ptr<prometheus::Exposer> exposer;
  if (!config.metrics_address.empty()) {
    try {
      exposer = grasp::server::MakeMetricsExposer(config.metrics_address);
      exposer->RegisterCollectable(registry);
      exposer->RegisterCollectable(dropped_log_lines);
    } catch (const std::exception& e) {
      grasp::server::LogError("metrics_failed",
                              {{"address", config.metrics_address}, {"error", e.what()}});
      return 1;
    }
  }

  std::string auth_token = config.auth_token;
  if (!config.auth_token_file.empty()) {
    try {
      auth_token = grasp::server::ReadTokenFile(config.auth_token_file);
    } catch (const std::exception& e) {
      grasp::server::LogError("auth_failed", {{"error", e.what()}});
      return 1;
    }
  }
  const bool reflection = config.reflection && auth_token.empty();
  grasp::server::GraspServiceImpl service(
      {config.max_batch, auth_token, config.max_in_flight, config.max_queue_wait_s}, pool,
      &metrics);
  // Our own grpc.health.v1 service: gRPC's default one keeps every Watch stream a client opens.
  grpc::EnableDefaultHealthCheckService(false);
  grasp::server::HealthService health(static_cast<std::size_t>(config.max_health_watches));
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  if (!reflection) builder.SetOption(std::make_unique<WithoutReflection>());
  int port = 0;
  std::shared_ptr<grpc::ServerCredentials> credentials;
  try {
    credentials = MakeServerCredentials(config);
  } catch (const std::exception& e) {
    grasp::server::LogError("tls_failed", {{"error", e.what()}});
    return 1;
  }
  // The port goes to PATH.tmp, opened before listening so that a path that cannot be written stops
  // the start, and is renamed over PATH once listening: a failed start leaves PATH as it was, and
  // a reader never sees it half written.
  std::ofstream port_file;
  const std::string port_file_tmp = config.port_file + ".tmp";
  auto port_file_failed = [&] {
    grasp::server::LogError(
        "port_file_failed",
        {{"file", config.port_file}, {"error", "cannot write --port-file " + config.port_file}});
    return 1;
  };
  if (!config.port_file.empty()) {
    port_file.open(port_file_tmp, std::ios::trunc);
    if (!port_file) return port_file_failed();
  }
  // gRPC sets SO_REUSEPORT by default: a second server on the same port would then start and the
  // kernel would split the connections between the two. Without it the second fails to listen.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  // Connections cost descriptors and memory only while they are used: one that never finishes its
  // handshake is closed after 20 s (gRPC's default: 120 s), one without calls after
  // --max-connection-idle (clients reconnect on their next call), and a peer that is gone is found
  // by a keepalive ping every 2 min (answered within 20 s).
  builder.AddChannelArgument(GRPC_ARG_SERVER_HANDSHAKE_TIMEOUT_MS, 20000);
  builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_IDLE_MS,
                             static_cast<int>(config.max_connection_idle_s * 1000));
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, 120000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 20000);
  builder.AddListeningPort(config.address, credentials, &port);
  builder.SetMaxReceiveMessageSize(grasp::server::MaxMessageBytes(config.max_batch));
  builder.SetMaxSendMessageSize(grasp::server::MaxMessageBytes(config.max_batch));
  builder.RegisterService(&service);
  builder.RegisterService(&health);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    if (port_file.is_open()) std::remove(port_file_tmp.c_str());
    grasp::server::LogError("listen_failed", {{"address", config.address},
                                              {"error", "cannot listen on " + config.address +
                                                            " (in use by another process, or not "
                                                            "an address of this host)"}});
    return 1;
  }
  // The HTTP/JSON API calls this very server in process: the same authentication, limits,
  // admission, deadlines, metrics and logs as a gRPC call.
  std::unique_ptr<grasp::server::HttpGateway> http;
  int http_port = 0;
  if (!config.http_address.empty()) {
    grpc::ChannelArguments arguments;
    arguments.SetMaxReceiveMessageSize(grasp::server::MaxMessageBytes(config.max_batch));
    arguments.SetMaxSendMessageSize(grasp::server::MaxMessageBytes(config.max_batch));
    grasp::server::HttpGateway::Options http_options;
    http_options.address = config.http_address;
    http_options.tls_cert_file = config.tls_cert_file;
    http_options.tls_key_file = config.tls_key_file;
    http_options.tls_client_ca_file = config.tls_client_ca_file;
    http_options.auth_token = auth_token;
    http_options.max_body_bytes = grasp::server::HttpMaxBodyBytes(config.max_batch);
    http_options.threads = config.http_threads;
    http = std::make_unique<grasp::server::HttpGateway>(http_options,
                                                        server->InProcessChannel(arguments));
    try {
      http_port = http->Bind();
    } catch (const std::exception& e) {
      if (port_file.is_open()) std::remove(port_file_tmp.c_str());
      grasp::server::LogError("http_failed",
                              {{"address", config.http_address}, {"error", e.what()}});
      server->Shutdown();
      return 1;
    }
    http->Start();
  }
  health.SetServingStatus("", true);
  health.SetServingStatus(kServiceName, true);
  if (port_file.is_open()) {
    port_file << port << "\n";
    port_file.close();
    if (!port_file || std::rename(port_file_tmp.c_str(), config.port_file.c_str()) != 0) {
      server->Shutdown();
      return port_file_failed();
    }
  }
  grasp::server::LogInfo("listening",
                         {{"address", config.address},
                          {"port", std::to_string(port), false},
                          {"threads", std::to_string(threads), false},
                          {"max_batch", std::to_string(config.max_batch), false},
                          {"max_in_flight", std::to_string(config.max_in_flight), false},
                          {"http", config.http_address},
                          {"http_port", std::to_string(http_port), false},
                          {"metrics", config.metrics_address},
                          {"reflection", reflection ? "true" : "false"},
                          {"auth", auth_token.empty() ? "none" : "bearer token"},
                          {"tls", config.tls_cert_file.empty()        ? "off"
                                  : config.tls_client_ca_file.empty() ? "tls"
                                                                      : "mutual"}});

  std::thread drainer([&] {
    int signal = 0;
    sigwait(&signals, &signal);
    grasp::server::LogInfo("draining",
                           {{"signal", signal == SIGTERM ? "SIGTERM" : "SIGINT"},
                            {"grace_period_s", std::to_string(config.grace_period_s), false}});
    health.SetServingStatus(false);
    if (config.shutdown_delay_s > 0) {
      std::this_thread::sleep_for(std::chrono::duration<double>(config.shutdown_delay_s));
    }
    health.FinishWatches();  // (Shutdown would wait for the open Watch streams to its deadline)
    const auto deadline = std::chrono::system_clock::now() +
                          std::chrono::duration_cast<std::chrono::system_clock::duration>(
                              std::chrono::duration<double>(config.grace_period_s));
    // The HTTP calls first: the gateway answers new requests 503 itself and its calls in flight
    // finish (the in-process channel's calls would not survive Shutdown), within the same grace.
    if (http && !http->Drain(deadline)) {
      grasp::server::LogWarn("http_drain_incomplete",
                             {{"error", "HTTP calls still in flight at the grace period's end"}});
    }
    // Refuses new calls at once, lets calls in flight finish until the deadline, then cancels them.
    server->Shutdown(deadline);
  });
  server->Wait();
  drainer.join();
  // Connections still open (idle in keep-alive, or sending slowly) are not waited for past 1 s.
  if (http && !http->Stop(std::chrono::milliseconds(1000))) {
    grasp::server::LogInfo("http_connections_left",
                           {{"note", "idle or slow HTTP connections closed by the exit"}});
  }
  grasp::server::LogInfo(
      "stopped", {{"connections_refused_for_descriptors",
                   std::to_string(grasp::server::ConnectionsRefusedForDescriptors()), false}});
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  const grasp::server::ParsedConfig parsed = grasp::server::ParseServerConfig(
      args, [](const std::string& name) -> std::optional<std::string> {
        const char* value = std::getenv(name.c_str());
        if (value == nullptr) return std::nullopt;
        return std::string(value);
      });
  if (std::holds_alternative<grasp::server::HelpRequested>(parsed)) {
    std::fputs(grasp::server::ServerUsage().c_str(), stdout);
    return 0;
  }
  if (const auto* error = std::get_if<std::string>(&parsed)) {
    std::fprintf(stderr, "grasp-server: %s\n", error->c_str());
    return 2;
  }
  const auto& config = std::get<grasp::server::ServerConfig>(parsed);
  if (config.print_http_rules) {
    std::fputs(grasp::server::HttpRulesYaml().c_str(), stdout);
    return 0;
  }
  grasp::server::ConfigureLogging(config.log_level, config.log_format, config.log_queue_lines);
  gpr_set_log_function(&LogGrpc);
  const int code = Run(config);
  // The log's last lines ("stopped") are written before the process leaves, unless stderr takes
  // nothing (a pipe nobody reads): then the process leaves without them rather than hang.
  if (!grasp::server::StopLogging(std::chrono::seconds(2))) {
    std::fflush(stdout);  // --evaluate's result; _Exit flushes nothing
    std::_Exit(code);
  }
  return code;
}
