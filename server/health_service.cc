#include "server/health_service.h"

#include <utility>

namespace grasp::server {

using grpc::health::v1::HealthCheckRequest;
using grpc::health::v1::HealthCheckResponse;

// One Watch stream: writes the service's status at once and again whenever it changes (only the
// latest, if it changes while a write is under way). Registered with the service from its
// creation until OnDone, which deletes it.
class HealthService::Watcher final : public grpc::ServerWriteReactor<HealthCheckResponse> {
 public:
  Watcher(HealthService* service, std::string watched)
      : service_name(std::move(watched)), service_(service) {}

  // Sends `status` unless it is what the client last got (or is getting).
  void Update(ServingStatus status) {
    {
      std::lock_guard lock(mutex_);
      if (finished_ || (has_sent_ && status == sent_)) return;
      latest_ = status;
      has_latest_ = true;
      if (writing_) return;
      writing_ = true;
      TakeLatest();
    }
    StartWrite(&response_);
  }

  void End() {
    {
      std::lock_guard lock(mutex_);
      if (finished_) return;
      finished_ = true;
      if (writing_) return;  // finished in OnWriteDone
    }
    Finish(grpc::Status::OK);
  }

  void OnWriteDone(bool ok) override {
    bool write = false;
    bool finish = false;
    {
      std::lock_guard lock(mutex_);
      writing_ = false;
      if (!ok) {
        finished_ = true;  // the stream is gone (cancelled): nothing more to send
        finish = true;
      } else if (finished_) {
        finish = true;
      } else if (has_latest_ && latest_ != sent_) {
        writing_ = write = true;
        TakeLatest();
      }
    }
    if (write) StartWrite(&response_);
    if (finish) Finish(ok ? grpc::Status::OK : grpc::Status::CANCELLED);
  }

  void OnCancel() override { End(); }

  void OnDone() override {
    service_->Forget(this);
    delete this;
  }

  const std::string service_name;

 private:
  // Requires mutex_ and writing_.
  void TakeLatest() {
    response_.set_status(latest_);
    sent_ = latest_;
    has_sent_ = true;
    has_latest_ = false;
  }

  HealthService* const service_;
  std::mutex mutex_;
  HealthCheckResponse response_;
  ServingStatus latest_{HealthCheckResponse::UNKNOWN};
  ServingStatus sent_{HealthCheckResponse::UNKNOWN};
  bool has_latest_{false};
  bool has_sent_{false};
  bool writing_{false};
  bool finished_{false};
};

HealthService::HealthService(std::size_t max_watches) : max_watches_(max_watches) {}

HealthService::~HealthService() = default;

HealthService::ServingStatus HealthService::StatusOf(const std::string& service) const {
  const auto found = statuses_.find(service);
  return found == statuses_.end() ? HealthCheckResponse::SERVICE_UNKNOWN : found->second;
}

void HealthService::SetServingStatus(const std::string& service, bool serving) {
  const ServingStatus status =
      serving ? HealthCheckResponse::SERVING : HealthCheckResponse::NOT_SERVING;
  std::lock_guard lock(mutex_);
  statuses_[service] = status;
  for (Watcher* watcher : watchers_) {
    if (watcher->service_name == service) watcher->Update(status);
  }
}

void HealthService::SetServingStatus(bool serving) {
  const ServingStatus status =
      serving ? HealthCheckResponse::SERVING : HealthCheckResponse::NOT_SERVING;
  std::lock_guard lock(mutex_);
  for (auto& [name, s] : statuses_) s = status;
  for (Watcher* watcher : watchers_) watcher->Update(StatusOf(watcher->service_name));
}

void HealthService::FinishWatches() {
  std::lock_guard lock(mutex_);
  finished_ = true;
  for (Watcher* watcher : watchers_) watcher->End();
}

std::size_t HealthService::open_watches() const {
  std::lock_guard lock(mutex_);
  return watchers_.size();
}

void HealthService::Forget(Watcher* watcher) {
  std::lock_guard lock(mutex_);
  watchers_.erase(watcher);
}

grpc::ServerUnaryReactor* HealthService::Check(grpc::CallbackServerContext* context,
                                               const HealthCheckRequest* request,
                                               HealthCheckResponse* response) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  ServingStatus status;
  {
    std::lock_guard lock(mutex_);
    status = StatusOf(request->service());
  }
  if (status == HealthCheckResponse::SERVICE_UNKNOWN) {
    reactor->Finish(
        grpc::Status(grpc::StatusCode::NOT_FOUND, "unknown service: " + request->service()));
  } else {
    response->set_status(status);
    reactor->Finish(grpc::Status::OK);
  }
  return reactor;
}

grpc::ServerWriteReactor<HealthCheckResponse>* HealthService::Watch(
    grpc::CallbackServerContext* context, const HealthCheckRequest* request) {
  (void)context;
  auto* watcher = new Watcher(this, request->service());
  std::unique_lock lock(mutex_);
  if (finished_ || watchers_.size() >= max_watches_) {
    const grpc::Status refused =
        finished_ ? grpc::Status(grpc::StatusCode::UNAVAILABLE, "the server is shutting down")
                  : grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                                 "more than " + std::to_string(max_watches_) +
                                     " health Watch streams open at once; poll Check instead");
    lock.unlock();
    watcher->Finish(refused);  // never registered: OnDone's Forget finds nothing to erase
    return watcher;
  }
  watchers_.insert(watcher);
  watcher->Update(StatusOf(request->service()));
  return watcher;
}

}  // namespace grasp::server
