#include "kairos/agent/command_message.hpp"

#include <cmath>

#include "kairos/agent/policy.hpp"

namespace kairos::agent {

void command_message(const FollowerOutput& out, const Scenario& s, int follower, unsigned long long run_id, long step,
                     double t, kairos::msg::Command& c) {
  dds::command_message(out.command, follower, run_id, step, t, c);
  c.saturated((out.command.cwiseAbs().array() >= s.control.u_bar.array() * std::tanh(kTanhArgumentBound)).any());
  dds::assign_std(c.chi(), out.chi);
  dds::assign_std(c.weights(), out.weights);
  c.residual(out.residual);
  c.sigma_min(out.sigma_min);
  c.handovers_accepted(static_cast<int32_t>(out.handovers_accepted));
  c.handovers_rejected(static_cast<int32_t>(out.handovers_rejected));
}

kairos::msg::Command command_message(const FollowerOutput& out, const Scenario& s, int follower, unsigned long long run_id,
                                     long step, double t) {
  kairos::msg::Command c;
  command_message(out, s, follower, run_id, step, t, c);
  return c;
}

}  // namespace kairos::agent
