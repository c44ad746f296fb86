// The process's own syscall() (kairos/dds/thread_id.hpp): SYS_gettid from a
// per-thread cache that equals the kernel's answer, in every thread and in a
// forked child; every other system call passed on to libc unchanged.
#include <gtest/gtest.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <set>
#include <thread>
#include <vector>

#include "kairos/dds/thread_id.hpp"

namespace kairos::dds {
namespace {

TEST(ThreadId, GettidIsTheKernelsInEveryThreadAndIsAnsweredFromTheCache) {
  const long before = cached_thread_id_answers();
  EXPECT_EQ(syscall(SYS_gettid), static_cast<long>(::gettid()));
  EXPECT_EQ(syscall(SYS_gettid), static_cast<long>(::gettid()));
  EXPECT_EQ(cached_thread_id_answers(), before + 2);  // answered here, not by libc
  std::vector<long> seen(4), kernel(4);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < seen.size(); ++i)
    threads.emplace_back([&, i] {
      seen[i] = syscall(SYS_gettid);
      kernel[i] = ::gettid();
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(seen, kernel);
  EXPECT_EQ(std::set<long>(seen.begin(), seen.end()).size(), seen.size());  // one id per thread
  EXPECT_EQ(std::set<long>(seen.begin(), seen.end()).count(::gettid()), 0u);
}

TEST(ThreadId, OtherSystemCallsReachTheKernelWithTheirArgumentsAndErrors) {
  EXPECT_EQ(syscall(SYS_getpid), static_cast<long>(::getpid()));
  char buf[8];
  errno = 0;
  EXPECT_EQ(syscall(SYS_read, -1, buf, sizeof buf), -1);  // six arguments passed on, the error kept
  EXPECT_EQ(errno, EBADF);
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  EXPECT_EQ(syscall(SYS_write, fds[1], "kairos", 6), 6);
  EXPECT_EQ(syscall(SYS_read, fds[0], buf, sizeof buf), 6);
  close(fds[0]), close(fds[1]);
}

TEST(ThreadId, AForkedChildHasItsOwnId) {
  (void)syscall(SYS_gettid);  // the parent's id cached before the fork
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) _exit(syscall(SYS_gettid) == ::gettid() && ::gettid() == ::getpid() ? 0 : 1);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
}

}  // namespace
}  // namespace kairos::dds
