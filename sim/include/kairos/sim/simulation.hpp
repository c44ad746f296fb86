#pragma once
// kairos-sim's engine: the same FollowerController, Plant, Leader and
// Attacker the processes run, wired together in one process and stepped with
// the lockstep protocol of DESIGN.md §3:
//   1. the plant has x_i(k), the leader x_0(k), the attacker u_ai(k);
//   2. every agent publishes its status (x_i - h_i, g_i, d_i, u_ci(k-1));
//   3. every agent computes u_ci(k) from its own state, its neighbours'
//      status and, if pinned, x_0(k);
//   4. the plant integrates [t_k, t_{k+1}] with u_ci(k) + u_ai(k).
// Every sample passes through the same bus messages, checks and link model
// (kairos/dds/link.hpp) as in the processes, with the same bus faults and
// spoofing, so a faulty lockstep run equals its kairos-sim run. Process
// faults (kill, restart) exist only in distributed runs.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kairos.h"
#include "kairos/deadline.hpp"
#include "kairos/agent/follower.hpp"
#include "kairos/attacker/attacker.hpp"
#include "kairos/dds/link.hpp"
#include "kairos/leader/leader.hpp"
#include "kairos/plant/plant.hpp"
#include "kairos/scenario.hpp"
#include "kairos/telemetry.hpp"

namespace kairos::sim {

class Simulation {
 public:
  Simulation(const Scenario& scenario, double scale);

  /// Runs every step 0..steps, calling `observer` with each step's record
  /// (which it may complete, e.g. RunStatistics::add writes the cost columns).
  void run(const std::function<void(StepRecord&)>& observer);

  const DeadlineDesign& design() const { return design_; }
  const std::vector<agent::FollowerController>& controllers() const { return agents_; }
  /// The agents' reports as the processes publish them (with their bus counters).
  std::vector<nlohmann::json> agent_reports() const;
  /// summary.json's messages and silent_agents, as the plant writes them.
  nlohmann::json messages() const;
  nlohmann::json silent_agents() const { return silence_.report(scenario_.time.dt, scenario_.bus); }

 private:
  StepRecord& step(long k);  ///< fills record_

  struct AgentLinks {
    dds::LinkReceiver<msg::State> state;
    std::vector<dds::LinkReceiver<msg::Status>> neighbours;
    std::optional<dds::LinkReceiver<msg::LeaderState>> leader;
    long steps_without_input = 0;
  };

  const Scenario& scenario_;
  DeadlineDesign design_;
  plant::Plant plant_;
  leader::Leader leader_;
  attacker::Attacker attacker_;
  attacker::Spoofer spoofer_;
  std::vector<agent::FollowerController> agents_;
  std::vector<AgentLinks> links_;
  std::vector<dds::LinkReceiver<msg::Command>> commands_;
  std::vector<dds::LinkReceiver<msg::Attack>> attacks_;
  plant::SilenceLog silence_;

  // Per-step buffers (step() assigns into them rather than making new ones).
  StepRecord record_;
  msg::LeaderState leader_msg_;
  std::vector<msg::State> state_msgs_;
  std::vector<SmallVec> x_;
  std::vector<msg::Status> status_;
  std::vector<std::string> status_check_;  ///< check_status of status_[j]: the same for every reader of j
  std::vector<std::optional<msg::Status>> forged_;
  std::vector<msg::Command> cmds_;
  std::vector<NeighbourStatus> nbs_;
  msg::Attack attack_msg_;
  std::vector<Vec> applied_;
};

}  // namespace kairos::sim
