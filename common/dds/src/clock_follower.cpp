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
  int matched() const { return reader_->matched(); }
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
                 const std::function<void()>& flush, const RenewingStartup& startup) {
  ParticipantWaiter waiter(p);
  // The writers first, the clock reader after them: the plant begins the run
  // only once this reader has matched its clock (its start-up barrier), and a
  // volatile writer sends nothing to a reader it has not matched yet, so a
  // run that began earlier lost this process's first samples (x0(0) at a
  // pinned agent). The agents' command writer comes last for the same reason.
  if (startup.missing)
    await_peers_renewing(waiter, std::chrono::duration<double>(Clock::now() - startup.started).count(), o.startup_timeout_s,
                         renew_participant_after(o), startup.renewals, renewal_stagger_s(startup.rank), startup.who, startup.missing);
  ClockReader clock(p, o.run_id);
  // Under way, the settled priority (kSettleAfterS of run time after the first tick heard).
  double first_t = -1.0;
  bool settled = o.settled_priority <= 0 || o.settled_priority == o.realtime_priority;
  const auto tick = [&](long k, double t) {
    on_tick(k, t);
    if (settled) return;
    if (first_t < 0) first_t = t;
    if (t - first_t >= kSettleAfterS) settled = true, settle_realtime_priority(o.settled_priority);
  };
  const ClockEnd end = follow_clock(waiter, clock, step_timeouts(o), steps, tick, flush);
  return end == ClockEnd::Interrupted ? kExitInterrupted : kExitOk;
}

}  // namespace kairos::dds
