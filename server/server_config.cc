#include "server/server_config.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>
#include <memory>

namespace grasp::server {
namespace {

/// A flag's environment variable. Not CLI11's envname(): that reads the real environment with
/// getenv, and ParseServerConfig takes its environment as a function, so that tests can pass one.
struct EnvBinding {
  CLI::Option* option;
  std::string env;
};

/// The server's flags bound to a config; one definition for parsing, the environment and --help.
struct ServerFlags {
  CLI::App app{"grasp-server"};
  std::vector<EnvBinding> env;
};

/// host:port (or empty when `empty_disables`): a ':' and, after the last one, a port in
/// 0..65535 (0: any free port). gRPC would otherwise listen on 99999 wrapped to another port.
CLI::Validator HostPort(bool empty_disables) {
  return CLI::Validator(
      [empty_disables](std::string& value) -> std::string {
        if (empty_disables && value.empty()) return "";
        if (value.starts_with("unix:") || value.starts_with("unix-abstract:"))
          return "";  // gRPC's own schemes
        const std::size_t colon = value.rfind(':');
        const std::string expected =
            std::string("expected host:port") + (empty_disables ? " or empty" : "");
        if (colon == std::string::npos) return expected + ", got \"" + value + "\"";
        const std::string port = value.substr(colon + 1);
        const bool digits =
            !port.empty() && port.size() <= 5 &&
            std::all_of(port.begin(), port.end(), [](unsigned char c) { return std::isdigit(c); });
        if (!digits || std::stoi(port) > 65535) {
          return expected + " with a port in 0..65535, got \"" + value + "\"";
        }
        return "";
      },
      empty_disables ? "HOST:PORT or empty" : "HOST:PORT");
}

/// Finite seconds in [0, max_s]; CLI::Range alone lets NaN through (no comparison fails for it).
CLI::Validator Seconds(double max_s) {
  return CLI::Validator(
      [max_s](std::string& value) -> std::string {
        double v = 0.0;
        if (!CLI::detail::lexical_cast(value, v) || !std::isfinite(v) || v < 0.0 || v > max_s) {
          return "expected seconds in 0.." + CLI::detail::to_string(max_s) + ", got \"" + value +
                 "\"";
        }
        return "";
      },
      "SECONDS in [0 - " + CLI::detail::to_string(max_s) + "]");
}

std::unique_ptr<ServerFlags> DefineFlags(ServerConfig& c) {
  auto flags = std::make_unique<ServerFlags>();
  CLI::App& app = flags->app;
  // As before CLI11: a flag given twice takes its last value.
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  auto add = [&](const std::string& name, const char* env, auto& variable,
                 const std::string& help) {
    CLI::Option* option = app.add_option("--" + name, variable, help);
    flags->env.push_back({option, env});
    return option;
  };
  add("address", "GRASP_ADDRESS", c.address, "host:port to listen on")
      ->check(HostPort(false))
      ->capture_default_str();
  add("threads", "GRASP_THREADS", c.threads, "worker threads for batches, 0 = one per core")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  add("max-batch", "GRASP_MAX_BATCH", c.max_batch, "largest accepted batch in conditions")
      ->check(CLI::Range(1, 500000))
      ->capture_default_str();
  add("max-in-flight", "GRASP_MAX_IN_FLIGHT", c.max_in_flight,
      "conditions admitted at once over all calls; beyond: RESOURCE_EXHAUSTED")
      ->check(CLI::Range(1L, 100000000L))
      ->capture_default_str();
  add("max-queue-wait", "GRASP_MAX_QUEUE_WAIT", c.max_queue_wait_s,
      "longest a batch, sweep or fit may wait for the workers, s (estimated); beyond: "
      "RESOURCE_EXHAUSTED")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  add("max-connection-idle", "GRASP_MAX_CONNECTION_IDLE", c.max_connection_idle_s,
      "seconds a connection may go without calls before the server closes it")
      ->check(CLI::Range(1.0, 86400.0))
      ->capture_default_str();
  add("max-health-watches", "GRASP_MAX_HEALTH_WATCHES", c.max_health_watches,
      "grpc.health.v1 Watch streams open at once; beyond: RESOURCE_EXHAUSTED (Check is never "
      "limited)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  add("log-level", "GRASP_LOG_LEVEL", c.log_level, "trace|debug|info|warn|error|critical|off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  add("log-format", "GRASP_LOG_FORMAT", c.log_format, "text|json")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, LogFormat>{{"text", LogFormat::kText}, {"json", LogFormat::kJson}}))
      ->default_str(c.log_format == LogFormat::kJson ? "json" : "text");
  add("log-queue-lines", "GRASP_LOG_QUEUE_LINES", c.log_queue_lines,
      "log lines queued for stderr; when full the oldest are dropped (and counted), never waited "
      "for")
      ->check(CLI::Range(16, 65536))
      ->capture_default_str();  // spdlog allocates ~400 B per line up front
  add("http-address", "GRASP_HTTP_ADDRESS", c.http_address,
      "host:port of the HTTP/JSON API and the browser viewer, empty to disable")
      ->check(HostPort(true))
      ->capture_default_str();
  add("http-threads", "GRASP_HTTP_THREADS", c.http_threads,
      "threads serving HTTP connections (each waits on its call)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_flag("--print-http-rules", c.print_http_rules,
               "print the HTTP routes as google.api.http rules (YAML, for grpc-gateway) and exit");
  add("metrics-address", "GRASP_METRICS_ADDRESS", c.metrics_address,
      "host:port of the Prometheus endpoint, empty to disable")
      ->check(HostPort(true))
      ->capture_default_str();
  add("grace-period", "GRASP_GRACE_PERIOD_S", c.grace_period_s,
      "seconds calls in flight get to finish after SIGTERM")
      ->check(Seconds(3600.0))
      ->capture_default_str();
  add("shutdown-delay", "GRASP_SHUTDOWN_DELAY_S", c.shutdown_delay_s,
      "seconds to keep serving as NOT_SERVING before refusing calls")
      ->check(Seconds(3600.0))
      ->capture_default_str();
  add("reflection", "GRASP_REFLECTION", c.reflection, "true|false: serve gRPC reflection")
      ->check(CLI::IsMember({"true", "false", "1", "0"}))
      ->default_str(c.reflection ? "true" : "false");
  add("port-file", "GRASP_PORT_FILE", c.port_file,
      "write the bound port to this file once listening");
  add("tls-cert", "GRASP_TLS_CERT", c.tls_cert_file,
      "PEM certificate chain of the server: serve TLS (with --tls-key)");
  add("tls-key", "GRASP_TLS_KEY", c.tls_key_file, "PEM private key of the server's certificate");
  add("tls-client-ca", "GRASP_TLS_CLIENT_CA", c.tls_client_ca_file,
      "mutual TLS: require client certificates signed by this PEM CA");
  add("auth-token-file", "GRASP_AUTH_TOKEN_FILE", c.auth_token_file,
      "require 'authorization: Bearer <token>' on every grasp.v1 call (the token in this file;\n"
      "      or the token itself in GRASP_AUTH_TOKEN); health stays open, reflection is switched "
      "off");
  add("evaluate", "GRASP_EVALUATE", c.evaluate_file,
      "no server: evaluate this batch file (proto3 JSON) in process, print the JSON response, "
      "exit");
  return flags;
}

/// The message of a CLI11 parse error, its flag named.
std::string Message(const CLI::ParseError& e) { return e.what(); }

}  // namespace

ParsedConfig ParseServerConfig(
    const std::vector<std::string>& args,
    const std::function<std::optional<std::string>(const std::string&)>& env) {
  ServerConfig config;
  const std::optional<std::string> env_token = env("GRASP_AUTH_TOKEN");
  if (env_token) config.auth_token = *env_token;
  const std::unique_ptr<ServerFlags> flags = DefineFlags(config);
  // The environment first, each variable parsed on its own as its flag would be (same validators),
  // then the command line over it: flags win. Both parses write into `config`; CLI11 leaves a
  // variable alone when its flag is absent.
  for (const EnvBinding& binding : flags->env) {
    const auto value = env(binding.env);
    if (!value) continue;
    // Reversed, as CLI11 parses; `--flag=value` so that a value starting with '-' stays a value,
    // but
    // `--flag ""` for an empty one (CLI11 rejects `--flag=`).
    std::vector<std::string> single =
        value->empty() ? std::vector<std::string>{"", binding.option->get_name()}
                       : std::vector<std::string>{binding.option->get_name() + "=" + *value};
    try {
      flags->app.parse(single);
    } catch (const CLI::ParseError& e) {
      return binding.env + " (" + Message(e) + ")";
    }
  }
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    flags->app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    return HelpRequested{};
  } catch (const CLI::ParseError& e) {
    return Message(e) + " (see --help)";
  }
  // Set but empty, with no token file, is a secret that did not arrive, not a request for no
  // authentication.
  if (env_token && env_token->empty() && config.auth_token_file.empty()) {
    return std::string(
        "GRASP_AUTH_TOKEN is set but empty: unset it to serve without authentication");
  }
  if (config.max_in_flight < config.max_batch) {
    return "--max-in-flight (" + std::to_string(config.max_in_flight) +
           ") must be at least --max-batch (" + std::to_string(config.max_batch) +
           "), or the largest batch could never be admitted";
  }
  if (config.tls_cert_file.empty() != config.tls_key_file.empty()) {
    return std::string("--tls-cert and --tls-key go together");
  }
  if (!config.tls_client_ca_file.empty() && config.tls_cert_file.empty()) {
    return std::string("--tls-client-ca needs --tls-cert and --tls-key (mutual TLS is TLS)");
  }
  return config;
}

std::string ServerUsage() {
  ServerConfig defaults;
  const std::unique_ptr<ServerFlags> flags = DefineFlags(defaults);
  std::string text =
      "usage: grasp-server [--flag value | --flag=value ...]\n"
      "Serves grasp.v1.GraspService (PredictGrasp, EvaluateConditions), grpc.health.v1 and\n"
      "gRPC reflection. SIGTERM or SIGINT drains: health NOT_SERVING, new calls refused, calls in\n"
      "flight finish within the grace period, exit 0.\n\nflags (environment variable):\n";
  for (const EnvBinding& binding : flags->env) {
    const CLI::Option& o = *binding.option;
    text += "  " + o.get_name() + " (" + binding.env + ")\n      " + o.get_description();
    if (!o.get_default_str().empty()) text += " (default " + o.get_default_str() + ")";
    text += "\n";
  }
  text +=
      "  --print-http-rules\n      print the HTTP routes as google.api.http rules (YAML, for "
      "grpc-gateway) and exit\n";
  return text;
}

size_t HttpMaxBodyBytes(int max_batch) {
  return 4 * static_cast<size_t>(MaxMessageBytes(max_batch));
}

int MaxMessageBytes(int max_batch) {
  const long bytes = 4096L * max_batch + (1L << 20);
  return static_cast<int>(std::min<long>(bytes, std::numeric_limits<int>::max()));
}

}  // namespace grasp::server
