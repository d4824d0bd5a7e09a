#pragma once
/// @file
/// The server's log: one line per call (method, conditions, latency, status), as text or JSON
/// lines, through spdlog.

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "server/server_config.h"

namespace grasp::server {

/// Sets up the default spdlog logger: stderr, the level and the format.
void ConfigureLogging(const std::string& level, LogFormat format);

/// Key/value pairs of one event; values are written as JSON strings or numbers as given.
struct LogField {
  std::string key;
  std::string value;
  bool quoted{true};
};

/// One event: text "event key=value ..." or a JSON object {"time","level","event",keys...}.
void LogInfo(std::string_view event, const std::vector<LogField>& fields);
void LogError(std::string_view event, const std::vector<LogField>& fields);

/// The line of one finished call.
void LogCall(std::string_view method, int conditions, double latency_s, int status_code,
             std::string_view status_message);

/// The event as it is written after the time and level (exposed for tests).
std::string FormatEvent(LogFormat format, std::string_view event, const std::vector<LogField>& fields);

}  // namespace grasp::server
