// The process's own setsockopt() (kairos/dds/send_timeout.hpp): a send
// timeout the kernel would refuse is refused here, with the kernel's error
// and no change to the socket; everything else reaches the kernel.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>

#include "kairos/dds/send_timeout.hpp"

namespace kairos::dds {
namespace {

class SendTimeout : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_GE(fd_ = socket(AF_INET, SOCK_DGRAM, 0), 0); }
  void TearDown() override { close(fd_); }
  timeval current() const {
    timeval tv{};
    socklen_t length = sizeof tv;
    EXPECT_EQ(getsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &tv, &length), 0);
    return tv;
  }
  int fd_ = -1;
};

// What Fast DDS 2.9.1 sends before each datagram: a day, in microseconds.
TEST_F(SendTimeout, ADayInMicrosecondsIsRefusedAsTheKernelRefusesIt) {
  const timeval fast_dds{0, 86399999997};
  errno = 0;
  const long kernel = syscall(SYS_setsockopt, fd_, SOL_SOCKET, SO_SNDTIMEO, &fast_dds, sizeof fast_dds);
  const int kernel_errno = errno;
  ASSERT_EQ(kernel, -1);  // the oracle: the system call itself
  const long before = send_timeouts_refused();
  errno = 0;
  EXPECT_EQ(setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &fast_dds, sizeof fast_dds), -1);
  EXPECT_EQ(errno, kernel_errno);
  EXPECT_EQ(errno, EDOM);
  EXPECT_EQ(send_timeouts_refused(), before + 1);  // answered here, without the system call
  const timeval negative{0, -1};
  EXPECT_EQ(setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &negative, sizeof negative), -1);
  EXPECT_EQ(errno, EDOM);
  EXPECT_EQ(current().tv_sec, 0);  // the socket keeps its timeout: none
  EXPECT_EQ(current().tv_usec, 0);
}

TEST_F(SendTimeout, AValidTimeoutAndOtherOptionsReachTheKernel) {
  const long before = send_timeouts_refused();
  const timeval fifth{0, 200000};  // whole jiffies at HZ 100, 250, 300 and 1000
  ASSERT_EQ(setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &fifth, sizeof fifth), 0);
  EXPECT_EQ(current().tv_sec, 0);
  EXPECT_EQ(current().tv_usec, 200000);
  const timeval edge{0, 999999};  // the largest tv_usec the kernel takes (kept in jiffies)
  ASSERT_EQ(setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &edge, sizeof edge), 0);
  EXPECT_NEAR(current().tv_sec * 1e6 + current().tv_usec, 999999.0, 10001.0);
  EXPECT_EQ(send_timeouts_refused(), before);
  int one = 1, value = 0;
  socklen_t length = sizeof value;
  ASSERT_EQ(setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one), 0);
  ASSERT_EQ(getsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &value, &length), 0);
  EXPECT_EQ(value, 1);
  errno = 0;  // a short option is the kernel's to refuse, with its own error
  EXPECT_EQ(setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &one, sizeof one), -1);
  EXPECT_EQ(errno, EINVAL);
  errno = 0;
  EXPECT_EQ(setsockopt(-1, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one), -1);
  EXPECT_EQ(errno, EBADF);
}

}  // namespace
}  // namespace kairos::dds
