#pragma once
// Time and waiting as the step protocol sees them, with no transport in here:
// the processes wait on their participant (participant.hpp), the unit tests
// on a simulated clock. Every wait has a deadline.
#include <chrono>
#include <functional>
#include <stdexcept>

namespace kairos::dds {

using Clock = std::chrono::steady_clock;

inline Clock::time_point after(Clock::time_point from, double seconds) {
  return from + std::chrono::microseconds(static_cast<long long>(seconds * 1e6));
}
inline Clock::time_point after(double seconds) { return after(Clock::now(), seconds); }

/// A peer did not answer in time: what() names the step and the peer.
class PeerTimeout : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Where a process waits for its inputs.
class StepWaiter {
 public:
  virtual ~StepWaiter() = default;
  virtual Clock::time_point now() const = 0;
  /// Re-evaluates `ready` whenever something may have arrived, until it is
  /// true (returns true), `deadline` passes or a stop is requested (false).
  virtual bool wait_until(const std::function<bool()>& ready, Clock::time_point deadline) = 0;
  /// SIGINT/SIGTERM (process.hpp) or the test's stop.
  virtual bool stop_requested() const = 0;
  /// Waits until `deadline` (or a stop) without waking for what arrives in
  /// between: the real-time plant's period, whose samples it takes at the
  /// end. By default a wait that nothing satisfies.
  virtual void sleep_until(Clock::time_point deadline) {
    wait_until([] { return false; }, deadline);
  }

  Clock::time_point after(double seconds) const { return dds::after(now(), seconds); }
};

/// Runs `work` on a thread of its own and waits up to `budget` for it to
/// end: true when it did. When it did not, its thread is left running,
/// detached, so `work` must hold by value everything it touches. For a
/// teardown that a library can deadlock (~Participant: Fast DDS 2.9 can
/// block an entity's deletion for good, docs/runtime.md): the caller goes
/// on, and the process ends with end_process (process.hpp).
bool finished_within(std::chrono::milliseconds budget, std::function<void()> work);

}  // namespace kairos::dds
