// Scale-out: one client spreading a batch over three grasp-server replicas, and losing one.
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <set>

#include "tests/support/batch_comparison.h"
#include "tests/support/example_requests.h"
#include "tests/support/free_port.h"
#include "tests/support/server_process.h"

namespace grasp {
namespace {

using google::protobuf::util::MessageDifferencer;

constexpr int kConditions = 20000;
constexpr int kChunk = 500;  // 40 chunks

client::ClientOptions SpreadOver(const std::vector<test::ServerProcess*>& servers) {
  client::ClientOptions options = servers.front()->ClientOptionsFor();
  options.address.clear();
  for (const test::ServerProcess* s : servers)
    options.address += (options.address.empty() ? "" : ",") + s->address();
  options.chunk_size = kChunk;
  options.max_in_flight = 3;
  return options;
}

void ExpectEveryIdOnceInOrder(const v1::EvaluateConditionsResponse& response) {
  ASSERT_EQ(response.results_size(), kConditions);
  std::set<std::string> ids;
  for (int i = 0; i < kConditions; ++i) {
    EXPECT_EQ(response.results(i).id(), "c" + std::to_string(i));
    ids.insert(response.results(i).id());
  }
  EXPECT_EQ(ids.size(), static_cast<size_t>(kConditions));
}

class Replicas : public ::testing::Test {
 protected:
  void SetUp() override {
    for (auto& s : servers_) {
      client::GraspClient probe(s.ClientOptionsFor());
      ASSERT_TRUE(test::WaitHealthy(probe));
    }
    // The reference: the whole batch from one server, in chunks of the same size.
    client::ClientOptions one = servers_[0].ClientOptionsFor();
    one.chunk_size = kChunk;
    client::GraspClient single(one);
    const grpc::Status status = single.EvaluateConditions(batch_, &single_server_);
    ASSERT_TRUE(status.ok()) << status.error_message();
  }

  test::ServerProcess servers_[3];
  const v1::EvaluateConditionsRequest batch_ = test::ExampleBatch(kConditions);
  v1::EvaluateConditionsResponse single_server_;
};

TEST_F(Replicas, EveryReplicaServesChunksAndTheMergedResultEqualsOneServers) {
  client::GraspClient client(SpreadOver({&servers_[0], &servers_[1], &servers_[2]}));
  v1::EvaluateConditionsResponse response;
  client::BatchSpread spread;
  const grpc::Status status = client.EvaluateConditions(batch_, &response, {}, &spread);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(spread.chunks_served.size(), 3u);
  int total = 0;
  for (int r = 0; r < 3; ++r) {
    EXPECT_GT(spread.chunks_served[r], 0) << "replica " << spread.addresses[r] << " served nothing";
    EXPECT_EQ(spread.chunks_retried[r], 0);
    total += spread.chunks_served[r];
  }
  EXPECT_EQ(total, kConditions / kChunk);
  ExpectEveryIdOnceInOrder(response);
  EXPECT_TRUE(test::SameBatchResponse(response, single_server_));
}

TEST_F(Replicas, AReplicaKilledMidBatchLosesNothingAndDuplicatesNothing) {
  client::GraspClient client(SpreadOver({&servers_[0], &servers_[1], &servers_[2]}));
  v1::EvaluateConditionsResponse response;
  client::BatchSpread spread;
  int done_at_kill = -1;
  const grpc::Status status = client.EvaluateConditions(
      batch_, &response,
      [&](int done, int) {
        if (done == 10) {  // a quarter of the way through
          servers_[1].Signal(SIGKILL);
          done_at_kill = done;
        }
      },
      &spread);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(done_at_kill, 10);
  EXPECT_EQ(servers_[1].Wait(std::chrono::seconds(10)), std::optional<int>(-SIGKILL));
  // The killed replica served some chunks before it died, and the ones sent to it after were
  // answered by the others.
  EXPECT_GT(spread.chunks_served[1], 0);
  EXPECT_LT(spread.chunks_served[1], 10);
  EXPECT_GT(spread.chunks_retried[1], 0);
  EXPECT_EQ(spread.chunks_served[0] + spread.chunks_served[1] + spread.chunks_served[2],
            kConditions / kChunk);
  ExpectEveryIdOnceInOrder(response);
  EXPECT_TRUE(test::SameBatchResponse(response, single_server_));
}

// One channel over a list of addresses the resolver returns (as dns:/// returns a headless
// Service's pods): gRPC's round_robin spreads the chunks. Each server's metrics say what it solved.
TEST(RoundRobin, OneTargetResolvingToThreeServersSpreadsTheChunks) {
  int metrics_ports[3];
  std::vector<std::unique_ptr<test::ServerProcess>> servers;
  std::string target = "ipv4:";
  for (int r = 0; r < 3; ++r) {
    metrics_ports[r] = test::FreePort();
    servers.push_back(std::make_unique<test::ServerProcess>(std::vector<std::string>{
        "--metrics-address", "127.0.0.1:" + std::to_string(metrics_ports[r])}));
    target += (r ? "," : "") + servers.back()->address();
  }
  client::ClientOptions options = servers[0]->ClientOptionsFor();
  options.address = target;
  options.chunk_size = 250;
  options.max_in_flight = 3;
  client::GraspClient client(options);
  ASSERT_EQ(client.replica_count(), 1);
  ASSERT_TRUE(test::WaitHealthy(client));
  v1::EvaluateConditionsResponse response;
  ASSERT_TRUE(client.EvaluateConditions(test::ExampleBatch(6000), &response).ok());
  EXPECT_EQ(response.summary().solved_count(), 6000);
  long total = 0;
  for (int r = 0; r < 3; ++r) {
    const std::string metrics = test::HttpGet(metrics_ports[r], "/metrics");
    const std::string sample = "\ngrasp_conditions_solved_total ";  // the sample line, not # HELP
    const size_t at = metrics.find(sample);
    ASSERT_NE(at, std::string::npos) << "replica " << r << " solved nothing:\n" << metrics;
    const long solved = std::stol(metrics.substr(at + sample.size()));
    EXPECT_GT(solved, 0) << "replica " << r;
    total += solved;
  }
  EXPECT_EQ(total, 6000);
}

TEST(SplitAddresses, CommasBlanksAndSchemes) {
  EXPECT_EQ(client::SplitAddresses("127.0.0.1:1"), std::vector<std::string>({"127.0.0.1:1"}));
  EXPECT_EQ(client::SplitAddresses(" a:1, b:2 ,,dns:///grasp:50051 "),
            std::vector<std::string>({"a:1", "b:2", "dns:///grasp:50051"}));
  EXPECT_TRUE(client::SplitAddresses(" , ").empty());
  EXPECT_EQ(client::SplitAddresses("ipv4:127.0.0.1:1,127.0.0.1:2"),
            std::vector<std::string>({"ipv4:127.0.0.1:1,127.0.0.1:2"}));
  client::ClientOptions none;
  none.address = ",";
  EXPECT_THROW(client::GraspClient{none}, std::runtime_error);
}

}  // namespace
}  // namespace grasp
