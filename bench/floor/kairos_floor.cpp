// kairos-floor: the transport floor of a Kairos lockstep run. The same
// processes (plant, leader, attacker, one per agent), the same topics and
// subscriptions, the same message types and sizes and the same step pattern
// (plant -> agents -> neighbours -> plant) over the same transport profile,
// but no control code, no validation, no integration, no telemetry. A run's
// steps/s divided by the floor's is how close Kairos is to Fast DDS itself.
// Its messages carry the stamps Kairos's checks expect (t = k dt), so a
// floor process can stand in for a Kairos one: bench/mixed_floor.py runs,
// e.g., Kairos's agents against the floor's plant to find which side costs;
// so its participants take the names of Kairos's (the start-up barriers
// await readers by name).
//
// --hops 2 is the floor of a protocol Kairos does not have (yet): no status
// topic; agent i reads its neighbours' state/j and cmd/j and would build
// their status from x_j(k) and u_cj(k-1) (FollowerController::status is a
// pure function of those and the scenario), so a step is plant -> agents ->
// plant. It measures what removing the status hop could buy
// (bench/hop_floor.py; docs/benchmarks.md).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <optional>

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/dds/messages.hpp"
#include "kairos/dds/process.hpp"
#include "kairos/dds/topics.hpp"
#include "kairos/process_names.hpp"

namespace msg = kairos::msg;
using namespace kairos;
using namespace kairos::dds;

namespace {

constexpr auto kRepeatAfter = std::chrono::milliseconds(100);

template <class M>
bool take_step(Reader<M>& r, long step, std::optional<M>& slot, bool* repeat = nullptr) {
  M m;
  while (r.take(m)) {
    if (m.stamp().step() == step) slot = m;
    else if (repeat && m.stamp().step() == step - 1) *repeat = true;
  }
  return slot.has_value();
}

// The newest step the reader has delivered so far (`newest`, updated).
template <class M>
long newest_step(Reader<M>& r, long& newest) {
  M m;
  while (r.take(m)) newest = std::max(newest, static_cast<long>(m.stamp().step()));
  return newest;
}

int plant(const ProcessOptions& o, const Scenario& s, long steps) {
  Participant p(participant_options(o, process_names::kPlant, "plant"));
  const int N = s.followers_count();
  auto clock = p.writer<msg::Clock, msg::ClockPubSubType>(topics::clock(), TopicKind::Stream);
  std::vector<std::unique_ptr<Writer<msg::State>>> states;
  std::vector<std::unique_ptr<Reader<msg::Command>>> cmds;
  std::vector<std::unique_ptr<Reader<msg::Attack>>> attacks;
  for (int i = 1; i <= N; ++i) {
    states.push_back(p.writer<msg::State, msg::StatePubSubType>(topics::plant_state(i), TopicKind::Stream));
    cmds.push_back(p.reader<msg::Command, msg::CommandPubSubType>(topics::agent_command(i), TopicKind::Stream));
    if (!s.attacks.empty()) attacks.push_back(p.reader<msg::Attack, msg::AttackPubSubType>(topics::attack(i), TopicKind::Stream));
  }
  auto leader = p.reader<msg::LeaderState, msg::LeaderStatePubSubType>(topics::leader_state(), TopicKind::Stream);
  const auto t_start = Clock::now();
  if (!p.wait_until(
          [&] {
            for (auto& c : cmds) if (c->matched() < 1) return false;
            for (auto& a : attacks) if (a->matched() < 1) return false;
            for (auto& w : states) if (w->matched() < 1) return false;
            return leader->matched() >= 1 && clock->matched() >= 1 + (attacks.empty() ? 0 : 1);
          },
          after(o.startup_timeout_s), &stop_requested()))
    throw PeerTimeout("floor plant: peers missing at startup");
  const double discovery_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  msg::State st;
  st.x(std::vector<double>(static_cast<std::size_t>(s.n), 0.0));
  msg::Clock c;
  c.steps(steps);
  std::vector<double> tick_ms;
  tick_ms.reserve(static_cast<std::size_t>(steps + 1));
  long repeats = 0;
  const auto t0 = Clock::now();
  for (long k = 0; k <= steps; ++k) {
    const auto tk = Clock::now();
    auto send = [&] {
      c.stamp(stamp(o.run_id, k, static_cast<double>(k) * s.time.dt));
      c.action(msg::CLOCK_STEP);
      clock->write(c);
      for (int i = 0; i < N; ++i) {
        st.stamp(stamp(o.run_id, k, static_cast<double>(k) * s.time.dt));
        st.follower(static_cast<uint16_t>(i + 1));
        states[static_cast<std::size_t>(i)]->write(st);
      }
    };
    send();
    std::vector<std::optional<msg::Command>> got(static_cast<std::size_t>(N));
    std::vector<std::optional<msg::Attack>> got_a(attacks.size());
    std::optional<msg::LeaderState> got_l;
    auto complete = [&] {
      bool all = take_step(*leader, k, got_l);
      for (std::size_t i = 0; i < cmds.size(); ++i) all = take_step(*cmds[i], k, got[i]) && all;
      for (std::size_t i = 0; i < attacks.size(); ++i) all = take_step(*attacks[i], k, got_a[i]) && all;
      return all;
    };
    const auto deadline = after(o.step_timeout_s);
    while (!p.wait_until(complete, std::min(deadline, Clock::now() + kRepeatAfter), &stop_requested())) {
      if (Clock::now() >= deadline || stop_requested()) throw PeerTimeout("floor plant: step " + std::to_string(k) + " timed out");
      ++repeats;
      send();
    }
    tick_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - tk).count());
  }
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  c.action(msg::CLOCK_STOP);
  clock->write(c);
  // No wait for acknowledgment: staying on while the agents' participants
  // expire (they leave quietly) met Fast DDS 2.9's teardown deadlock
  // (docs/benchmarks.md); ~Participant keeps unacknowledged writers and
  // bounds the deletion of the rest (kTeardownBudget).
  std::sort(tick_ms.begin(), tick_ms.end());
  nlohmann::json j{{"steps", steps},
                   {"seconds", secs},
                   {"steps_per_second", static_cast<double>(steps + 1) / secs},
                   {"tick_ms_p50", tick_ms[tick_ms.size() / 2]},
                   {"tick_ms_p99", tick_ms[tick_ms.size() * 99 / 100]},
                   {"discovery_s", discovery_s},
                   {"repeats", repeats}};
  std::printf("%s\n", j.dump().c_str());
  std::fflush(stdout);
  return kExitOk;
}

// The leader and the attacker answer each tick.
template <class M, class P>
int ticker(const ProcessOptions& o, const Scenario& s, long steps, bool attacker) {
  Participant p(participant_options(o, attacker ? process_names::kAttacker : process_names::kLeader, attacker ? "attacker" : "leader"));
  auto clock = p.reader<msg::Clock, msg::ClockPubSubType>(topics::clock(), TopicKind::Stream);
  std::vector<std::unique_ptr<Writer<M>>> out;
  const int count = attacker ? s.followers_count() : 1;
  for (int i = 1; i <= count; ++i)
    out.push_back(p.template writer<M, P>(attacker ? topics::attack(i) : topics::leader_state(), TopicKind::Stream));
  M m;
  if constexpr (std::is_same_v<M, msg::Attack>) m.u(std::vector<double>(static_cast<std::size_t>(s.m), 0.0));
  else m.x(std::vector<double>(static_cast<std::size_t>(s.n), 0.0));
  msg::Clock c;
  for (;;) {
    bool stop = false, got = false;
    long k = -1;
    if (!p.wait_until(
            [&] {
              while (clock->take(c)) {
                if (c.action() == msg::CLOCK_STOP) stop = true;
                else k = std::max(k, static_cast<long>(c.stamp().step())), got = true;
              }
              return got || stop;
            },
            after(o.startup_timeout_s), &stop_requested()))
      return kExitPeerTimeout;
    if (stop) return kExitOk;
    for (int i = 0; i < count; ++i) {
      m.stamp(stamp(o.run_id, k, static_cast<double>(k) * s.time.dt));
      if constexpr (std::is_same_v<M, msg::Attack>) m.follower(static_cast<uint16_t>(i + 1));
      out[static_cast<std::size_t>(i)]->write(m);
    }
    if (k >= steps) {
      for (auto& w : out) w->wait_acknowledged(std::chrono::seconds(2));
      return kExitOk;
    }
  }
}

int run_agent(const ProcessOptions& o, const Scenario& s, long steps, int id, int hops) {
  Participant p(participant_options(o, process_names::agent(id), security::agent_identity(id)));
  const int index = id - 1;
  auto state = p.reader<msg::State, msg::StatePubSubType>(topics::plant_state(id), TopicKind::Stream);
  const bool two_hops = hops == 2;
  // Three hops: the neighbours' status. Two: their state (from the plant) and command.
  std::vector<std::unique_ptr<Reader<msg::Status>>> nbs;
  std::vector<std::unique_ptr<Reader<msg::State>>> nb_states;
  std::vector<std::unique_ptr<Reader<msg::Command>>> nb_cmds;
  for (int j : s.graph.neighbours(index)) {
    if (two_hops) {
      nb_states.push_back(p.reader<msg::State, msg::StatePubSubType>(topics::plant_state(j + 1), TopicKind::Stream));
      nb_cmds.push_back(p.reader<msg::Command, msg::CommandPubSubType>(topics::agent_command(j + 1), TopicKind::Stream));
    } else {
      nbs.push_back(p.reader<msg::Status, msg::StatusPubSubType>(topics::agent_status(j + 1), TopicKind::Stream));
    }
  }
  std::unique_ptr<Reader<msg::LeaderState>> leader;
  if (s.graph.b(index) > 0) leader = p.reader<msg::LeaderState, msg::LeaderStatePubSubType>(topics::leader_state(), TopicKind::Stream);
  std::unique_ptr<Writer<msg::Status>> status;
  if (!two_hops) status = p.writer<msg::Status, msg::StatusPubSubType>(topics::agent_status(id), TopicKind::Stream);
  auto cmd = p.writer<msg::Command, msg::CommandPubSubType>(topics::agent_command(id), TopicKind::Stream);
  int listeners = 0;  // the agents that read this one (status, or cmd beside the plant)
  for (int i = 0; i < s.followers_count(); ++i)
    if (s.graph.a(i, index) > 0) ++listeners;
  auto all_matched = [](const auto& readers) {
    return std::all_of(readers.begin(), readers.end(), [](const auto& r) { return r->matched() >= 1; });
  };
  if (!p.wait_until(
          [&] {
            const bool out = two_hops ? cmd->matched() >= 1 + listeners : status->matched() >= listeners;
            return all_matched(nbs) && all_matched(nb_states) && all_matched(nb_cmds) && state->matched() >= 1 &&
                   (!leader || leader->matched() >= 1) && out;
          },
          after(o.startup_timeout_s), &stop_requested()))
    return kExitPeerTimeout;
  msg::Status sm;
  sm.follower(static_cast<uint16_t>(id));
  sm.shifted_state(std::vector<double>(static_cast<std::size_t>(s.n), 0.0));
  sm.input_diagonal(std::vector<double>(static_cast<std::size_t>(s.m), 1.0));
  sm.disturbance_diagonal(std::vector<double>(static_cast<std::size_t>(s.m), 1.0));
  sm.last_command(std::vector<double>(static_cast<std::size_t>(s.m), 0.0));
  msg::Command cm;
  cm.follower(static_cast<uint16_t>(id));
  cm.u(std::vector<double>(static_cast<std::size_t>(s.m), 0.0));
  cm.chi(std::vector<double>(static_cast<std::size_t>(s.n), 0.0));
  cm.weights(std::vector<double>(static_cast<std::size_t>(s.critic.size()), 0.0));
  std::vector<long> newest_x(nb_states.size(), -1), newest_u(nb_cmds.size(), -1);
  for (long k = 0; k <= steps; ++k) {
    std::optional<msg::State> st;
    bool repeat = false;
    if (!p.wait_until(
            [&] {
              const bool here = take_step(*state, k, st, &repeat);
              if (repeat && k > 0) {
                if (status) status->write(sm);
                cmd->write(cm), repeat = false;
              }
              return here;
            },
            after(k == 0 ? o.startup_timeout_s : o.step_timeout_s), &stop_requested()))
      return kExitPeerTimeout;
    if (status) sm.stamp(stamp(o.run_id, k, static_cast<double>(k) * s.time.dt)), status->write(sm);
    std::vector<std::optional<msg::Status>> got(nbs.size());
    std::optional<msg::LeaderState> got_l;
    auto complete = [&] {
      bool all = !leader || take_step(*leader, k, got_l);
      for (std::size_t q = 0; q < nbs.size(); ++q) all = take_step(*nbs[q], k, got[q]) && all;
      // x_j(k) and u_cj(k-1) (written at the end of the neighbour's step k-1,
      // maybe while this agent still waited for step k-1: kept, not dropped).
      for (std::size_t q = 0; q < nb_states.size(); ++q) all = newest_step(*nb_states[q], newest_x[q]) >= k && all;
      for (std::size_t q = 0; q < nb_cmds.size(); ++q) all = newest_step(*nb_cmds[q], newest_u[q]) >= k - 1 && all;
      return all;
    };
    const auto deadline = after(o.step_timeout_s);
    while (!p.wait_until(complete, std::min(deadline, Clock::now() + kRepeatAfter), &stop_requested())) {
      if (Clock::now() >= deadline || stop_requested()) return kExitPeerTimeout;
      if (status) status->write(sm);
    }
    cm.stamp(stamp(o.run_id, k, static_cast<double>(k) * s.time.dt));
    cmd->write(cm);
  }
  cmd->wait_acknowledged(std::chrono::seconds(2));
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  ProcessOptions o;
  std::string role;
  int id = 0;
  long steps = 1000;
  int hops = 3;
  return process_main(
      "kairos-floor: the transport floor of a Kairos lockstep run (same processes, topics, sizes and step\n"
      "pattern, no control code). The plant prints one JSON line with steps/s and tick percentiles.",
      argc, argv, o,
      [&](CLI::App& app) {
        app.add_option("--role", role, "plant, leader, attacker or agent")->required()->check(CLI::IsMember({"plant", "leader", "attacker", "agent"}));
        app.add_option("--id", id, "agent id (role agent)");
        app.add_option("--steps", steps, "steps to run")->capture_default_str();
        app.add_option("--hops", hops,
                       "3: Kairos's protocol (state -> status -> cmd); 2: no status, agents read their neighbours' "
                       "state and cmd (a protocol Kairos does not have; measures what it could buy). The same for "
                       "every process of a run")
            ->check(CLI::IsMember({2, 3}))
            ->capture_default_str();
      },
      [&] {
        spdlog::set_pattern("[floor-" + role + "] %v");
        const Scenario s = load_process_scenario(o);
        if (role == "plant") return plant(o, s, steps);
        if (role == "leader") return ticker<msg::LeaderState, msg::LeaderStatePubSubType>(o, s, steps, false);
        if (role == "attacker") return ticker<msg::Attack, msg::AttackPubSubType>(o, s, steps, true);
        if (hops == 2 && !o.security_dir.empty())
          throw UsageError("--hops 2 runs without DDS-Security: its permissions grant no agent another's state or cmd");
        return run_agent(o, s, steps, id, hops);
      });
}
