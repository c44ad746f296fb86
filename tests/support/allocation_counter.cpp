#include "allocation_counter.hpp"

#include <execinfo.h>
#include <unistd.h>

#include <atomic>
#include <cstddef>
#include <cstdlib>

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
std::atomic<long> g_trace_left{0};
thread_local bool t_in_trace = false;

void note_allocation() {
  if (!g_counting.load(std::memory_order_relaxed) || t_in_trace) return;
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (g_trace_left.load(std::memory_order_relaxed) > 0 && g_trace_left.fetch_sub(1) > 0) {
    t_in_trace = true;  // backtrace() may allocate on its first call
    void* frames[24];
    const int n = backtrace(frames, 24);
    static const char banner[] = "--- counted allocation ---\n";
    [[maybe_unused]] const auto w = write(2, banner, sizeof banner - 1);
    backtrace_symbols_fd(frames, n, 2);
    t_in_trace = false;
  }
}
}  // namespace

namespace kairos::testing {
void start_counting_allocations() {
  g_allocations = 0;
  if (const char* trace = std::getenv("KAIROS_ALLOCATION_TRACE")) g_trace_left = std::atol(trace);
  g_counting.store(true);
}
long stop_counting_allocations() {
  g_counting.store(false);
  return g_allocations.load();
}
}  // namespace kairos::testing

// glibc exports its allocator under __libc_* names; these count and forward.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

void* malloc(std::size_t n) {
  note_allocation();
  return __libc_malloc(n);
}
void* calloc(std::size_t k, std::size_t n) {
  note_allocation();
  return __libc_calloc(k, n);
}
void* realloc(void* p, std::size_t n) {
  note_allocation();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t alignment, std::size_t n) {
  note_allocation();
  return __libc_memalign(alignment, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  note_allocation();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  note_allocation();
  void* p = __libc_memalign(alignment, n);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}
