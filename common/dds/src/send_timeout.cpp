#include "kairos/dds/send_timeout.hpp"

#include <dlfcn.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <cerrno>
#include <cstring>

namespace kairos::dds {
namespace {
thread_local long refused = 0;

using SetsockoptFn = int (*)(int, int, int, const void*, socklen_t);
SetsockoptFn libc_setsockopt() noexcept {
  static const auto f = reinterpret_cast<SetsockoptFn>(dlsym(RTLD_NEXT, "setsockopt"));
  return f;
}

// The kernel's first check of a send timeout (net/core/sock.c,
// sock_set_timeout): a tv_usec outside [0, 1 000 000) is EDOM.
bool kernel_refuses(int level, int name, const void* value, socklen_t length) noexcept {
  if (level != SOL_SOCKET || name != SO_SNDTIMEO || value == nullptr || length < sizeof(timeval)) return false;
  timeval tv;
  std::memcpy(&tv, value, sizeof tv);
  return tv.tv_usec < 0 || tv.tv_usec >= 1000000;
}
}  // namespace

long send_timeouts_refused() noexcept { return refused; }

}  // namespace kairos::dds

// Interposed on libc's setsockopt() for the whole process (send_timeout.hpp).
// For a descriptor that is not a socket the kernel would say EBADF or
// ENOTSOCK first; this says EDOM. Either way the call fails and changes nothing.
extern "C" int setsockopt(int fd, int level, int name, const void* value, socklen_t length) noexcept {
  if (kairos::dds::kernel_refuses(level, name, value, length)) {
    ++kairos::dds::refused;
    errno = EDOM;
    return -1;
  }
  const auto real = kairos::dds::libc_setsockopt();
  if (!real) {
    errno = ENOSYS;
    return -1;
  }
  return real(fd, level, name, value, length);
}
