#pragma once
/// @file
/// The protobuf arena of a short call (work run on gRPC's callback thread, UnaryMethod::on_pool
/// false): its request and response are created on it, so that one block serves the whole call
/// instead of an allocation per message and repeated field.

#include <google/protobuf/arena.h>

#include <cstddef>

namespace grasp::server {

/// The first block, bytes: it holds a PredictGrasp's request and response (about 4.4 KB of
/// messages for the example layout, joint positions and Jacobian included).
inline constexpr std::size_t kShortCallArenaBlockBytes = 8192;

/// Arena options with that first block. The largest block is set too: protobuf 3.21 takes
/// options whose first block is its default largest (8 KB) for its default policy, whose blocks
/// grow from 256 bytes (five blocks for the same 4.4 KB).
inline google::protobuf::ArenaOptions ShortCallArenaOptions() {
  google::protobuf::ArenaOptions options;
  options.start_block_size = kShortCallArenaBlockBytes;
  options.max_block_size = 8 * kShortCallArenaBlockBytes;
  return options;
}

}  // namespace grasp::server
