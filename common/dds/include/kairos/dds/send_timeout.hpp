#pragma once
// The send timeout Fast DDS sets before every UDP datagram, refused without
// a system call when the kernel would refuse it.
//
// Fast DDS 2.9.1's UDPTransportInterface::send() calls
// setsockopt(SO_SNDTIMEO) before each datagram, with the time left to its
// send deadline all in tv_usec. That deadline is about a day away, and the
// kernel refuses any tv_usec outside [0, 1 000 000) with EDOM before it
// touches the socket: so each call fails, Fast DDS ignores the failure, and
// the call costs a system call, about 1 us on these VMs. A paper step sends
// some 60 datagrams (docs/benchmarks.md, "setsockopt"). Every executable
// that links kairos_dds defines setsockopt() itself, and Fast DDS's calls
// bind to it: SO_SNDTIMEO with such a tv_usec fails with EDOM at once, as
// the kernel would for a socket; every other call goes on to libc.
namespace kairos::dds {

/// How many setsockopt(SO_SNDTIMEO) calls were refused here on the calling
/// thread without a system call (for tests).
long send_timeouts_refused() noexcept;

}  // namespace kairos::dds
