#pragma once
/// @file
/// grpc.health.v1.Health (Check and Watch) with a bound on the Watch streams open at once.
/// gRPC's default health service keeps every Watch stream a client opens (about 18 kB each, for
/// as long as the client wants), so a client could open them until the server ran out of memory;
/// here a Watch beyond the bound is refused with RESOURCE_EXHAUSTED at once.

#include <grpcpp/grpcpp.h>

#include <cstddef>
#include <map>
#include <mutex>
#include <set>
#include <string>

#include "grpc/health/v1/health.grpc.pb.h"

namespace grasp::server {

class HealthService final : public grpc::health::v1::Health::CallbackService {
 public:
  using ServingStatus = grpc::health::v1::HealthCheckResponse::ServingStatus;

  /// @param max_watches Watch streams open at once (>= 0); more are refused.
  explicit HealthService(std::size_t max_watches);
  ~HealthService() override;

  /// Sets the status of `service` ("" is the whole server) and tells its watchers.
  void SetServingStatus(const std::string& service, bool serving);
  /// Sets every known service's status (as the default service's SetServingStatus(bool) does).
  void SetServingStatus(bool serving);
  /// Ends every open Watch stream (OK) and refuses new ones: call before Server::Shutdown, which
  /// would otherwise wait for them to its deadline.
  void FinishWatches();

  /// Watch streams open now.
  std::size_t open_watches() const;

  grpc::ServerUnaryReactor* Check(grpc::CallbackServerContext* context,
                                  const grpc::health::v1::HealthCheckRequest* request,
                                  grpc::health::v1::HealthCheckResponse* response) override;
  grpc::ServerWriteReactor<grpc::health::v1::HealthCheckResponse>* Watch(
      grpc::CallbackServerContext* context,
      const grpc::health::v1::HealthCheckRequest* request) override;

 private:
  class Watcher;
  // SERVICE_UNKNOWN for a service never set. Requires mutex_.
  ServingStatus StatusOf(const std::string& service) const;
  void Forget(Watcher* watcher);

  const std::size_t max_watches_;
  mutable std::mutex mutex_;
  std::map<std::string, ServingStatus> statuses_;
  std::set<Watcher*> watchers_;
  bool finished_{false};
};

}  // namespace grasp::server
