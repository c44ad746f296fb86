#include "kairos/dds/clock_follower.hpp"

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/dds/topics.hpp"

namespace kairos::dds {

int follow_clock(Participant& p, const ProcessOptions& o, long steps, const std::function<void(long, double)>& on_tick,
                 const std::function<void()>& flush) {
  auto clock = p.reader<msg::Clock, msg::ClockPubSubType>(topics::clock(), TopicKind::Stream);
  msg::Clock c;
  long last = -1;
  for (;;) {
    bool got = false, stop = false;
    long k = -1;
    double t = 0.0;
    const bool ok = p.wait_until(
        [&] {
          while (clock->take(c)) {
            if (c.stamp().run_id() != o.run_id) continue;
            if (c.action() == msg::CLOCK_STOP) {
              stop = true;
            } else if (c.stamp().step() >= last && c.stamp().step() >= k) {  // >= last: a repeat is answered again
              k = c.stamp().step();
              t = c.stamp().t();
              got = true;
            }
          }
          return got || stop;
        },
        after(last < 0 ? o.startup_timeout_s : o.step_timeout_s), &stop_requested());
    if (stop) return kExitOk;
    if (!ok) {
      if (stop_requested()) return kExitInterrupted;
      throw PeerTimeout("no clock tick from kairos-plant after step " + std::to_string(last) + " within " +
                        std::to_string(last < 0 ? o.startup_timeout_s : o.step_timeout_s) + " s");
    }
    on_tick(k, t);
    last = k;
    if (k >= steps) {
      flush();
      p.wait_until(
          [&] {
            while (clock->take(c))
              if (c.action() == msg::CLOCK_STOP) stop = true;
            return stop;
          },
          after(o.step_timeout_s), &stop_requested());
      return kExitOk;
    }
  }
}

}  // namespace kairos::dds
