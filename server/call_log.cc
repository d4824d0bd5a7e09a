#include "server/call_log.h"

#include <algorithm>
#include <cstdio>

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

namespace grasp::server {
namespace {

LogFormat g_format = LogFormat::kText;

std::string JsonEscape(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 2);
  for (const char ch : s) {
    switch (ch) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof buffer, "\\u%04x", ch);
          out += buffer;
        } else {
          out += ch;
        }
    }
  }
  return out;
}

const char* StatusName(int code) {
  static const char* kNames[] = {"OK", "CANCELLED", "UNKNOWN", "INVALID_ARGUMENT",
                                 "DEADLINE_EXCEEDED", "NOT_FOUND", "ALREADY_EXISTS",
                                 "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION",
                                 "ABORTED", "OUT_OF_RANGE", "UNIMPLEMENTED", "INTERNAL",
                                 "UNAVAILABLE", "DATA_LOSS", "UNAUTHENTICATED"};
  return code >= 0 && code <= 16 ? kNames[code] : "UNKNOWN";
}

}  // namespace

void ConfigureLogging(const std::string& level, LogFormat format) {
  g_format = format;
  auto logger = spdlog::stderr_logger_mt("grasp");
  if (format == LogFormat::kJson) {
    logger->set_pattern(R"({"time":"%Y-%m-%dT%H:%M:%S.%fZ","level":"%l",%v})",
                        spdlog::pattern_time_type::utc);
  } else {
    logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %l %v");
  }
  logger->set_level(spdlog::level::from_str(level));
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

std::string FormatEvent(LogFormat format, std::string_view event, const std::vector<LogField>& fields) {
  std::string out;
  if (format == LogFormat::kJson) {
    out = "\"event\":\"" + JsonEscape(event) + "\"";
    for (const LogField& f : fields) {
      out += ",\"" + JsonEscape(f.key) + "\":";
      out += f.quoted ? "\"" + JsonEscape(f.value) + "\"" : f.value;
    }
  } else {
    out = std::string(event);
    for (const LogField& f : fields) {
      // One event, one line: values with spaces, quotes or control characters are quoted and
      // escaped as in JSON.
      const bool needs_quotes =
          f.value.empty() || std::any_of(f.value.begin(), f.value.end(), [](char ch) {
            return ch == ' ' || ch == '"' || ch == '\\' || static_cast<unsigned char>(ch) < 0x20;
          });
      out += " " + f.key + "=" + (needs_quotes ? "\"" + JsonEscape(f.value) + "\"" : f.value);
    }
  }
  return out;
}

void LogInfo(std::string_view event, const std::vector<LogField>& fields) {
  spdlog::info("{}", FormatEvent(g_format, event, fields));
}

void LogError(std::string_view event, const std::vector<LogField>& fields) {
  spdlog::error("{}", FormatEvent(g_format, event, fields));
}

void LogCall(std::string_view method, int conditions, double latency_s, int status_code,
             std::string_view status_message) {
  if (!spdlog::should_log(spdlog::level::info)) return;
  char latency[32];
  std::snprintf(latency, sizeof latency, "%.3f", latency_s * 1e3);
  std::vector<LogField> fields = {{"method", std::string(method)},
                                  {"conditions", std::to_string(conditions), false},
                                  {"latency_ms", latency, false},
                                  {"status", StatusName(status_code)}};
  if (status_code != 0) fields.push_back({"message", std::string(status_message.substr(0, 300))});
  LogInfo("call", fields);
}

}  // namespace grasp::server
