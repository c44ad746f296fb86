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

// Every message and record lives in a buffer of the Simulation and is
// assigned in place, so that a fault-free step allocates little.
StepRecord& Simulation::step(long k) {
  const auto& s = scenario_;
  const int N = s.followers_count();
  const auto n_agents = static_cast<std::size_t>(N);
  const double t = static_cast<double>(k) * s.time.dt;
  StepRecord& rec = record_;
  rec.k = k;
  rec.t = t;
  rec.leader = leader_.state();
  rec.followers.resize(n_agents);
  leader_msg_.stamp(stamp(kRun, k, t));
  assign_std(leader_msg_.x(), leader_.state());

  // 1-2. Every agent's own state through its link, then its status.
  x_.resize(n_agents);
  state_msgs_.resize(n_agents);
  status_.resize(n_agents);
  status_check_.resize(n_agents);
  forged_.resize(n_agents);
  for (int i = 0; i < N; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    msg::State& st = state_msgs_[ui];
    st.stamp(stamp(kRun, k, t));
    st.follower(static_cast<uint16_t>(i + 1));
    assign_std(st.x(), plant_.state(i));
    auto& link = links_[ui].state;
    link.offer(st);
    link.resolve(k);
    x_[ui] = to_small(link.latest()->x());
    to_message(agents_[ui].status(x_[ui]), kRun, k, t, status_[ui]);
    status_check_[ui] = check_status(status_[ui], s, kRun, i + 1);  // every reader's link would say the same
    // The attacker published the forgery of step k on tick k-1: it is there first.
    // With DDS-Security the attacker's permissions do not grant the victim's
    // topic: its writer is never created and nothing forged is delivered.
    forged_[ui].reset();
    if (!s.security)
      if (auto f = spoofer_.forged_status(i + 1, k)) forged_[ui] = to_message(*f, kRun, k, t);
  }

  // 3. Every agent's command from what its links hold.
  cmds_.resize(n_agents);
  for (int i = 0; i < N; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    auto& l = links_[ui];
    nbs_.clear();
    bool missing = false;
    const auto& ids = s.graph.neighbours(i);
    for (std::size_t q = 0; q < ids.size(); ++q) {
      const auto j = static_cast<std::size_t>(ids[q]);
      if (forged_[j]) l.neighbours[q].offer(*forged_[j], kAttackerWriter);
      l.neighbours[q].offer_checked(status_[j], status_check_[j], kTrueWriter);
      l.neighbours[q].resolve(k);
      if (!l.neighbours[q].latest()) missing = true;
      else nbs_.push_back(from_message(*l.neighbours[q].latest()));
    }
    SmallVec x0 = SmallVec::Zero(s.n);
    if (l.leader) {
      l.leader->offer(leader_msg_);
      l.leader->resolve(k);
      if (!l.leader->latest()) missing = true;
      else x0 = to_small(l.leader->latest()->x());
    }
    if (missing) {
      ++l.steps_without_input;
      command_message(SmallVec::Zero(s.m), i + 1, kRun, k, t, cmds_[ui]);
      continue;
    }
    const auto& out = agents_[ui].step(k, t, x_[ui], nbs_, x0);
    agent::command_message(out, s, i + 1, kRun, k, t, cmds_[ui]);
  }

  // 4. The plant's side: commands and attacks through their links, the fallback.
  for (int i = 0; i < N; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    auto& link = commands_[ui];
    if (!s.security)
      if (auto u = spoofer_.forged_command(i + 1, k)) link.offer(command_message(*u, i + 1, kRun, k, t), kAttackerWriter);
    link.offer(cmds_[ui], kTrueWriter);
    const bool fresh = link.resolve(k);
    SmallVec applied;
    if (fresh) {
      applied = to_small(link.latest()->u());
    } else {
      const Vec last = link.latest() ? to_vec(link.latest()->u()) : Vec();
      applied = plant::silent_agent_command(s.bus, s.m, link.latest() ? &last : nullptr, link.latest_step(), k, s.time.dt);
    }
    silence_.note(i, k, !fresh, false);
    const msg::Attack* accepted_attack = nullptr;
    if (!attacks_.empty()) {
      attack_msg_.stamp(stamp(kRun, k, t));
      attack_msg_.follower(static_cast<uint16_t>(i + 1));
      assign_std(attack_msg_.u(), attacker_.injection(i, t));
      auto& al = attacks_[ui];
      al.offer(attack_msg_);
      if (al.resolve(k)) accepted_attack = &*al.latest();
    }
    auto& f = rec.followers[ui];
    f.x = plant_.state(i);
    f.disturbance = plant_.disturbance(i, t);
    fill_from_command(f, link.latest() ? &*link.latest() : nullptr, applied, accepted_attack, s);
  }
  return rec;
}

void Simulation::run(const std::function<void(StepRecord&)>& observer) {
  const long steps = scenario_.time.steps();
  applied_.resize(static_cast<std::size_t>(scenario_.followers_count()));
  for (long k = 0; k <= steps; ++k) {
    StepRecord& rec = step(k);
    observer(rec);
    if (k == steps) break;
    for (std::size_t i = 0; i < applied_.size(); ++i) applied_[i] = rec.followers[i].command + rec.followers[i].attack;
    plant_.step(applied_);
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
