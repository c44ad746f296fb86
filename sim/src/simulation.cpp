#include "kairos/sim/simulation.hpp"

#include <cmath>

#include "kairos/agent/command_message.hpp"
#include "kairos/agent/policy.hpp"
#include "kairos/dds/messages.hpp"
#include "kairos/agent/report.hpp"
#include "kairos/summary.hpp"

namespace kairos::sim {
namespace {
constexpr unsigned long long kRun = 1;  // the run id every in-process sample carries
constexpr std::uint64_t kTrueWriter = 0, kAttackerWriter = 1;
}  // namespace

using namespace kairos::dds;

Simulation::Simulation(const Scenario& s, double scale)
    : scenario_(s),
      design_(design_deadline(s)),
      plant_(s, scale),
      leader_(s.leader, s.time.dt),
      attacker_(s),
      spoofer_(s),
      silence_(s.followers_count()) {
  const int N = s.followers_count();
  const double dt = s.time.dt;
  agents_.reserve(static_cast<std::size_t>(N));
  for (int i = 0; i < N; ++i) {
    const int id = i + 1;
    agents_.emplace_back(s, i, design_);
    AgentLinks l{LinkReceiver<msg::State>("state/" + std::to_string(id), LinkModel(s.faults, BusTopic::State, id, id, dt),
                                          [&s, id](const msg::State& m) { return check_state(m, s, kRun, id); }, s),
                 {}, std::nullopt, 0};
    for (int j : s.graph.neighbours(i))
      l.neighbours.emplace_back("status/" + std::to_string(j + 1), LinkModel(s.faults, BusTopic::Status, j + 1, id, dt),
                                [&s, j](const msg::Status& m) { return check_status(m, s, kRun, j + 1); }, s);
    if (s.graph.b(i) > 0)
      l.leader.emplace("leader", LinkModel(s.faults, BusTopic::Leader, 0, id, dt),
                       [&s](const msg::LeaderState& m) { return check_leader(m, s, kRun); }, s);
    links_.push_back(std::move(l));
    commands_.emplace_back("cmd/" + std::to_string(id), LinkModel(s.faults, BusTopic::Command, id, 0, dt),
                           [&s, id](const msg::Command& m) { return check_command(m, s, kRun, id); }, s);
    if (!s.attacks.empty())
      attacks_.emplace_back("attack/" + std::to_string(id), LinkModel(s.faults, BusTopic::Attack, id, 0, dt),
                            [&s, id](const msg::Attack& m) { return check_attack(m, s, kRun, id); }, s);
  }
}

StepRecord Simulation::step(long k) {
  const auto& s = scenario_;
  const int N = s.followers_count();
  const double t = static_cast<double>(k) * s.time.dt;
  StepRecord rec;
  rec.k = k;
  rec.t = t;
  rec.leader = leader_.state();
  rec.followers.resize(static_cast<std::size_t>(N));
  msg::LeaderState leader_msg;
  leader_msg.stamp(stamp(kRun, k, t));
  leader_msg.x(to_std(leader_.state()));

  // 1-2. Every agent's own state through its link, then its status.
  std::vector<Vec> x(static_cast<std::size_t>(N));
  std::vector<msg::Status> status;
  std::vector<std::optional<msg::Status>> forged(static_cast<std::size_t>(N));
  for (int i = 0; i < N; ++i) {
    msg::State st;
    st.stamp(stamp(kRun, k, t));
    st.follower(static_cast<uint16_t>(i + 1));
    st.x(to_std(plant_.state(i)));
    auto& link = links_[static_cast<std::size_t>(i)].state;
    link.offer(st);
    link.resolve(k);
    x[static_cast<std::size_t>(i)] = to_vec(link.latest()->x());
    status.push_back(to_message(agents_[static_cast<std::size_t>(i)].status(x[static_cast<std::size_t>(i)]), kRun, k, t));
    // The attacker published the forgery of step k on tick k-1: it is there first.
    // With DDS-Security the attacker's permissions do not grant the victim's
    // topic: its writer is never created and nothing forged is delivered.
    if (!s.security)
      if (auto f = spoofer_.forged_status(i + 1, k)) forged[static_cast<std::size_t>(i)] = to_message(*f, kRun, k, t);
  }

  // 3. Every agent's command from what its links hold.
  std::vector<msg::Command> cmds;
  for (int i = 0; i < N; ++i) {
    auto& l = links_[static_cast<std::size_t>(i)];
    std::vector<NeighbourStatus> nbs;
    bool missing = false;
    const auto& ids = s.graph.neighbours(i);
    for (std::size_t q = 0; q < ids.size(); ++q) {
      const auto j = static_cast<std::size_t>(ids[q]);
      if (forged[j]) l.neighbours[q].offer(*forged[j], kAttackerWriter);
      l.neighbours[q].offer(status[j], kTrueWriter);
      l.neighbours[q].resolve(k);
      if (!l.neighbours[q].latest()) missing = true;
      else nbs.push_back(from_message(*l.neighbours[q].latest()));
    }
    Vec x0 = Vec::Zero(s.n);
    if (l.leader) {
      l.leader->offer(leader_msg);
      l.leader->resolve(k);
      if (!l.leader->latest()) missing = true;
      else x0 = to_vec(l.leader->latest()->x());
    }
    if (missing) {
      ++l.steps_without_input;
      cmds.push_back(command_message(Vec::Zero(s.m), i + 1, kRun, k, t));
      continue;
    }
    const auto& out = agents_[static_cast<std::size_t>(i)].step(k, t, x[static_cast<std::size_t>(i)], nbs, x0);
    cmds.push_back(agent::command_message(out, s, i + 1, kRun, k, t));
  }

  // 4. The plant's side: commands and attacks through their links, the fallback.
  for (int i = 0; i < N; ++i) {
    auto& link = commands_[static_cast<std::size_t>(i)];
    if (!s.security)
      if (auto u = spoofer_.forged_command(i + 1, k)) link.offer(command_message(*u, i + 1, kRun, k, t), kAttackerWriter);
    link.offer(cmds[static_cast<std::size_t>(i)], kTrueWriter);
    const bool fresh = link.resolve(k);
    Vec applied;
    if (fresh) {
      applied = to_vec(link.latest()->u());
    } else {
      const Vec last = link.latest() ? to_vec(link.latest()->u()) : Vec();
      applied = plant::silent_agent_command(s.bus, s.m, link.latest() ? &last : nullptr, link.latest_step(), k, s.time.dt);
    }
    silence_.note(i, k, !fresh, false);
    const msg::Attack* accepted_attack = nullptr;
    if (!attacks_.empty()) {
      msg::Attack a;
      a.stamp(stamp(kRun, k, t));
      a.follower(static_cast<uint16_t>(i + 1));
      a.u(to_std(attacker_.injection(i, t)));
      auto& al = attacks_[static_cast<std::size_t>(i)];
      al.offer(a);
      if (al.resolve(k)) accepted_attack = &*al.latest();
    }
    auto& f = rec.followers[static_cast<std::size_t>(i)];
    f.x = plant_.state(i);
    f.disturbance = plant_.disturbance(i, t);
    fill_from_command(f, link.latest() ? &*link.latest() : nullptr, applied, accepted_attack, s);
  }
  return rec;
}

void Simulation::run(const std::function<void(StepRecord&)>& observer) {
  const long steps = scenario_.time.steps();
  std::vector<Vec> applied(static_cast<std::size_t>(scenario_.followers_count()));
  for (long k = 0; k <= steps; ++k) {
    StepRecord rec = step(k);
    observer(rec);
    if (k == steps) break;
    for (std::size_t i = 0; i < applied.size(); ++i) applied[i] = rec.followers[i].command + rec.followers[i].attack;
    plant_.step(applied);
    leader_.step();
  }
}

std::vector<nlohmann::json> Simulation::agent_reports() const {
  std::vector<nlohmann::json> out;
  for (std::size_t i = 0; i < agents_.size(); ++i) {
    auto r = agent::agent_report(scenario_, agents_[i]);
    const auto& l = links_[i];
    nlohmann::json links = nlohmann::json::array();
    links.push_back(link_json(l.state.name(), l.state.counters()));
    for (const auto& n : l.neighbours) links.push_back(link_json(n.name(), n.counters()));
    if (l.leader) links.push_back(link_json(l.leader->name(), l.leader->counters()));
    r["bus"] = {{"links", links}, {"steps_without_input", l.steps_without_input}};
    out.push_back(std::move(r));
  }
  return out;
}

nlohmann::json Simulation::messages() const {
  std::map<std::string, long> plant_rejected = rejected_by_reason(commands_);
  for (const auto& [key, v] : rejected_by_reason(attacks_)) plant_rejected[key] += v;
  long held = 0;
  for (const auto& c : commands_) held += c.counters().held;
  return message_summary(plant_rejected, held, agent_reports(), 0);
}

}  // namespace kairos::sim
