#include "server/short_call_arena.h"

#include <gtest/gtest.h>

#include "grasp/core/models/predict_grasp.h"
#include "server/proto_conversion.h"
#include "tests/support/example_requests.h"

namespace grasp::server {
namespace {

// A PredictGrasp's request and response on a short call's arena: one block, the first, holds them
// all (protobuf's default policy would start at 256 bytes and take five blocks).
TEST(ShortCallArena, OneBlockHoldsAPredictGraspsRequestAndResponse) {
  google::protobuf::Arena arena(ShortCallArenaOptions());
  auto* request = google::protobuf::Arena::CreateMessage<v1::PredictGraspRequest>(&arena);
  ASSERT_TRUE(request->ParseFromString([] {
    v1::PredictGraspRequest on_the_heap;
    *on_the_heap.mutable_condition() = test::ExampleConditionMessage();
    return on_the_heap.SerializeAsString();
  }()));
  auto* response = google::protobuf::Arena::CreateMessage<v1::PredictGraspResponse>(&arena);
  ToProto(core::PredictGrasp(ToCore(request->condition(), {})), kEveryPredictionField,
          response->mutable_prediction());
  EXPECT_EQ(response->prediction().posture().hand_jacobian().values_size(), 108);
  EXPECT_EQ(response->prediction().fingers(0).joint_positions_m_size(), 5);
  EXPECT_EQ(arena.SpaceAllocated(), kShortCallArenaBlockBytes);
  EXPECT_GT(arena.SpaceUsed(), kShortCallArenaBlockBytes / 4);  // the messages are on it
}

}  // namespace
}  // namespace grasp::server
