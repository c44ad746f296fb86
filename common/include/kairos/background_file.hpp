#pragma once
// A file that a step loop rewrites often (an agent's checkpoint), written on
// a thread of its own so that the step does not wait for the file system.
//
// Why: write_atomically renames a new file over the old one, and ext4 then
// starts writing the new file's data back at once (auto_da_alloc). Measured
// in a lockstep run of paper-baseline (2026-12-17): 2.2 ms per checkpoint
// in the open, write and rename against 0.3 ms to build and serialise it,
// with about one checkpoint every 15 steps of ~1.7 ms. So the write leaves
// the step's thread, and writes are at least `min_interval` apart: what is
// submitted in between is coalesced into the next write (the newest wins).
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace kairos {

class BackgroundFile {
 public:
  /// Nothing is written until the first submit; one write starts at least
  /// `min_interval` after the previous one began.
  explicit BackgroundFile(std::string path, std::chrono::milliseconds min_interval = std::chrono::milliseconds(0));
  /// Writes what is still waiting at once, then stops the thread (an error is logged).
  ~BackgroundFile();
  BackgroundFile(const BackgroundFile&) = delete;
  BackgroundFile& operator=(const BackgroundFile&) = delete;

  /// Hands `text` over and returns at once. If an earlier submission is still
  /// waiting (not yet begun), `text` replaces it: only the newest is written
  /// (superseded() counts the others). The file on disk is always one whole
  /// earlier submission (write_atomically). Rethrows, once, the
  /// std::runtime_error of a write that failed since the last call.
  void submit(std::string text);
  /// Writes what is waiting now (not after min_interval) and waits up to
  /// `timeout` until it is on disk; false if it is not by then. Rethrows a
  /// write's error like submit.
  bool flush(std::chrono::milliseconds timeout);

  /// A submission now would be written at once: nothing waits and
  /// min_interval has passed since the last write began. A caller whose
  /// content is costly to make can make it only then.
  bool ready() const;

  const std::string& path() const { return path_; }
  long submitted() const;   ///< submissions so far
  long written() const;     ///< submissions written to the file
  long superseded() const;  ///< submissions replaced by a newer one before their write began

 private:
  void run();
  void rethrow_failure();  ///< with mutex_ held

  const std::string path_;
  const std::chrono::milliseconds min_interval_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;  ///< a submission or the end
  std::condition_variable done_;  ///< a write finished
  std::optional<std::string> waiting_;
  bool writing_ = false, stopping_ = false, urgent_ = false;  ///< urgent_: a flush waits, skip the interval
  std::chrono::steady_clock::time_point next_write_{};  ///< the earliest start of the next write
  long submitted_ = 0, written_ = 0, superseded_ = 0;
  std::exception_ptr failure_;
  std::thread thread_;  ///< last: it starts once the members above exist
};

}  // namespace kairos
