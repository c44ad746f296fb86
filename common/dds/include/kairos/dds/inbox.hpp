#pragma once
// One reader's samples, through the receiving end of its link (link.hpp):
// the transport adapter around LinkReceiver, and the step protocol's input
// (step_protocol.hpp). `poll(k)` takes what the reader
// holds and says whether the true sample of step k is here; `ready(k)` is
// also true when no writer is alive any more (DDS liveliness), so lockstep
// never waits on a dead peer; `resolve(k)` decides what the reader uses at
// step k (the newest valid delivery, else it holds the last one).
#include <memory>
#include <type_traits>

#include "kairos/dds/link.hpp"
#include "kairos/dds/participant.hpp"
#include "kairos/dds/step_protocol.hpp"

namespace kairos::dds {

template <class M>
class Inbox final : public StepInput {
 public:
  Inbox(std::unique_ptr<Reader<M>> reader, LinkReceiver<M> link) : reader_(std::move(reader)), link_(std::move(link)) {}

  /// Takes what the reader holds; true when the true sample of step k is here.
  bool poll(long k) override {
    drain();
    return link_.has(k);
  }
  /// The step can be decided: its sample is here, or no writer is alive.
  bool ready(long k) override {
    if (poll(k)) return true;
    const bool alive = reader_->alive();
    if (!alive && !writer_lost_) spdlog::warn("{}: no live writer (DDS liveliness lost) at step {}; not waiting for it", reader_->topic(), k);
    if (alive && writer_lost_) spdlog::info("{}: a live writer again at step {}", reader_->topic(), k);
    writer_lost_ = !alive;
    return !alive;
  }
  /// Decides step k (see LinkReceiver::resolve); true when a new sample was accepted.
  bool resolve(long k) {
    drain();
    return link_.resolve(k);
  }
  /// Takes what the reader holds without deciding anything.
  void drain() override {
    drain([](const M&) {});
  }
  /// The same, and `seen(sample)` for every sample that passed the check,
  /// late ones included; `seen(sample, received_unix_ns)` also gets when the
  /// transport delivered it (Reader::take; the plant times its commands
  /// with it).
  template <class Seen>
  void drain(Seen&& seen) {
    M m;
    std::uint64_t writer = 0;
    long long received = 0;
    while (reader_->take(m, &writer, nullptr, &received))
      if (link_.offer(m, writer)) {
        if constexpr (std::is_invocable_v<Seen, const M&, long long>) seen(m, received);
        else seen(m);
      }
  }

  /// Joining late (a restarted agent): forget everything before step k.
  void skip_to(long k) override {
    drain();
    link_.skip_to(k);
  }
  /// Real time: a late sample is used at the next step (LinkReceiver::accept_late).
  void accept_late() { link_.accept_late(); }
  const M* latest() const { return link_.latest(); }
  long latest_step() const { return link_.latest_step(); }
  long newest_offered() const override { return link_.newest_offered(); }
  bool take_repeat() override { return link_.take_repeat(); }
  bool writer_alive() const override { return reader_->alive(); }
  const LinkCounters& counters() const { return link_.counters(); }
  void carry_counters(const LinkCounters& before) { link_.carry_counters(before); }
  Reader<M>& reader() { return *reader_; }
  const Reader<M>& reader() const { return *reader_; }

 private:
  std::unique_ptr<Reader<M>> reader_;
  LinkReceiver<M> link_;
  bool writer_lost_ = false;
};

}  // namespace kairos::dds
