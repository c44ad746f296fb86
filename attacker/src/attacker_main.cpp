// kairos-attacker: the adversary's actuator channel. On each clock tick k of
// the plant it publishes u_ai(k) on kairos/attack/<i> for every follower
// (zero where no scheduled attack is active), which the plant adds to the
// secure command (eq. input_decomposition).
#include <spdlog/spdlog.h>

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/attacker/attacker.hpp"
#include "kairos/dds/clock_follower.hpp"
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
        std::vector<std::unique_ptr<Writer<msg::Attack>>> out;
        for (int i = 1; i <= s.followers_count(); ++i)
          out.push_back(p.writer<msg::Attack, msg::AttackPubSubType>(topics::attack(i), kind));
        const attacker::Attacker adversary(s);
        msg::Attack a;
        return follow_clock(
            p, o, s.time.steps(),
            [&](long k, double t) {
              for (int i = 0; i < s.followers_count(); ++i) {
                a.stamp(stamp(o.run_id, k, t));
                a.follower(static_cast<uint16_t>(i + 1));
                a.u(to_std(adversary.injection(i, t)));
                out[static_cast<std::size_t>(i)]->write(a);
              }
            },
            [&] {
              for (auto& w : out) w->wait_acknowledged(std::chrono::milliseconds(static_cast<long>(o.step_timeout_s * 1000)));
            });
      });
}
