// Running out of file descriptors: gRPC 1.51 stops accepting for good the first time accept4()
// fails with EMFILE (grpc#20418). With its limit lowered to 512 descriptors, a burst of 600 idle
// TCP connections took the server there, and after the burst closed it never accepted again.
// The accept guard (server/accept_guard.h) refuses the connections that would take the last
// descriptors, so the server serves again soon after the burst closes.
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include "tests/support/server_process.h"

namespace grasp {
namespace {

bool ServesWithin(const test::ServerProcess& server, std::chrono::milliseconds within,
                  double* after_s) {
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < within) {
    client::ClientOptions options = server.ClientOptionsFor();
    options.max_attempts = 1;
    options.deadline = std::chrono::milliseconds(500);
    client::GraspClient client(options);  // a new channel each time: no reconnect backoff
    bool serving = false;
    if (client.CheckHealth("", &serving).ok() && serving) {
      *after_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

TEST(Connections, AServerOutOfDescriptorsServesAgainSoonAfterTheBurstCloses) {
  // This process holds the burst's 600 sockets.
  rlimit own{};
  ASSERT_EQ(getrlimit(RLIMIT_NOFILE, &own), 0);
  own.rlim_cur = own.rlim_max;
  ASSERT_EQ(setrlimit(RLIMIT_NOFILE, &own), 0);
  ASSERT_GE(own.rlim_cur, 800u) << "this test needs 800 descriptors";

  test::ServerProcess server;
  client::GraspClient client(server.ClientOptionsFor());
  ASSERT_TRUE(test::WaitHealthy(client));
  const rlimit lowered{512, 512};
  ASSERT_EQ(prlimit(server.pid(), RLIMIT_NOFILE, &lowered, nullptr), 0)
      << "cannot lower the server's limit";

  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(server.port()));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::vector<int> burst;
  for (int i = 0; i < 600; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK, 0);
    ASSERT_GE(fd, 0);
    (void)::connect(fd, reinterpret_cast<const sockaddr*>(&address),
                    sizeof address);  // EINPROGRESS
    burst.push_back(fd);
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));  // the server accepts what it can
  for (int fd : burst) ::close(fd);

  double after_s = 0.0;
  ASSERT_TRUE(ServesWithin(server, std::chrono::seconds(5), &after_s))
      << "the server did not serve within 5 s after the burst closed";
  std::printf(
      "600 idle connections against a 512-descriptor server: serving again %.2f s after they "
      "closed\n",
      after_s);
  EXPECT_EQ(::kill(server.pid(), 0), 0) << "the server is still running";
}

}  // namespace
}  // namespace grasp
