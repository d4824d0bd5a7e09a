#pragma once
/// @file
/// The server's log: one line per call (method, conditions, latency, status), as text or JSON
/// lines, through spdlog.

#include <chrono>
#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "server/server_config.h"

namespace grasp::server {

/// Sets up the default spdlog logger: stderr, the level and the format, written by a thread of
/// its own from a queue of `queue_lines` lines. When the queue is full the oldest line is dropped
/// (DroppedLogLines) rather than the caller blocked.
void ConfigureLogging(const std::string& level, LogFormat format, int queue_lines = 8192);

/// Lines dropped so far because the queue was full (the sink slower than the service).
std::size_t DroppedLogLines();

/// Writes out every queued line and stops the log's thread, waiting at most `limit`. False when
/// the sink did not take the lines in time (stderr a pipe nobody reads): the caller should then
/// leave with std::_Exit, since a normal exit would wait for the log's thread for ever. Lines
/// logged after it are dropped.
bool StopLogging(std::chrono::milliseconds limit);

/// Key/value pairs of one event; values are written as JSON strings or numbers as given.
struct LogField {
  std::string key;
  std::string value;
  bool quoted{true};
};

/// One event: text "event key=value ..." or a JSON object {"time","level","event",keys...}.
void LogInfo(std::string_view event, const std::vector<LogField>& fields);
void LogWarn(std::string_view event, const std::vector<LogField>& fields);
void LogError(std::string_view event, const std::vector<LogField>& fields);

/// The line of one finished call.
void LogCall(std::string_view method, int conditions, double latency_s, int status_code,
             std::string_view status_message);

/// The event as it is written after the time and level (exposed for tests).
std::string FormatEvent(LogFormat format, std::string_view event,
                        const std::vector<LogField>& fields);

}  // namespace grasp::server
