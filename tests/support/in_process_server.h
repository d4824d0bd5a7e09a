#pragma once
// A grasp.v1 server in this process, on a free loopback port, called through a real channel.

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

#include "grasp/v1/grasp_service.grpc.pb.h"
#include "server/grasp_service.h"
#include "server/server_config.h"
#include "server/thread_pool.h"

namespace grasp::test {

class InProcessServer {
 public:
  explicit InProcessServer(int threads = 2, int max_batch = 10000, long max_in_flight = 20000)
      : pool_(threads), service_({max_batch, "", max_in_flight}, pool_, nullptr) {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port_);
    builder.SetMaxReceiveMessageSize(server::MaxMessageBytes(max_batch));
    builder.SetMaxSendMessageSize(server::MaxMessageBytes(max_batch));
    builder.RegisterService(&service_);
    server_ = builder.BuildAndStart();
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(server::MaxMessageBytes(max_batch));
    args.SetMaxSendMessageSize(server::MaxMessageBytes(max_batch));
    channel_ = grpc::CreateCustomChannel(address(), grpc::InsecureChannelCredentials(), args);
    stub_ = v1::GraspService::NewStub(channel_);
  }
  ~InProcessServer() { server_->Shutdown(); }

  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  v1::GraspService::Stub& stub() { return *stub_; }
  std::shared_ptr<grpc::Channel> channel() { return channel_; }

 private:
  server::ThreadPool pool_;
  server::GraspServiceImpl service_;
  int port_ = 0;
  std::unique_ptr<grpc::Server> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::GraspService::Stub> stub_;
};

}  // namespace grasp::test
