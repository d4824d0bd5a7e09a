#include "server/accept_guard.h"

#include <dlfcn.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>

namespace {

using Accept4 = int (*)(int, sockaddr*, socklen_t*, int);

std::atomic<std::uint64_t> refused{0};
std::atomic<int> spare_fd{-1};
std::atomic<bool> installed{false};

Accept4 RealAccept4() {
  static const Accept4 real = reinterpret_cast<Accept4>(dlsym(RTLD_NEXT, "accept4"));
  return real;
}

// The lowest descriptor a connection may not take: below the soft limit by the reserve.
int FirstReservedDescriptor() {
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY) return 1 << 30;
  const long soft = static_cast<long>(limit.rlim_cur);
  const long reserve = soft / 16 > 32 ? soft / 16 : 32;
  return static_cast<int>(soft > reserve ? soft - reserve : soft / 2);
}

// Accepts and closes every connection waiting on `listener`, freeing the spare descriptor when
// none is left to accept with. Returns -1 with errno EAGAIN (gRPC then waits for the next one).
int RefuseWaitingConnections(int listener) {
  const Accept4 real = RealAccept4();
  if (spare_fd.load() < 0) spare_fd.store(::open("/dev/null", O_RDONLY | O_CLOEXEC));
  for (int i = 0; i < 100000; ++i) {
    int fd = real(listener, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0 && (errno == EMFILE || errno == ENFILE)) {
      const int spare = spare_fd.exchange(-1);
      if (spare < 0) break;  // nothing to free: leave the rest in the kernel's queue
      ::close(spare);
      fd = real(listener, nullptr, nullptr, SOCK_CLOEXEC);
      spare_fd.store(::open("/dev/null", O_RDONLY | O_CLOEXEC));
    }
    if (fd < 0) break;  // EAGAIN: the queue is empty (or another error: give up here)
    ::close(fd);
    refused.fetch_add(1, std::memory_order_relaxed);
  }
  errno = EAGAIN;
  return -1;
}

}  // namespace

// Interposes libc's accept4 for the whole process (exported from the executable: see the header).
extern "C" int accept4(int listener, sockaddr* address, socklen_t* length, int flags) {
  const Accept4 real = RealAccept4();
  if (real == nullptr) {
    errno = ENOSYS;
    return -1;
  }
  const int fd = real(listener, address, length, flags);
  if (!installed.load(std::memory_order_relaxed)) return fd;
  if (fd >= 0) {
    if (fd < FirstReservedDescriptor()) return fd;
    ::close(fd);
    refused.fetch_add(1, std::memory_order_relaxed);
    return RefuseWaitingConnections(listener);
  }
  if (errno == EMFILE || errno == ENFILE) return RefuseWaitingConnections(listener);
  return fd;
}

namespace grasp::server {

std::uint64_t ConnectionsRefusedForDescriptors() { return refused.load(std::memory_order_relaxed); }

bool InstallAcceptGuard() {
  if (spare_fd.load() < 0) spare_fd.store(::open("/dev/null", O_RDONLY | O_CLOEXEC));
  // This definition is the one the process's calls reach only when the executable exports it.
  const auto reached = reinterpret_cast<void*>(dlsym(RTLD_DEFAULT, "accept4"));
  installed.store(reached == reinterpret_cast<void*>(&::accept4));
  return installed.load();
}

}  // namespace grasp::server
