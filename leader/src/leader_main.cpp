// kairos-leader: publishes the leader's state x0(k) on kairos/leader/state
// for every clock tick k of the plant; in real time x0(k+1), one period
// ahead (leader::steps_to_publish).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <set>
#include <string>

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/dds/clock_follower.hpp"
#include "kairos/dds/discovery.hpp"
#include "kairos/dds/messages.hpp"
#include "kairos/dds/process.hpp"
#include "kairos/dds/topics.hpp"
#include "kairos/leader/leader.hpp"
#include "kairos/process_names.hpp"

namespace msg = kairos::msg;
using namespace kairos;
using namespace kairos::dds;

int main(int argc, char** argv) {
  ProcessOptions o;
  o.follows_clock = true;  // --settled-priority
  bool joining = false;
  const auto joining_option = [&](CLI::App& app) {
    app.add_flag("--joining", joining,
                 "the run is under way (kairos-launch restarts a leader with it): after " +
                     std::to_string(static_cast<int>(leader::kJoiningGraceS)) +
                     " s the start-up waits only for the pinned\n"
                     "agents that are on the bus, not for one killed and not yet back, which waits for the run");
  };
  return process_main(
      "kairos-leader: the leader of a Kairos run; on each clock tick k of kairos-plant it publishes x0(k)\n"
      "(lockstep) or x0(k+1), one period ahead (real time: x0 depends on time alone, and the pinned agents\n"
      "then hold it before the plant's state(k+1) comes).", argc, argv,
      o, joining_option, [&] {
        spdlog::set_pattern("[%H:%M:%S.%e] [kairos-leader] [%l] %v");
        const Scenario s = load_process_scenario(o);
        // Names the participants whose readers the writer matched (the barrier below).
        DiscoveryObserver seen(topics::run_partition(o.run_id));
        return run_renewing_participant("kairos-leader", [&](Clock::time_point started, int renewals) {
          ParticipantOptions po = participant_options(o, process_names::kLeader, "leader");
          po.discovery_listener = &seen;
          Participant p(po);
          auto out = p.writer<msg::LeaderState, msg::LeaderStatePubSubType>(
              topics::leader_state(), o.mode == "realtime" ? TopicKind::Latest : TopicKind::Stream);
          leader::Leader world(s.leader, s.time.dt);
          long k_world = 0;
          long published = -1;
          long stalls = 0, late_steps = 0;  // real time: ticks missed while busy, the x0 sent late for them
          const bool ahead = o.mode == "realtime";  // x0(k+1) on tick k: off the step's critical path
          msg::LeaderState m;
          spdlog::info("started: {} steps, following the plant's clock{}", s.time.steps(), ahead ? ", one period ahead" : "");
          // Its readers: the plant and every pinned agent (b_i0 > 0), all
          // matched before the clock reader appears (follow_clock). By name:
          // a recorder's reader would make up a matched count.
          std::vector<std::string> readers{process_names::kPlant};
          for (const int i : s.graph.pinned()) readers.push_back(process_names::agent(i + 1));
          const auto publish = [&](long j) {
            while (k_world < j) world.step(), ++k_world;  // a repeated tick publishes the same state again
            m.stamp(stamp(o.run_id, j, static_cast<double>(j) * s.time.dt));
            m.x(to_std(world.state()));
            out->write(m);
            published = j;
          };
          std::set<std::string> not_awaited;  // joining: said once each
          const auto participant_created = Clock::now();
          const RenewingStartup startup{
              process_names::kLeader,
              [&] {
                const double waited = std::chrono::duration<double>(Clock::now() - participant_created).count();
                const auto awaited = leader::awaited_readers(readers, joining, waited, [&](const std::string& n) { return seen.present(n); });
                for (const auto& r : readers)
                  if (std::find(awaited.begin(), awaited.end(), r) == awaited.end() && not_awaited.insert(r).second)
                    spdlog::warn("joining a run under way: not waiting for {}, which is not on the bus (its reader matches when it is back)", r);
                return readers_not_matched(*out, seen, awaited);
              },
              started, renewals, 1};
          const int code = follow_clock(
              p, o, s.time.steps(),
              [&](long k, double) {
                const auto [first, last] = leader::steps_to_publish(k, published, s.time.steps(), ahead);
                if (ahead && published >= 0 && first <= k) {  // ticks first-1..k-1 came while it was busy
                  late_steps += k - first + 1;
                  if (++stalls <= 5)
                    spdlog::warn("ticks {}..{} came while the leader was busy: x0 of steps {}..{} sent late{}", first - 1,
                                 k - 1, first, k, stalls == 5 ? " (further stalls are counted, not logged)" : "");
                }
                for (long j = first; j <= last; ++j) publish(j);
              },
              [&] { acknowledge_before_leaving(p, "the last leader states were"); }, startup);
          if (stalls > 0)
            spdlog::warn("stalled past a tick {} time(s): x0 of {} step(s) sent after its period began", stalls, late_steps);
          spdlog::info("finished at step {} (exit {})", k_world, code);
          return code;
        });
      });
}
