#pragma once
// One reader's samples, sorted by step. `poll(step)` takes everything the
// reader holds: older steps are stale and dropped, later steps are kept for
// later, and a sample for `step` is used only if `check` accepts it (an empty
// string); otherwise it is dropped, counted by reason and logged (at most a
// few times per reason). A sample repeating the last accepted step is a
// request to repeat (the lockstep protocol's recovery from a lost sample):
// `take_repeat()` reports it once.
#include <spdlog/spdlog.h>

#include <map>
#include <memory>
#include <optional>
#include <string>

#include "kairos/dds/participant.hpp"

namespace kairos::dds {

template <class M>
class Inbox {
 public:
  using Check = std::function<std::string(const M&, long step)>;

  Inbox(std::unique_ptr<Reader<M>> reader, Check check) : reader_(std::move(reader)), check_(std::move(check)) {}

  /// Takes what the reader holds; true when a valid sample for `step` is here.
  bool poll(long step) {
    M m;
    while (reader_->take(m)) {
      const long k = m.stamp().step();
      if (current_ && k == current_step_ && k < step) {
        repeat_ = true;
        continue;
      }
      if (k < step) {
        ++stale_;
        continue;
      }
      if (future_.size() < kMaxBuffered) future_.emplace(k, std::move(m));  // keep the first per step; no copy
    }
    while (!future_.empty() && future_.begin()->first < step) future_.erase(future_.begin()), ++stale_;
    if (current_ && current_step_ == step) return true;
    auto it = future_.find(step);
    if (it == future_.end()) return false;
    const std::string why = check_(it->second, step);
    if (why.empty()) {
      current_ = std::move(it->second);
      current_step_ = step;
      future_.erase(it);
      return true;
    }
    reject(why);
    future_.erase(it);
    return false;
  }

  /// The accepted sample for the last polled step.
  const M& get() const { return *current_; }
  bool has(long step) const { return current_ && current_step_ == step; }
  /// Latest accepted sample of any step (real-time mode).
  const std::optional<M>& latest() const { return current_; }
  long latest_step() const { return current_ ? current_step_ : -1; }

  /// Real-time mode: accept the newest valid sample whatever its step.
  bool poll_latest() {
    M m;
    bool got = false;
    while (reader_->take(m)) {
      const long k = m.stamp().step();
      if (current_ && k <= current_step_) {
        ++stale_;
        continue;
      }
      const std::string why = check_(m, k);
      if (!why.empty()) {
        reject(why);
        continue;
      }
      current_ = std::move(m);
      current_step_ = k;
      got = true;
    }
    return got;
  }

  /// True (once) when the last accepted step was sent again since the last call.
  bool take_repeat() {
    const bool r = repeat_;
    repeat_ = false;
    return r;
  }

  Reader<M>& reader() { return *reader_; }
  long rejected() const { return rejected_; }
  long stale() const { return stale_; }
  const std::map<std::string, long>& rejected_by_reason() const { return reasons_; }

 private:
  static constexpr std::size_t kMaxBuffered = 64;
  void reject(const std::string& why) {
    ++rejected_;
    if (++reasons_[why] <= 3) spdlog::warn("dropped a sample on {}: {}", reader_->topic(), why);
  }
  std::unique_ptr<Reader<M>> reader_;
  Check check_;
  std::map<long, M> future_;
  std::optional<M> current_;
  long current_step_ = -1;
  long rejected_ = 0, stale_ = 0;
  bool repeat_ = false;
  std::map<std::string, long> reasons_;
};

}  // namespace kairos::dds
