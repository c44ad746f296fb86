#pragma once
// The thread id Fast DDS asks for on every reader operation, from a cache.
//
// Debian's libfastrtps 2.9.1 is built without NDEBUG, so its WriterProxy
// checks assert(get_mutex_owner() == get_thread_id()) in every operation on
// a matched writer, and get_thread_id() is syscall(SYS_gettid): about 90
// system calls a step in a ring32 agent, each about 1 us on these VMs
// (docs/benchmarks.md, "gettid"). Every executable that links kairos_dds
// defines syscall() itself, and Fast DDS's calls bind to it: SYS_gettid is
// answered from a per-thread cache (a thread's id never changes; a forked
// child fills its own), every other number goes on to libc's syscall().
namespace kairos::dds {

/// The calling thread's kernel id, cached (what syscall(SYS_gettid) returns).
long cached_thread_id() noexcept;

/// How many SYS_gettid calls the cache answered on the calling thread (for tests).
long cached_thread_id_answers() noexcept;

}  // namespace kairos::dds
