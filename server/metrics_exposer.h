#pragma once
/// @file
/// The Prometheus metrics endpoint: prometheus-cpp's Exposer (an embedded civetweb HTTP server)
/// with enough workers and a request timeout that slow or idle HTTP clients cannot hold every
/// worker and so block the scrapes (issue 15 item 10: with civetweb's defaults, two workers and a
/// 30 s request timeout, two clients that connected and sent nothing blocked every scrape).

#include <prometheus/exposer.h>

#include <memory>
#include <string>
#include <vector>

namespace grasp::server {

/// Workers of the metrics HTTP server: each serves one connection at a time, so this many idle
/// clients at once delay a scrape until the first of them times out.
inline constexpr int kMetricsThreads = 8;
/// How long a metrics client may take to send its request, and the server to send the answer, ms:
/// then the worker closes the connection and serves the next. A scrape asks and reads in
/// milliseconds; Prometheus's own scrape timeout is 10 s by default.
inline constexpr int kMetricsRequestTimeoutMs = 2000;

/// The civetweb options for `address` (host:port): listening port, kMetricsThreads workers,
/// kMetricsRequestTimeoutMs, keep-alive off.
std::vector<std::string> MetricsServerOptions(const std::string& address);

/// Serves /metrics on `address`.
/// @throws std::exception (civetweb's CivetException) when it cannot listen there.
std::unique_ptr<prometheus::Exposer> MakeMetricsExposer(const std::string& address);

}  // namespace grasp::server
