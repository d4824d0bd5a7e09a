#include "server/server_config.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>

namespace grasp::server {
namespace {

struct Option {
  const char* flag;
  const char* env;
  const char* help;
};

const Option kOptions[] = {
    {"address", "GRASP_ADDRESS", "host:port to listen on (default 127.0.0.1:50051)"},
    {"threads", "GRASP_THREADS", "worker threads for batches, 0 = one per core (default 0)"},
    {"max-batch", "GRASP_MAX_BATCH", "largest accepted batch in conditions (default 10000)"},
    {"max-in-flight", "GRASP_MAX_IN_FLIGHT",
     "conditions admitted at once over all calls; beyond: RESOURCE_EXHAUSTED (default 20000)"},
    {"log-level", "GRASP_LOG_LEVEL", "trace|debug|info|warn|error|critical|off (default info)"},
    {"log-format", "GRASP_LOG_FORMAT", "text|json (default text)"},
    {"metrics-address", "GRASP_METRICS_ADDRESS",
     "host:port of the Prometheus endpoint, empty to disable (default 127.0.0.1:9464)"},
    {"grace-period", "GRASP_GRACE_PERIOD_S",
     "seconds calls in flight get to finish after SIGTERM (default 10)"},
    {"shutdown-delay", "GRASP_SHUTDOWN_DELAY_S",
     "seconds to keep serving as NOT_SERVING before refusing calls (default 0)"},
    {"reflection", "GRASP_REFLECTION", "true|false: serve gRPC reflection (default true)"},
    {"port-file", "GRASP_PORT_FILE", "write the bound port to this file once listening"},
    {"tls-cert", "GRASP_TLS_CERT", "PEM certificate chain of the server: serve TLS (with --tls-key)"},
    {"tls-key", "GRASP_TLS_KEY", "PEM private key of the server's certificate"},
    {"tls-client-ca", "GRASP_TLS_CLIENT_CA",
     "mutual TLS: require client certificates signed by this PEM CA"},
    {"auth-token-file", "GRASP_AUTH_TOKEN_FILE",
     "require 'authorization: Bearer <token>' on every grasp.v1 call (the token in this file;\n"
     "      or the token itself in GRASP_AUTH_TOKEN); health stays open, reflection is switched off"},
    {"evaluate", "GRASP_EVALUATE",
     "no server: evaluate this batch file (proto3 JSON) in process, print the JSON response, exit"},
};

std::optional<long> ParseInt(const std::string& s) {
  long value = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return value;
}

std::optional<double> ParseDouble(const std::string& s) {
  try {
    size_t used = 0;
    const double v = std::stod(s, &used);
    if (used != s.size() || !std::isfinite(v)) return std::nullopt;
    return v;
  } catch (...) {
    return std::nullopt;
  }
}

std::optional<std::string> Apply(ServerConfig& c, const std::string& name, const std::string& value) {
  auto bad = [&](const char* what) { return "--" + name + ": " + what + ", got \"" + value + "\""; };
  if (name == "address") {
    if (value.find(':') == std::string::npos) return bad("expected host:port");
    c.address = value;
  } else if (name == "threads") {
    const auto v = ParseInt(value);
    if (!v || *v < 0 || *v > 1024) return bad("expected an integer in 0..1024");
    c.threads = static_cast<int>(*v);
  } else if (name == "max-batch") {
    const auto v = ParseInt(value);
    if (!v || *v < 1 || *v > 500000) return bad("expected an integer in 1..500000");
    c.max_batch = static_cast<int>(*v);
  } else if (name == "max-in-flight") {
    const auto v = ParseInt(value);
    if (!v || *v < 1 || *v > 100000000) return bad("expected an integer in 1..100000000");
    c.max_in_flight = *v;
  } else if (name == "log-level") {
    static const char* kLevels[] = {"trace", "debug", "info", "warn", "error", "critical", "off"};
    if (std::find(std::begin(kLevels), std::end(kLevels), value) == std::end(kLevels)) {
      return bad("expected trace|debug|info|warn|error|critical|off");
    }
    c.log_level = value;
  } else if (name == "log-format") {
    if (value == "text") {
      c.log_format = LogFormat::kText;
    } else if (value == "json") {
      c.log_format = LogFormat::kJson;
    } else {
      return bad("expected text|json");
    }
  } else if (name == "metrics-address") {
    if (!value.empty() && value.find(':') == std::string::npos) return bad("expected host:port or empty");
    c.metrics_address = value;
  } else if (name == "grace-period" || name == "shutdown-delay") {
    const auto v = ParseDouble(value);
    if (!v || *v < 0.0 || *v > 3600.0) return bad("expected seconds in 0..3600");
    (name == "grace-period" ? c.grace_period_s : c.shutdown_delay_s) = *v;
  } else if (name == "reflection") {
    if (value == "true" || value == "1") {
      c.reflection = true;
    } else if (value == "false" || value == "0") {
      c.reflection = false;
    } else {
      return bad("expected true|false");
    }
  } else if (name == "port-file") {
    c.port_file = value;
  } else if (name == "tls-cert") {
    c.tls_cert_file = value;
  } else if (name == "tls-key") {
    c.tls_key_file = value;
  } else if (name == "tls-client-ca") {
    c.tls_client_ca_file = value;
  } else if (name == "auth-token-file") {
    c.auth_token_file = value;
  } else if (name == "evaluate") {
    c.evaluate_file = value;
  } else {
    return "unknown flag --" + name + " (see --help)";
  }
  return std::nullopt;
}

}  // namespace

ParsedConfig ParseServerConfig(const std::vector<std::string>& args,
                               const std::function<std::optional<std::string>(const std::string&)>& env) {
  ServerConfig config;
  if (const auto token = env("GRASP_AUTH_TOKEN")) config.auth_token = *token;
  for (const Option& o : kOptions) {
    if (const auto value = env(o.env)) {
      if (auto error = Apply(config, o.flag, *value)) {
        return std::string(o.env) + " (" + *error + ")";
      }
    }
  }
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") return HelpRequested{};
    if (arg.rfind("--", 0) != 0) return "unexpected argument \"" + arg + "\" (see --help)";
    std::string name = arg.substr(2);
    std::string value;
    if (const size_t eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    } else if (i + 1 < args.size()) {
      value = args[++i];
    } else {
      return "--" + name + " needs a value";
    }
    if (auto error = Apply(config, name, value)) return *error;
  }
  if (config.max_in_flight < config.max_batch) {
    return "--max-in-flight (" + std::to_string(config.max_in_flight) + ") must be at least --max-batch (" +
           std::to_string(config.max_batch) + "), or the largest batch could never be admitted";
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
  std::string text =
      "usage: grasp-server [--flag value ...]\n"
      "Serves grasp.v1.GraspService (PredictGrasp, EvaluateConditions), grpc.health.v1 and\n"
      "gRPC reflection. SIGTERM or SIGINT drains: health NOT_SERVING, new calls refused, calls in\n"
      "flight finish within the grace period, exit 0.\n\nflags (environment variable):\n";
  for (const Option& o : kOptions) {
    text += "  --" + std::string(o.flag) + " (" + o.env + ")\n      " + o.help + "\n";
  }
  return text;
}

int MaxMessageBytes(int max_batch) {
  const long bytes = 4096L * max_batch + (1L << 20);
  return static_cast<int>(std::min<long>(bytes, std::numeric_limits<int>::max()));
}

}  // namespace grasp::server
