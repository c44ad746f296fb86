#include "kairos/dds/thread_id.hpp"

#include <dlfcn.h>
#include <pthread.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstdarg>

namespace kairos::dds {
namespace {
thread_local long cached_tid = 0;
thread_local long answers = 0;  // this thread's, for tests

using SyscallFn = long (*)(long, ...);
SyscallFn libc_syscall() noexcept {
  static const auto f = reinterpret_cast<SyscallFn>(dlsym(RTLD_NEXT, "syscall"));
  return f;
}

// A forked child's one thread is a new kernel thread: its id is its own.
[[maybe_unused]] const int registered = pthread_atfork(nullptr, nullptr, [] { cached_tid = 0; });
}  // namespace

long cached_thread_id() noexcept {
  if (cached_tid == 0) cached_tid = ::gettid();  // glibc's wrapper: the system call itself
  return cached_tid;
}

long cached_thread_id_answers() noexcept { return answers; }

}  // namespace kairos::dds

// Interposed on libc's syscall() for the whole process (thread_id.hpp).
// Arguments are passed on as six longs, as libc's own syscall() reads them.
extern "C" long syscall(long number, ...) noexcept {
  if (number == SYS_gettid) {
    ++kairos::dds::answers;
    return kairos::dds::cached_thread_id();
  }
  va_list ap;
  va_start(ap, number);
  long a[6];
  for (auto& x : a) x = va_arg(ap, long);
  va_end(ap);
  const auto real = kairos::dds::libc_syscall();
  if (!real) {
    errno = ENOSYS;
    return -1;
  }
  return real(number, a[0], a[1], a[2], a[3], a[4], a[5]);
}
