#pragma once
/// @file
/// Keeps gRPC 1.51 accepting connections when descriptors run short. Its accept loop stops for
/// good the first time accept4() fails with EMFILE (grpc#20418): a burst of idle connections up
/// to the descriptor limit left a server that never accepted again. grasp-server defines
/// accept4() itself (server/accept_guard.cc, exported from the executable, so that it interposes
/// libc's for libgrpc): a connection that would take one of the last descriptors (the reserve:
/// 1/16 of RLIMIT_NOFILE, at least 32) is closed at once, and on EMFILE a spare descriptor is
/// freed to accept and close the connection waiting; both then answer EAGAIN, on which gRPC
/// waits for the next connection instead of giving up. Refused connections are counted.

#include <cstdint>

namespace grasp::server {

/// Connections closed at once because descriptors ran short, since the start.
std::uint64_t ConnectionsRefusedForDescriptors();

/// Sets the spare descriptor aside (call once at start, after raising RLIMIT_NOFILE); true when
/// the guard is in place (this executable's accept4 is the one libgrpc calls).
bool InstallAcceptGuard();

}  // namespace grasp::server
