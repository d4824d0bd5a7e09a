// grpc.health.v1 served by HealthService through a real channel: Check, Watch updates, and the
// bound on Watch streams open at once.
#include "server/health_service.h"

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <thread>

#include "grpc/health/v1/health.grpc.pb.h"

namespace grasp::server {
namespace {

using grpc::health::v1::Health;
using grpc::health::v1::HealthCheckRequest;
using grpc::health::v1::HealthCheckResponse;

class HealthServer {
 public:
  explicit HealthServer(std::size_t max_watches) : health(max_watches) {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port_);
    builder.RegisterService(&health);
    server_ = builder.BuildAndStart();
    health.SetServingStatus("", true);
    health.SetServingStatus("grasp.v1.GraspService", true);
    stub = Health::NewStub(grpc::CreateChannel("127.0.0.1:" + std::to_string(port_),
                                               grpc::InsecureChannelCredentials()));
  }
  ~HealthServer() {
    health.FinishWatches();
    server_->Shutdown();
  }

  HealthService health;
  std::unique_ptr<Health::Stub> stub;

 private:
  int port_ = 0;
  std::unique_ptr<grpc::Server> server_;
};

struct Watch {
  Watch(Health::Stub& stub, const std::string& service) {
    HealthCheckRequest request;
    request.set_service(service);
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    reader = stub.Watch(&context, request);
  }
  grpc::ClientContext context;
  std::unique_ptr<grpc::ClientReader<HealthCheckResponse>> reader;
};

bool WaitFor(const std::function<bool()>& done) {
  for (int i = 0; i < 500 && !done(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  return done();
}

TEST(HealthService, CheckAnswersTheStatusOfKnownServicesAndNotFoundOtherwise) {
  HealthServer server(4);
  for (const std::string service : {"", "grasp.v1.GraspService"}) {
    grpc::ClientContext context;
    HealthCheckRequest request;
    request.set_service(service);
    HealthCheckResponse response;
    ASSERT_TRUE(server.stub->Check(&context, request, &response).ok()) << service;
    EXPECT_EQ(response.status(), HealthCheckResponse::SERVING);
  }
  server.health.SetServingStatus(false);
  grpc::ClientContext context;
  HealthCheckRequest request;
  HealthCheckResponse response;
  ASSERT_TRUE(server.stub->Check(&context, request, &response).ok());
  EXPECT_EQ(response.status(), HealthCheckResponse::NOT_SERVING);
  grpc::ClientContext unknown_context;
  request.set_service("no.such.Service");
  EXPECT_EQ(server.stub->Check(&unknown_context, request, &response).error_code(),
            grpc::StatusCode::NOT_FOUND);
}

TEST(HealthService, AWatchGetsTheStatusAtOnceAndEveryChange) {
  HealthServer server(4);
  Watch watch(*server.stub, "grasp.v1.GraspService");
  HealthCheckResponse response;
  ASSERT_TRUE(watch.reader->Read(&response));
  EXPECT_EQ(response.status(), HealthCheckResponse::SERVING);
  server.health.SetServingStatus("grasp.v1.GraspService", false);
  ASSERT_TRUE(watch.reader->Read(&response));
  EXPECT_EQ(response.status(), HealthCheckResponse::NOT_SERVING);
  server.health.SetServingStatus(true);
  ASSERT_TRUE(watch.reader->Read(&response));
  EXPECT_EQ(response.status(), HealthCheckResponse::SERVING);
  // An unknown service is watched as SERVICE_UNKNOWN (the protocol's rule), not refused.
  Watch unknown(*server.stub, "no.such.Service");
  ASSERT_TRUE(unknown.reader->Read(&response));
  EXPECT_EQ(response.status(), HealthCheckResponse::SERVICE_UNKNOWN);
  // Ending the watches (as the drain does before Server::Shutdown) ends the streams with OK.
  server.health.FinishWatches();
  EXPECT_FALSE(watch.reader->Read(&response));
  EXPECT_TRUE(watch.reader->Finish().ok());
  EXPECT_FALSE(unknown.reader->Read(&response));
  EXPECT_TRUE(unknown.reader->Finish().ok());
}

// gRPC's default health service kept every Watch stream opened (about 18 kB each); here one past
// the bound is refused at once, and a stream the client cancels frees its place.
TEST(HealthService, WatchStreamsBeyondTheBoundAreRefusedAndACancelledOneFreesItsPlace) {
  HealthServer server(2);
  auto first = std::make_unique<Watch>(*server.stub, "");
  Watch second(*server.stub, "");
  HealthCheckResponse response;
  ASSERT_TRUE(first->reader->Read(&response));
  ASSERT_TRUE(second.reader->Read(&response));
  EXPECT_EQ(server.health.open_watches(), 2u);
  {
    Watch third(*server.stub, "");
    EXPECT_FALSE(third.reader->Read(&response));
    const grpc::Status refused = third.reader->Finish();
    EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_NE(refused.error_message().find("more than 2 health Watch streams"), std::string::npos)
        << refused.error_message();
  }
  first->context.TryCancel();
  EXPECT_FALSE(first->reader->Read(&response));
  first->reader->Finish();
  first.reset();
  ASSERT_TRUE(WaitFor([&] { return server.health.open_watches() == 1; }))
      << server.health.open_watches();
  Watch again(*server.stub, "");
  ASSERT_TRUE(again.reader->Read(&response));
  EXPECT_EQ(response.status(), HealthCheckResponse::SERVING);
  // Check is never limited.
  grpc::ClientContext context;
  EXPECT_TRUE(server.stub->Check(&context, HealthCheckRequest(), &response).ok());
}

}  // namespace
}  // namespace grasp::server
