#pragma once
/// @file
/// The server's settings from command-line flags and environment variables (flags win). Pure: the
/// environment comes in as a function, so parsing is testable.

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace grasp::server {

enum class LogFormat { kText, kJson };

struct ServerConfig {
  /// host:port to listen on. Loopback by default; the container image passes 0.0.0.0 explicitly.
  std::string address{"127.0.0.1:50051"};
  /// Worker threads solving batches; 0 means one per core.
  int threads{0};
  /// Largest accepted batch, conditions.
  int max_batch{10000};
  /// Conditions admitted at once over all calls (solving or waiting); calls beyond are refused
  /// with RESOURCE_EXHAUSTED. At least max_batch. The default, two full batches, is about 1 s of
  /// work on 2 cores.
  long max_in_flight{20000};
  /// Longest a call for the worker pool (a batch, sweep or fit) may wait to start, s, estimated
  /// from the work ahead of it; one that would wait longer (or past its deadline) is refused at
  /// once with RESOURCE_EXHAUSTED.
  double max_queue_wait_s{2.0};
  /// Seconds a connection may go without calls before the server closes it (clients reconnect
  /// on their next call): idle connections hold descriptors and memory.
  double max_connection_idle_s{300.0};
  /// grpc.health.v1 Watch streams open at once (about 18 kB each); more are refused with
  /// RESOURCE_EXHAUSTED. Check is never limited.
  int max_health_watches{100};
  /// trace, debug, info, warn, error, critical or off.
  std::string log_level{"info"};
  LogFormat log_format{LogFormat::kText};
  /// Log lines queued for the log's own thread; when the sink (stderr) is slower than the service,
  /// the oldest queued lines are dropped and counted (grasp_log_lines_dropped_total), so that a
  /// stalled reader never stalls a call.
  int log_queue_lines{8192};
  /// host:port of the HTTP/JSON API and the browser viewer (http_gateway.h); empty disables it.
  std::string http_address{"127.0.0.1:8080"};
  /// Threads serving HTTP connections (each waits on its call while the workers solve it).
  int http_threads{8};
  /// Print the HTTP routes as google.api.http rules (YAML, for grpc-gateway) and exit.
  bool print_http_rules{false};
  /// host:port of the Prometheus metrics endpoint; empty disables it.
  std::string metrics_address{"127.0.0.1:9464"};
  /// Seconds that calls in flight get to finish after SIGTERM or SIGINT.
  double grace_period_s{10.0};
  /// Seconds to keep serving (health NOT_SERVING) after the signal before refusing new calls, so
  /// that load balancers notice first.
  double shutdown_delay_s{0.0};
  /// Serve grpc.reflection.v1alpha (for grpcurl).
  bool reflection{true};
  /// When set, the bound port is written to this file once listening (useful with port 0).
  std::string port_file;
  /// TLS: PEM files of the server's certificate chain and private key (both or neither).
  std::string tls_cert_file;
  std::string tls_key_file;
  /// Mutual TLS: PEM file of the CA that client certificates must be signed by (needs TLS).
  std::string tls_client_ca_file;
  /// Bearer-token authentication: a file holding the token (GRASP_AUTH_TOKEN_FILE), or the token
  /// itself in GRASP_AUTH_TOKEN. Every grasp.v1 call must then carry it; health stays open, and
  /// reflection is switched off (it cannot check tokens).
  std::string auth_token_file;
  std::string auth_token;
  /// When set, no server: evaluate this batch file (EvaluateConditionsRequest, proto3 JSON) in
  /// process, print the response as proto3 JSON and exit.
  std::string evaluate_file;
};

/// Request for the usage text.
struct HelpRequested {};

using ParsedConfig = std::variant<ServerConfig, HelpRequested, std::string /* error */>;

/// Parses flags (`--name value` or `--name=value`, with CLI11) over the environment (GRASP_ADDRESS,
/// GRASP_THREADS, GRASP_MAX_BATCH, GRASP_MAX_IN_FLIGHT, GRASP_LOG_LEVEL, GRASP_LOG_FORMAT,
/// GRASP_METRICS_ADDRESS, GRASP_HTTP_ADDRESS, GRASP_HTTP_THREADS, GRASP_GRACE_PERIOD_S,
/// GRASP_SHUTDOWN_DELAY_S, GRASP_REFLECTION, GRASP_PORT_FILE, GRASP_TLS_CERT, GRASP_TLS_KEY,
/// GRASP_TLS_CLIENT_CA, GRASP_AUTH_TOKEN_FILE, GRASP_EVALUATE; GRASP_AUTH_TOKEN is the token
/// itself). An environment value goes through its flag's own validator; an error names the
/// variable.
ParsedConfig ParseServerConfig(
    const std::vector<std::string>& args,
    const std::function<std::optional<std::string>(const std::string&)>& env);

/// The --help text.
std::string ServerUsage();

/// Largest request / response the server accepts / sends for a batch limit, bytes: 4 KiB per
/// condition (a full-hand condition is about 1.3 KB, a response with its Jacobian about 2.5 KB)
/// plus 1 MiB.
int MaxMessageBytes(int max_batch);

/// Largest HTTP request body for a batch limit, bytes: 4 x MaxMessageBytes. proto3 JSON takes 2.0
/// to 2.7 times the bytes of the binary message written compactly, 3.6 to 5.3 times pretty-printed
/// (data/example-batch.json and data/paper-experiment.json), and MaxMessageBytes allows 4 KiB a
/// condition where a condition takes 0.1 to 1.3 KB.
size_t HttpMaxBodyBytes(int max_batch);

}  // namespace grasp::server
