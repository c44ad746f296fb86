#pragma once
// Counts heap allocations made by this process between start() and stop().
// Link the kairos_allocation_counter object library into a binary to use it:
// it interposes the C allocator (malloc, calloc, realloc, aligned_alloc,
// posix_memalign, memalign), which Eigen's dynamic matrices and the default
// operator new both reach. free stays glibc's. Counting is process-wide (any
// thread) and costs one relaxed atomic load per allocation when off.
//
// With KAIROS_ALLOCATION_TRACE=N in the environment, the first N counted
// allocations print a backtrace to stderr (resolve with addr2line -e BINARY),
// which is how an allocation that a test reports is found.
namespace kairos::testing {

void start_counting_allocations();
/// Stops counting; the allocations counted since start.
long stop_counting_allocations();

/// Allocations per call of `f` over `calls` calls.
template <class F>
double allocations_per_call(F&& f, int calls = 100) {
  start_counting_allocations();
  for (int i = 0; i < calls; ++i) f();
  return static_cast<double>(stop_counting_allocations()) / calls;
}

}  // namespace kairos::testing
