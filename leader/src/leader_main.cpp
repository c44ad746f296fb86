// kairos-leader: publishes the leader's state x0(k) on kairos/leader/state
// for every clock tick k of the plant.
#include <spdlog/spdlog.h>

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/dds/inbox.hpp"
#include "kairos/dds/messages.hpp"
#include "kairos/dds/process.hpp"
#include "kairos/dds/topics.hpp"
#include "kairos/leader/leader.hpp"

namespace msg = kairos::msg;
using namespace kairos;
using namespace kairos::dds;

int main(int argc, char** argv) {
  ProcessOptions o;
  return process_main(
      "kairos-leader: the leader of a Kairos run; on each clock tick k of kairos-plant it publishes x0(k).", argc, argv,
      o, nullptr, [&] {
        spdlog::set_pattern("[%H:%M:%S.%e] [kairos-leader] [%l] %v");
        const Scenario s = load_process_scenario(o);
        Participant p(participant_options(o, "kairos-leader"));
        const bool realtime = o.mode == "realtime";
        auto clock = p.reader<msg::Clock, msg::ClockPubSubType>(topics::clock(), TopicKind::Stream);
        auto out = p.writer<msg::LeaderState, msg::LeaderStatePubSubType>(topics::leader_state(),
                                                                          realtime ? TopicKind::Latest : TopicKind::Stream);
        leader::Leader world(s.leader, s.time.dt);
        long k_world = 0;
        msg::Clock c;
        for (;;) {
          bool got = false, stop = false;
          long k = 0;
          const bool ok = p.wait_until(
              [&] {
                while (clock->take(c)) {
                  if (c.stamp().run_id() != o.run_id) continue;
                  if (c.action() == msg::CLOCK_STOP) stop = true;
                  else if (c.stamp().step() >= k_world) k = c.stamp().step(), got = true;
                }
                return got || stop;
              },
              after(k_world == 0 ? o.startup_timeout_s : o.step_timeout_s), &stop_requested());
          if (stop) return kExitOk;
          if (!ok) {
            if (stop_requested()) return kExitInterrupted;
            throw PeerTimeout("no clock tick from kairos-plant after step " + std::to_string(k_world) + " within the timeout");
          }
          while (k_world < k) world.step(), ++k_world;
          msg::LeaderState m;
          m.stamp(stamp(o.run_id, k, static_cast<double>(k) * s.time.dt));
          m.x(to_std(world.state()));
          out->write(m);
          if (k >= s.time.steps()) {
            // Do not leave before the plant has the last sample (a reliable
            // writer deleted early takes its unacknowledged samples with it).
            out->wait_acknowledged(std::chrono::milliseconds(static_cast<long>(o.step_timeout_s * 1000)));
            p.wait_until([&] { while (clock->take(c)) if (c.action() == msg::CLOCK_STOP) stop = true; return stop; },
                         after(o.step_timeout_s), &stop_requested());
            return kExitOk;
          }
        }
      });
}
