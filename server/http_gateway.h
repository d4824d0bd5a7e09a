#pragma once
/// @file
/// grasp.v1 over HTTP/JSON, for analysis tools without gRPC (MATLAB, R, curl, a browser), and the
/// browser viewer's static page, on one port of grasp-server. Each POST of the mapping
/// (http_mapping.h) becomes a call of the same server over an in-process gRPC channel: the same
/// authentication, validation, limits, admission, deadlines, metrics and call logs as the gRPC
/// port, in the one place they are (GraspServiceImpl). The transport is cpp-httplib (Debian's
/// libcpp-httplib-dev; docs/api.md says why and how it is configured).

#include <grpcpp/channel.h>

#include <chrono>
#include <cstddef>
#include <memory>
#include <string>

namespace grasp::server {

class HttpGateway {
 public:
  struct Options {
    /// host:port to listen on ("[::1]:8080" for IPv6; port 0: any free port).
    std::string address{"127.0.0.1:8080"};
    /// TLS, the gRPC port's files: both set serves HTTPS; with a client CA, client certificates
    /// signed by it are required (mutual TLS).
    std::string tls_cert_file;
    std::string tls_key_file;
    std::string tls_client_ca_file;
    /// When set, every /v1/ call must carry "Authorization: Bearer <token>"; checked on the
    /// headers, before the body is read (and again by the service it forwards to). The viewer and
    /// /healthz stay open, as health does on the gRPC port.
    std::string auth_token;
    /// Largest request body, bytes; a larger one is refused (413) from its Content-Length, unread.
    size_t max_body_bytes{64u << 20};
    /// Worker threads serving connections (each blocks on its call); connections beyond them and
    /// a queue of as many again wait in the kernel's listen backlog.
    int threads{8};
    /// Longest wait for the next bytes of a request, and to send a response's, before the
    /// connection is closed.
    std::chrono::seconds read_timeout{10};
    std::chrono::seconds write_timeout{10};
    /// An idle keep-alive connection is closed after this, or after this many requests.
    std::chrono::seconds keep_alive_timeout{5};
    size_t keep_alive_max_requests{100};
    /// Where Debian's libjs-three puts three.js (three.min.js, examples/js/controls/): the viewer's
    /// /vendor/three/ files. Missing files are a warning at start and 404 for the page.
    std::string three_js_dir{"/usr/share/javascript/three"};
  };

  /// @param channel an in-process channel of the gRPC server serving grasp.v1 and health; must
  ///   outlive the gateway.
  HttpGateway(Options options, std::shared_ptr<grpc::Channel> channel);
  ~HttpGateway();
  HttpGateway(const HttpGateway&) = delete;
  HttpGateway& operator=(const HttpGateway&) = delete;

  /// Binds the address (without SO_REUSEPORT: a port in use fails); the port bound.
  /// @throws std::runtime_error saying why it cannot listen (TLS files, address in use).
  int Bind();
  /// Serves on its own thread until Stop().
  void Start();
  /// The first step of a drain (SIGTERM): from now on the gateway answers every request itself
  /// (503 UNAVAILABLE, reason DRAINING; /healthz NOT_SERVING) without touching the channel, and it
  /// stops accepting connections. Waits until the requests already forwarded have their answers,
  /// or `deadline`; true when none is left. Call it before the gRPC server's Shutdown: the
  /// in-process channel's calls do not survive that (and a call made during it can crash
  /// gRPC 1.51).
  bool Drain(std::chrono::system_clock::time_point deadline);
  /// Stops serving and waits up to `wait` for the serving thread; connections that still hold
  /// their workers then (idle in keep-alive, or a client sending slowly, up to the read timeout)
  /// are left to the process's exit. True when everything stopped.
  bool Stop(std::chrono::milliseconds wait);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace grasp::server
