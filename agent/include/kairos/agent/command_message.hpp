#pragma once
// The bus message of one controller step: the agent's side of the messages
// layer (kairos/dds/messages.hpp knows nothing of the agent). Used by the
// kairos-agent process and by kairos-sim, so both publish the same command.
// Library kairos_agent_bus (it needs the IDL types; kairos_agent_core does not).
#include "kairos.h"
#include "kairos/agent/follower.hpp"
#include "kairos/dds/messages.hpp"

namespace kairos::agent {

/// cmd(k) for the controller's output: u_ci(k), whether it is at the tanh
/// bound, and the record the plant's telemetry shows (chi, weights, residual,
/// varsigma, hand-overs).
kairos::msg::Command command_message(const FollowerOutput& out, const Scenario& s, int follower, unsigned long long run_id,
                                     long step, double t);
/// The same into `c`, reusing its vectors.
void command_message(const FollowerOutput& out, const Scenario& s, int follower, unsigned long long run_id, long step,
                     double t, kairos::msg::Command& c);

}  // namespace kairos::agent
