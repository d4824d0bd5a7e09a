// Authentication before the body: 16 concurrent 42 MB calls without a token against a server
// that takes such messages (--max-batch 100000) must cost it no more than their metadata. Before,
// every message was read and parsed in full before the token was checked: +300 - 450 MB (with
// the handler parsing it after the token, still +116 MB read).
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <thread>
#include <vector>

#include "tests/support/process_stats.h"
#include "tests/support/server_process.h"

namespace grasp {
namespace {

TEST(Unauthenticated, LargeCallsWithoutATokenCostNoMoreThanTheirMetadata) {
  const auto token_file =
      std::filesystem::temp_directory_path() / ("grasp-token-load-" + std::to_string(::getpid()));
  std::ofstream(token_file) << "s3cret-token-for-load-tests\n";
  test::ServerProcess server({"--auth-token-file", token_file.string(), "--max-batch", "100000",
                              "--max-in-flight", "100000", "--threads", "1"});
  client::GraspClient probe(server.ClientOptionsFor());
  ASSERT_TRUE(test::WaitHealthy(probe));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const long rss_before = test::ResidentBytes(server.pid());
  std::atomic<bool> done{false};
  long rss_peak = rss_before;
  std::thread sampler([&] {
    while (!done) {
      rss_peak = std::max(rss_peak, test::ResidentBytes(server.pid()));
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  const grpc::Slice body(std::string(42u << 20, 'x'));  // the handler never gets to parse it
  constexpr int kCalls = 16;
  std::vector<std::future<grpc::Status>> calls;
  for (int i = 0; i < kCalls; ++i) {
    calls.push_back(std::async(std::launch::async, [&, i] {
      grpc::ChannelArguments args;
      args.SetMaxSendMessageSize(200 << 20);
      args.SetInt("grpc.use_local_subchannel_pool", 1);  // a connection each, as 16 attackers
      args.SetInt("grasp.test.channel", i);              // (and no channel shared between them)
      auto channel =
          grpc::CreateCustomChannel(server.address(), grpc::InsecureChannelCredentials(), args);
      grpc::GenericStub stub(channel);
      grpc::Slice slice(body);  // shares the bytes
      const grpc::ByteBuffer request(&slice, 1);
      grpc::ByteBuffer response;
      grpc::ClientContext context;
      context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
      std::promise<grpc::Status> finished;
      stub.UnaryCall(&context, "/grasp.v1.GraspService/EvaluateConditions", grpc::StubOptions(),
                     &request, &response,
                     [&finished](grpc::Status status) { finished.set_value(status); });
      return finished.get_future().get();
    }));
  }
  for (auto& call : calls) {
    const grpc::Status status = call.get();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAUTHENTICATED) << status.error_message();
  }
  done = true;
  sampler.join();
  const double added_mb = static_cast<double>(rss_peak - rss_before) / (1 << 20);
  std::printf("16 unauthenticated 42 MB calls: server RSS %.1f MB before, peak +%.1f MB\n",
              static_cast<double>(rss_before) / (1 << 20), added_mb);
  // (Under the sanitizers, GRASP_SANITIZED, ASan's shadow and quarantine make RSS say nothing of
  // what the server keeps: only the behaviour is checked there.)
  if (std::getenv("GRASP_SANITIZED") == nullptr) {
    EXPECT_LT(added_mb, 50.0) << "an unauthenticated call must cost no more than its metadata";
  }
  std::filesystem::remove(token_file);
}

}  // namespace
}  // namespace grasp
