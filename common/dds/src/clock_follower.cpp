#include "kairos/dds/clock_follower.hpp"

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/dds/topics.hpp"

namespace kairos::dds {

namespace {

// The step protocol's clock input on kairos/clock: this run's ticks only.
class ClockReader final : public ClockInput {
 public:
  ClockReader(Participant& p, unsigned long long run_id)
      : reader_(p.reader<msg::Clock, msg::ClockPubSubType>(topics::clock(), TopicKind::Stream)), run_id_(run_id) {}
  bool take(ClockTick& tick) override {
    while (reader_->take(c_)) {
      if (c_.stamp().run_id() != run_id_) continue;
      tick = {static_cast<long>(c_.stamp().step()), c_.stamp().t(), c_.action() == msg::CLOCK_STOP};
      return true;
    }
    return false;
  }

 private:
  std::unique_ptr<Reader<msg::Clock>> reader_;
  unsigned long long run_id_;
  msg::Clock c_;
};

}  // namespace

int follow_clock(Participant& p, const ProcessOptions& o, long steps, const std::function<void(long, double)>& on_tick,
                 const std::function<void()>& flush) {
  ClockReader clock(p, o.run_id);
  ParticipantWaiter waiter(p);
  const ClockEnd end = follow_clock(waiter, clock, step_timeouts(o), steps, on_tick, flush);
  return end == ClockEnd::Interrupted ? kExitInterrupted : kExitOk;
}

}  // namespace kairos::dds
