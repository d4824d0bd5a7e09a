#include "server/metrics_exposer.h"

namespace grasp::server {

std::vector<std::string> MetricsServerOptions(const std::string& address) {
  return {"listening_ports",    address,
          "num_threads",        std::to_string(kMetricsThreads),
          "request_timeout_ms", std::to_string(kMetricsRequestTimeoutMs),
          "enable_keep_alive",  "no"};
}

std::unique_ptr<prometheus::Exposer> MakeMetricsExposer(const std::string& address) {
  return std::make_unique<prometheus::Exposer>(MetricsServerOptions(address));
}

}  // namespace grasp::server
