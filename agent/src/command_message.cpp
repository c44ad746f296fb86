#include "kairos/agent/command_message.hpp"

#include <cmath>

#include "kairos/agent/policy.hpp"

namespace kairos::agent {

kairos::msg::Command command_message(const FollowerOutput& out, const Scenario& s, int follower, unsigned long long run_id,
                                     long step, double t) {
  kairos::msg::Command c = dds::command_message(out.command, follower, run_id, step, t);
  c.saturated((out.command.cwiseAbs().array() >= s.control.u_bar.array() * std::tanh(kTanhArgumentBound)).any());
  c.chi(dds::to_std(out.chi));
  c.weights(dds::to_std(out.weights));
  c.residual(out.residual);
  c.sigma_min(out.sigma_min);
  c.handovers_accepted(static_cast<int32_t>(out.handovers_accepted));
  c.handovers_rejected(static_cast<int32_t>(out.handovers_rejected));
  return c;
}

}  // namespace kairos::agent
