#include "server/call_log.h"

#include <pthread.h>
#include <signal.h>
#include <spdlog/async.h>
#include <spdlog/async_logger.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <future>
#include <memory>
#include <thread>

namespace grasp::server {
namespace {

LogFormat g_format = LogFormat::kText;
// The queue and thread of the asynchronous log; null until ConfigureLogging.
std::shared_ptr<spdlog::details::thread_pool> g_log_thread;

std::string JsonEscape(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 2);
  for (const char ch : s) {
    switch (ch) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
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
  static const char* kNames[] = {"OK",
                                 "CANCELLED",
                                 "UNKNOWN",
                                 "INVALID_ARGUMENT",
                                 "DEADLINE_EXCEEDED",
                                 "NOT_FOUND",
                                 "ALREADY_EXISTS",
                                 "PERMISSION_DENIED",
                                 "RESOURCE_EXHAUSTED",
                                 "FAILED_PRECONDITION",
                                 "ABORTED",
                                 "OUT_OF_RANGE",
                                 "UNIMPLEMENTED",
                                 "INTERNAL",
                                 "UNAVAILABLE",
                                 "DATA_LOSS",
                                 "UNAUTHENTICATED"};
  return code >= 0 && code <= 16 ? kNames[code] : "UNKNOWN";
}

}  // namespace

void ConfigureLogging(const std::string& level, LogFormat format, int queue_lines) {
  g_format = format;
  // One thread writes; callers only enqueue. A full queue drops its oldest line (and counts it)
  // instead of blocking the caller: with stderr a pipe nobody reads, the service keeps serving.
  // The log's thread takes no termination signals: they are for the thread that drains. (Faults
  // such as SIGSEGV stay deliverable, for crash reports.)
  g_log_thread = std::make_shared<spdlog::details::thread_pool>(
      static_cast<std::size_t>(std::max(queue_lines, 1)), 1, [] {
        sigset_t termination;
        sigemptyset(&termination);
        for (int signal : {SIGTERM, SIGINT, SIGHUP, SIGQUIT}) sigaddset(&termination, signal);
        pthread_sigmask(SIG_BLOCK, &termination, nullptr);
      });
  auto logger = std::make_shared<spdlog::async_logger>(
      "grasp", std::make_shared<spdlog::sinks::stderr_sink_mt>(), g_log_thread,
      spdlog::async_overflow_policy::overrun_oldest);
  if (format == LogFormat::kJson) {
    logger->set_pattern(R"({"time":"%Y-%m-%dT%H:%M:%S.%fZ","level":"%l",%v})",
                        spdlog::pattern_time_type::utc);
  } else {
    logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %l %v");
  }
  logger->set_level(spdlog::level::from_str(level));
  spdlog::set_default_logger(logger);
}

std::size_t DroppedLogLines() { return g_log_thread ? g_log_thread->overrun_counter() : 0; }

bool StopLogging(std::chrono::milliseconds limit) {
  if (!g_log_thread) return true;
  // Stopping the log's thread writes every queued line first (the queue is in order, its stop
  // message last) and then joins it. A sink that never takes them (a pipe nobody reads) must not
  // hold the process: the stop runs on a thread of its own, and the caller is told to leave
  // without waiting for it.
  auto stopped = std::make_shared<std::promise<void>>();
  std::future<void> done = stopped->get_future();
  std::thread([pool = std::move(g_log_thread), stopped]() mutable {
    // A logger without sinks takes the async one's place, so that a late line (gRPC's own threads
    // log through LogError too) goes nowhere instead of to a null logger; `pool` is then the last
    // owner of the log's thread, whose destruction writes the queue out and joins it.
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("grasp-stopped"));
    pool.reset();
    stopped->set_value();
  }).detach();
  return done.wait_for(limit) == std::future_status::ready;
}

std::string FormatEvent(LogFormat format, std::string_view event,
                        const std::vector<LogField>& fields) {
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

void LogWarn(std::string_view event, const std::vector<LogField>& fields) {
  spdlog::warn("{}", FormatEvent(g_format, event, fields));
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
