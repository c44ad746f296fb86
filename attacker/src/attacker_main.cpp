// kairos-attacker: the adversary of a Kairos run. On each clock tick k of the
// plant it
//   - publishes u_ai(k) on kairos/attack/<i> for every follower (zero where no
//     scheduled attack is active), which the plant adds to the secure command
//     (eq. input_decomposition), when the scenario has attacks;
//   - spoofs (faults.events with kind: spoof): publishes a forged status or
//     command of step k+1 on the victim's own topic, so that it reaches the
//     readers before the true one exists. With DDS-Security off nothing stops
//     it; the readers count "conflicting writers" when the true sample differs.
//     With it on, the attacker's permissions grant only kairos/attack/<i>:
//     Fast DDS refuses the spoofing writers, the attacker says so and goes on
//     with the actuator channel. <run-dir>/attacker.json records both.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/attacker/attacker.hpp"
#include "kairos/dds/clock_follower.hpp"
#include "kairos/dds/discovery.hpp"
#include "kairos/dds/messages.hpp"
#include "kairos/dds/process.hpp"
#include "kairos/dds/topics.hpp"
#include "kairos/files.hpp"
#include "kairos/process_names.hpp"

namespace msg = kairos::msg;
using namespace kairos;
using namespace kairos::dds;

namespace {

// The start-up barrier (clock_follower.hpp): kairos-plant reads every attack
// channel, matched by name (a recorder's reader would make up a count).
RenewingStartup startup_of(const std::vector<std::unique_ptr<Writer<msg::Attack>>>& out, const DiscoveryObserver& seen,
                           Clock::time_point started, int renewals) {
  return {process_names::kAttacker,
          [&out, &seen] {
            std::vector<std::string> missing;
            for (const auto& w : out)
              for (auto& m : readers_not_matched(*w, seen, {process_names::kPlant}))
                missing.push_back(std::move(m));
            return missing;
          },
          started, renewals, 2};
}

}  // namespace

int main(int argc, char** argv) {
  ProcessOptions o;
  o.follows_clock = true;  // --settled-priority
  return process_main(
      "kairos-attacker: actuator-channel FDI and spoofing of a Kairos run; on each clock tick k it publishes\n"
      "u_ai(k) and, where the scenario spoofs, forged samples of step k+1 on the victims' topics.",
      argc, argv, o, nullptr, [&] {
        spdlog::set_pattern("[%H:%M:%S.%e] [kairos-attacker] [%l] %v");
        const Scenario s = load_process_scenario(o);
        DiscoveryObserver seen(topics::run_partition(o.run_id));  // names the readers its writers matched
        return run_renewing_participant("kairos-attacker", [&](Clock::time_point started, int renewals) {
          ParticipantOptions po = participant_options(o, process_names::kAttacker, "attacker");
          po.discovery_listener = &seen;
          Participant p(po);
          const auto kind = o.mode == "realtime" ? TopicKind::Latest : TopicKind::Stream;
          std::vector<std::unique_ptr<Writer<msg::Attack>>> out;
          if (!s.attacks.empty())
            for (int i = 1; i <= s.followers_count(); ++i)
              out.push_back(p.writer<msg::Attack, msg::AttackPubSubType>(topics::attack(i), kind));
          // Spoofing writers, one per victim topic.
          std::map<int, std::unique_ptr<Writer<msg::Status>>> forged_status;
          std::map<int, std::unique_ptr<Writer<msg::Command>>> forged_command;
          nlohmann::json refused = nlohmann::json::array();
          auto try_writer = [&](auto make, const std::string& topic) -> decltype(make()) {
            try {
              return make();
            } catch (const TransportError& e) {
              if (o.security_dir.empty()) throw;  // without security a refused writer is a real failure
              spdlog::warn("spoofing {} refused by DDS-Security access control: {}", topic, e.what());
              refused.push_back(topic);
              return nullptr;
            }
          };
          for (const auto& sp : s.faults.spoof) {
            if (sp.topic == BusTopic::Status && !forged_status.count(sp.victim)) {
              const auto topic = topics::agent_status(sp.victim);
              forged_status[sp.victim] = try_writer([&] { return p.writer<msg::Status, msg::StatusPubSubType>(topic, kind); }, topic);
            }
            if (sp.topic == BusTopic::Command && !forged_command.count(sp.victim)) {
              const auto topic = topics::agent_command(sp.victim);
              forged_command[sp.victim] = try_writer([&] { return p.writer<msg::Command, msg::CommandPubSubType>(topic, kind); }, topic);
            }
          }
          spdlog::info("started: {} attack channel(s), {} spoofing writer(s), following the plant's clock", out.size(),
                       forged_status.size() + forged_command.size());
          const attacker::Attacker adversary(s);
          attacker::Spoofer spoofer(s);
          long forged = 0;
          msg::Attack a;
          const RenewingStartup startup = startup_of(out, seen, started, renewals);
          const int code = follow_clock(
              p, o, s.time.steps(),
              [&](long k, double t) {
                const long next = k + 1;
                const double t_next = static_cast<double>(next) * s.time.dt;
                for (auto& [victim, w] : forged_status)  // a null writer: refused by DDS-Security
                  if (auto st = w ? spoofer.forged_status(victim, next) : std::nullopt) w->write(to_message(*st, o.run_id, next, t_next)), ++forged;
                for (auto& [victim, w] : forged_command)
                  if (auto u = w ? spoofer.forged_command(victim, next) : std::nullopt)
                    w->write(command_message(*u, victim, o.run_id, next, t_next)), ++forged;
                for (std::size_t i = 0; i < out.size(); ++i) {
                  a.stamp(stamp(o.run_id, k, t));
                  a.follower(static_cast<uint16_t>(i + 1));
                  a.u(to_std(adversary.injection(static_cast<int>(i), t)));
                  out[i]->write(a);
                }
              },
              [&] { acknowledge_before_leaving(p, "the last attack or forged samples were"); }, startup);
          spdlog::info("finished (exit {}): {} attack channel(s), {} forged sample(s) published", code, out.size(), forged);
          if (!s.faults.spoof.empty()) {
            const nlohmann::json report{{"security", !o.security_dir.empty()},
                                        {"forged_samples_published", forged},
                                        {"spoofing_writers_refused", refused}};
            write_atomically((std::filesystem::path(o.run_dir) / "attacker.json").string(), report.dump(2) + "\n");
          }
          return code;
        });
      });
}
