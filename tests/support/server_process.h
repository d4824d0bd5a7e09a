#pragma once
// A grasp-server process on a free loopback port, for integration tests.

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "client/cpp/grasp_client.h"

extern char** environ;

namespace grasp::test {

class ServerProcess {
 public:
  /// @param port 0 for a free one; another to start on that one (a restart).
  /// @param stderr_fd when >= 0, the server's stderr (its log) goes to this descriptor.
  explicit ServerProcess(std::vector<std::string> extra_args = {}, int port = 0,
                         int stderr_fd = -1) {
    dir_ = std::filesystem::temp_directory_path() /
           ("grasp-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter_++));
    std::filesystem::create_directories(dir_);
    const std::string port_file = (dir_ / "port").string();
    std::vector<std::string> args = {GRASP_SERVER_PATH,
                                     "--address",
                                     "127.0.0.1:" + std::to_string(port),
                                     "--port-file",
                                     port_file,
                                     "--metrics-address",
                                     "",
                                     "--http-address",
                                     "",
                                     "--log-level",
                                     "warn"};
    args.insert(args.end(), extra_args.begin(), extra_args.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    if (stderr_fd >= 0) posix_spawn_file_actions_adddup2(&actions, stderr_fd, STDERR_FILENO);
    const int spawned = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (spawned != 0) throw std::runtime_error("cannot start grasp-server");
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < until) {
      std::ifstream in(port_file);
      if (in >> port_ && port_ > 0) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (port_ <= 0) throw std::runtime_error("grasp-server did not report its port");
  }

  ~ServerProcess() {
    if (!exited_) {
      ::kill(pid_, SIGKILL);
      Wait(std::chrono::seconds(10));
    }
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }

  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  void Signal(int signal) { ::kill(pid_, signal); }

  /// The exit code, or nullopt if it did not exit in time (or died of a signal: -signal).
  std::optional<int> Wait(std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return std::nullopt;
  }

  /// Client options for this server.
  client::ClientOptions ClientOptionsFor() const {
    client::ClientOptions options;
    options.address = address();
    options.deadline = std::chrono::seconds(120);
    return options;
  }

 private:
  static inline int counter_ = 0;
  std::filesystem::path dir_;
  pid_t pid_ = 0;
  int port_ = 0;
  bool exited_ = false;
};

/// Waits until the server answers SERVING.
inline bool WaitHealthy(client::GraspClient& client,
                        std::chrono::seconds timeout = std::chrono::seconds(20)) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    bool serving = false;
    if (client.CheckHealth("", &serving).ok() && serving) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

}  // namespace grasp::test
