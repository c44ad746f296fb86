#pragma once
// The receiving end of one link (faults.hpp): what a reader does with the
// samples the transport hands it, with no transport in here, so that the
// processes (through Inbox) and kairos-sim do exactly the same.
//
//   offer(sample, writer)  every sample from the transport: checked at once
//                          (a failing one is dropped and counted by reason,
//                          never kept); a good one is kept as the true sample
//                          of its step (the first per step; a different one
//                          from a second writer is a conflict, counted)
//   has(k)                 the true sample of step k is here (lockstep waits
//                          for this, or for the writer to lose liveliness),
//                          before step k is resolved
//   resolve(k)             step k: the link model turns the true samples into
//                          deliveries; each is checked again (an injected
//                          corruption is caught here) and the newest one that
//                          is not from the future and newer than the last
//                          accepted step is accepted. Nothing accepted: the
//                          reader holds its last accepted sample.
//   accept_late()          real time: a sample that arrives after its step
//                          was resolved (a late one) is used at the next
//                          resolve when nothing newer is accepted by then,
//                          and if the link model would have delivered it
//                          unchanged at its own step; otherwise it is
//                          refused as "late"; a second writer's different
//                          late sample of that step is a conflict, as in
//                          time. (Lockstep never resolves a
//                          step before its sample is here or its writer is
//                          lost, and kairos-sim offers every sample before
//                          its step: neither accepts late samples.)
//
// Counters by reason (reason_key of the check, plus "from the future",
// "stale", "duplicate", "superseded", "conflicting writers", "late") say what was
// refused; the log shows the first few of each reason in full.
//
// In steady state a link allocates nothing: the held samples' map nodes are
// recycled (with the vectors inside them), the accepted sample is assigned
// into the one held, and a delivery that the link model leaves unchanged is
// read where it is held, not copied. A link without faults resolved one step
// on (nearly every link, every step) takes step k's node out of the map as
// the accepted sample: no delivery list, no copy.
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "kairos/dds/messages.hpp"
#include "kairos/faults.hpp"
#include "kairos/scenario.hpp"

namespace kairos::dds {

/// Counts of refused samples by reason, and how often the reader had to hold.
struct LinkCounters {
  std::map<std::string, long> rejected;  ///< by reason
  long accepted = 0;
  long held = 0;  ///< resolved steps with nothing new accepted
  long late = 0;  ///< of the accepted: samples that came after their step was resolved (real time)
  long total_rejected() const {
    long n = 0;
    for (const auto& [k, v] : rejected) n += v;
    return n;
  }
};

/// {topic, accepted, held, rejected: {reason: count}} of one link (agent reports).
inline nlohmann::json link_json(const std::string& topic, const LinkCounters& c) {
  return {{"topic", topic}, {"accepted", c.accepted}, {"held", c.held}, {"late", c.late}, {"rejected", c.rejected}};
}

/// The counters of link_json's form back (a checkpoint's); throws
/// std::invalid_argument naming what is wrong when a count is missing or negative.
inline LinkCounters link_counters(const nlohmann::json& j) {
  auto count = [](const nlohmann::json& v, const std::string& what) {
    if (!v.is_number_integer() || v.get<long>() < 0) throw std::invalid_argument("link counters: " + what + " is not a count");
    return v.get<long>();
  };
  if (!j.is_object() || !j.contains("accepted") || !j.contains("held") || !j.contains("rejected") || !j["rejected"].is_object())
    throw std::invalid_argument("link counters: need accepted, held and rejected {reason: count}");
  LinkCounters c;
  c.accepted = count(j["accepted"], "accepted");
  c.held = count(j["held"], "held");
  if (j.contains("late")) c.late = count(j["late"], "late");  // absent in checkpoints of older builds
  for (const auto& [reason, v] : j["rejected"].items()) c.rejected[reason] = count(v, "rejected[" + reason + "]");
  return c;
}

template <class M>
class LinkReceiver {
 public:
  using Check = std::function<std::string(const M&)>;

  /// `name` is the topic (for the log); `check` the message's validator.
  LinkReceiver(std::string name, LinkModel model, Check check, const Scenario& scenario)
      : name_(std::move(name)), model_(std::move(model)), check_(std::move(check)), scenario_(scenario) {}

  /// A sample from the transport, from writer `writer` (any stable id);
  /// true when it passed the message check (whether kept or not: a step
  /// already resolved, a second writer's, or beyond the buffer).
  bool offer(const M& m, std::uint64_t writer = 0) { return offer_checked(m, check_(m), writer); }

  /// offer() of a sample whose check (this link's, a pure function of the
  /// sample) has already run and said `why` (empty: passed): kairos-sim
  /// checks a status once for all the readers it reaches.
  bool offer_checked(const M& m, const std::string& why, std::uint64_t writer = 0) {
    if (!why.empty()) {
      reject(why);
      return false;
    }
    const long k = m.stamp().step();
    if (k <= resolved_) {
      if (k == resolved_) repeat_ = true;  // lockstep recovery: the writer sent step k again
      if (accept_late_) keep_late(m, writer);
      return true;
    }
    auto it = true_.find(k);
    if (it != true_.end()) {
      if (it->second.writer != writer && !(it->second.sample == m) && !it->second.conflict) {
        it->second.conflict = true;  // once per step, however often the other writer repeats
        reject("conflicting writers: two different samples for step " + std::to_string(k));
      }
      return true;
    }
    if (true_.size() >= kMaxBuffered) {
      reject("stale: more than " + std::to_string(kMaxBuffered) + " steps ahead are buffered");
      return true;
    }
    if (free_.empty()) {
      true_.emplace(k, Held{m, writer, false});
      return true;
    }
    auto node = std::move(free_.back());  // a recycled node: its sample's vectors keep their storage
    free_.pop_back();
    node.key() = k;
    node.mapped().sample = m;
    node.mapped().writer = writer;
    node.mapped().conflict = false;
    true_.insert(std::move(node));
    return true;
  }

  bool has(long k) const { return true_.count(k) > 0; }

  /// Real time: keep a late sample for the next resolve (see the header).
  void accept_late() { accept_late_ = true; }

  /// Resolves every step up to k (once each); true when a sample was accepted.
  bool resolve(long k) {
    if (k <= resolved_) return false;
    if (model_.identity() && k == resolved_ + 1) return accept_as_offered(k);
    const long before = accepted_step_;
    const M* best = nullptr;  // where it is held, or best_copy_ when the link model changed it
    long best_step = accepted_step_;
    superseded_.clear();  // steps of valid samples a newer one superseded, for the counters
    for (long j = std::max(resolved_ + 1, k - kMaxBuffered); j <= k; ++j) {
      model_.deliveries(j, deliveries_);
      for (const Delivery& d : deliveries_) {
        const M* src = find(d.source_step);
        if (!src) continue;  // never arrived (the writer was silent or dead)
        const M* m = src;    // unchanged: it passed the check when offered
        if (d.stamp_step != d.source_step || d.corruption) {
          candidate_ = *src;
          if (d.stamp_step != d.source_step) {  // freeze: a stuck writer's payload, a current stamp
            auto st = candidate_.stamp();
            st.step(d.stamp_step);
            st.t(static_cast<double>(d.stamp_step) * scenario_.time.dt);
            candidate_.stamp(st);
          }
          if (d.corruption) corrupt(candidate_, *d.corruption, scenario_);
          const std::string why = check_(candidate_);
          if (!why.empty()) {
            reject(why);
            continue;
          }
          m = &candidate_;
        }
        const long s = m->stamp().step();
        if (s > k) {
          reject("from the future: step " + std::to_string(s) + " delivered at step " + std::to_string(k));
        } else if (s <= before) {
          reject(s == before ? "duplicate: step " + std::to_string(s) + " again" : "stale: step " + std::to_string(s) + " after " + std::to_string(before));
        } else if (best && s == best_step) {
          reject("duplicate: step " + std::to_string(s) + " twice");
        } else if (!best || s > best_step) {
          if (best) superseded_.push_back(best_step);
          if (m == &candidate_) {
            std::swap(candidate_, best_copy_);
            m = &best_copy_;
          }
          best = m;
          best_step = s;
        } else {
          superseded_.push_back(s);
        }
      }
    }
    for (long r : superseded_) reject("superseded: step " + std::to_string(r) + " arrived with a newer one");
    if (!best && late_step_ > before) {  // nothing newer came: the late sample is the freshest there is
      best = &late_;
      best_step = late_step_;
      ++counters_.late;
    }
    if (!best && !latest_ptr_ && find(k)) {
      // Nothing was ever accepted (an agent resuming under a fault): take the
      // true sample of this step rather than having no value at all.
      best = find(k);
      best_step = k;
    }
    return accept(k, best, best_step);
  }

  /// Forgets the samples before step k unseen (a reader joining late);
  /// the next resolve starts at k.
  void skip_to(long k) {
    if (k - 1 <= resolved_) return;
    resolved_ = k - 1;
    late_step_ = -1;
    while (!true_.empty() && true_.begin()->first < k) recycle(true_.begin());
  }

  /// The last accepted sample (held while nothing new is accepted), null
  /// before the first; valid until the next resolve() or skip_to().
  const M* latest() const { return latest_ptr_; }
  long latest_step() const { return accepted_step_; }
  /// The newest step of a true sample held (real time: how far the writer is).
  long newest_offered() const { return true_.empty() ? resolved_ : std::max(resolved_, true_.rbegin()->first); }
  /// True (once) when a sample of the last resolved step came again.
  bool take_repeat() {
    const bool r = repeat_;
    repeat_ = false;
    return r;
  }
  const LinkCounters& counters() const { return counters_; }
  /// Adds the counts of an earlier incarnation of this link (a restarted
  /// agent's checkpoint), so that a run's account survives a crash.
  void carry_counters(const LinkCounters& before) {
    counters_.accepted += before.accepted;
    counters_.held += before.held;
    counters_.late += before.late;
    for (const auto& [k, v] : before.rejected) counters_.rejected[k] += v;
  }
  const std::string& name() const { return name_; }

 private:
  static constexpr long kMaxBuffered = 1100;  ///< > the longest delay (1000 steps)
  static constexpr std::size_t kMaxFree = 8;
  struct Held {
    M sample;
    std::uint64_t writer;
    bool conflict = false;
  };
  // Ends resolve(k): `best`, of step best_step, is the accepted sample, or
  // null when the reader holds.
  bool accept(long k, const M* best, long best_step) {
    resolved_ = k;
    late_step_ = -1;  // used now, or older than what was accepted
    if (best) {  // before prune(), which may recycle the node best points into
      if (latest_) *latest_ = *best;  // assigned: the vectors keep their storage
      else latest_.emplace(*best);
      latest_ptr_ = &*latest_;
      accepted_step_ = best_step;
      ++counters_.accepted;
    } else {
      ++counters_.held;
    }
    prune();
    return best != nullptr;
  }
  // resolve(k) of a link without faults, one step on: its one delivery is
  // step k as offered (it passed the check then), accepted when it came
  // (every earlier step is decided, so it is newer than the last accepted),
  // else the reader holds. No later delivery asks for step k, so its node
  // leaves the map as the accepted sample: nothing is copied.
  bool accept_as_offered(long k) {
    auto it = true_.find(k);
    if (it == true_.end()) {
      if (late_step_ <= accepted_step_) return accept(k, nullptr, accepted_step_);
      ++counters_.late;
      return accept(k, &late_, late_step_);
    }
    if (!latest_node_.empty() && free_.size() < kMaxFree) free_.push_back(std::move(latest_node_));
    latest_node_ = true_.extract(it);
    latest_ptr_ = &latest_node_.mapped().sample;
    resolved_ = accepted_step_ = k;
    ++counters_.accepted;
    prune();
    return true;
  }
  // A sample of step j <= resolved_ (real time): kept when it is newer than
  // what the reader holds and than a late one kept already, and the link
  // model would have delivered it unchanged at step j; refused otherwise
  // (a repeat of either is ignored).
  void keep_late(const M& m, std::uint64_t writer) {
    const long j = m.stamp().step();
    if (j == late_step_ && writer != late_writer_ && !(late_ == m) && !late_conflict_) {
      late_conflict_ = true;  // as in time: the first sample is kept, the conflict counted once
      reject("conflicting writers: two different samples for step " + std::to_string(j));
      return;
    }
    if (j == accepted_step_ || j == late_step_) return;  // a repeat of what the reader has
    if (j < accepted_step_ || j < late_step_) {
      reject("late: step " + std::to_string(j) + " came after step " + std::to_string(std::max(accepted_step_, late_step_)) +
             " was accepted");
      return;
    }
    if (!model_.identity()) {
      model_.deliveries(j, deliveries_);
      const bool plain = std::any_of(deliveries_.begin(), deliveries_.end(), [j](const Delivery& d) {
        return d.source_step == j && d.stamp_step == j && !d.corruption;
      });
      if (!plain) {
        reject("late: step " + std::to_string(j) + " came after its step was resolved, and the link's faults change it");
        return;
      }
    }
    late_ = m;  // assigned: its vectors keep their storage
    late_step_ = j;
    late_writer_ = writer;
    late_conflict_ = false;
  }
  const M* find(long step) const {
    auto it = true_.find(step);
    if (it != true_.end()) return &it->second.sample;
    auto p = pinned_.find(step);
    return p == pinned_.end() ? nullptr : &p->second;
  }
  // Keeps what a later delivery can still ask for: the last max_delay steps,
  // and the first step of every freeze window.
  void prune() {
    while (!true_.empty() && true_.begin()->first < resolved_ - model_.max_delay()) {
      if (model_.identity() == false && model_.pinned(true_.begin()->first))
        pinned_.emplace(true_.begin()->first, true_.begin()->second.sample);
      recycle(true_.begin());
    }
  }
  // Keeps a few freed nodes for the next samples (a long delay's backlog is freed).
  void recycle(typename std::map<long, Held>::iterator it) {
    if (free_.size() < kMaxFree) free_.push_back(true_.extract(it));
    else true_.erase(it);
  }
  void reject(const std::string& why) {
    const auto key = reason_key(why);
    if (++counters_.rejected[key] <= 3) spdlog::warn("dropped a sample on {}: {}", name_, why);
  }

  std::string name_;
  LinkModel model_;
  Check check_;
  const Scenario& scenario_;
  std::map<long, Held> true_;
  std::vector<typename std::map<long, Held>::node_type> free_;  ///< recycled nodes of true_
  std::map<long, M> pinned_;
  std::optional<M> latest_;  ///< the general path's accepted sample
  typename std::map<long, Held>::node_type latest_node_;  ///< accept_as_offered()'s
  const M* latest_ptr_ = nullptr;  ///< the last accepted sample: in latest_ or latest_node_
  // resolve()'s buffers
  std::vector<Delivery> deliveries_;
  std::vector<long> superseded_;
  M candidate_, best_copy_;
  M late_;               ///< accept_late(): the newest late sample, of step late_step_
  long late_step_ = -1;  ///< -1: none
  std::uint64_t late_writer_ = 0;
  bool late_conflict_ = false;
  bool accept_late_ = false;
  long accepted_step_ = -1;
  long resolved_ = -1;
  bool repeat_ = false;
  LinkCounters counters_;
};

/// Counters of several links, summed by reason, as JSON-ready maps.
template <class Links>
std::map<std::string, long> rejected_by_reason(const Links& links) {
  std::map<std::string, long> out;
  for (const auto& l : links)
    for (const auto& [k, v] : l.counters().rejected) out[k] += v;
  return out;
}

}  // namespace kairos::dds
