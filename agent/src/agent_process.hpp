#pragma once
// The kairos-agent process: one follower's FollowerController on the bus
// (agent_process.cpp says what it reads, writes and checkpoints).
#include "kairos/dds/process.hpp"
#include "kairos/scenario.hpp"

namespace kairos::dds {

struct AgentRun {
  int id = 0;                 ///< follower id, 1..N
  long drop_command_at = -1;  ///< testing: cmd(k) not sent the first time
  /// testing: every command is written this many ms after it was computed
  /// (a late agent: in real time its commands reach the plant after their period)
  double delay_command_ms = 0.0;
  bool resume = false;        ///< join at the plant's step from the checkpoint
  /// testing: the first N participants join a partition no peer uses, so
  /// that a secure startup stalls and the participant is renewed (docs/security.md)
  int stall_participants = 0;
};

/// Runs follower `run.id` to the end of the run; returns the exit code.
int run_agent(const ProcessOptions& o, const Scenario& s, const AgentRun& run);

}  // namespace kairos::dds
