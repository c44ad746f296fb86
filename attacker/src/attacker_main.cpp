// kairos-attacker: the adversary's actuator channel. On each clock tick k of
// the plant it publishes u_ai(k) on kairos/attack/<i> for every follower
// (zero where no scheduled attack is active), which the plant adds to the
// secure command (eq. input_decomposition).
#include <spdlog/spdlog.h>

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/attacker/attacker.hpp"
#include "kairos/dds/messages.hpp"
#include "kairos/dds/process.hpp"
#include "kairos/dds/topics.hpp"

namespace msg = kairos::msg;
using namespace kairos;
using namespace kairos::dds;

int main(int argc, char** argv) {
  ProcessOptions o;
  return process_main(
      "kairos-attacker: actuator-channel FDI of a Kairos run; on each clock tick k it publishes u_ai(k).", argc, argv,
      o, nullptr, [&] {
        spdlog::set_pattern("[%H:%M:%S.%e] [kairos-attacker] [%l] %v");
        const Scenario s = load_process_scenario(o);
        Participant p(participant_options(o, "kairos-attacker"));
        const auto kind = o.mode == "realtime" ? TopicKind::Latest : TopicKind::Stream;
        auto clock = p.reader<msg::Clock, msg::ClockPubSubType>(topics::clock(), TopicKind::Stream);
        std::vector<std::unique_ptr<Writer<msg::Attack>>> out;
        for (int i = 1; i <= s.followers_count(); ++i)
          out.push_back(p.writer<msg::Attack, msg::AttackPubSubType>(topics::attack(i), kind));
        const attacker::Attacker adversary(s);
        long next = 0;
        msg::Clock c;
        for (;;) {
          bool got = false, stop = false;
          long k = 0;
          const bool ok = p.wait_until(
              [&] {
                while (clock->take(c)) {
                  if (c.stamp().run_id() != o.run_id) continue;
                  if (c.action() == msg::CLOCK_STOP) stop = true;
                  else if (c.stamp().step() >= next - 1) k = c.stamp().step(), got = true;  // a repeated tick is answered again
                }
                return got || stop;
              },
              after(next == 0 ? o.startup_timeout_s : o.step_timeout_s), &stop_requested());
          if (stop) return kExitOk;
          if (!ok) {
            if (stop_requested()) return kExitInterrupted;
            throw PeerTimeout("no clock tick from kairos-plant after step " + std::to_string(next) + " within the timeout");
          }
          const double t = c.stamp().t();
          for (int i = 0; i < s.followers_count(); ++i) {
            msg::Attack a;
            a.stamp(stamp(o.run_id, k, t));
            a.follower(static_cast<uint16_t>(i + 1));
            a.u(to_std(adversary.injection(i, t)));
            out[static_cast<std::size_t>(i)]->write(a);
          }
          next = k + 1;
          if (k >= s.time.steps()) {
            for (auto& w : out) w->wait_acknowledged(std::chrono::milliseconds(static_cast<long>(o.step_timeout_s * 1000)));
            p.wait_until([&] { while (clock->take(c)) if (c.action() == msg::CLOCK_STOP) stop = true; return stop; },
                         after(o.step_timeout_s), &stop_requested());
            return kExitOk;
          }
        }
      });
}
