#pragma once
// The adversary's actuator channel (eq. input_decomposition): the FDI signal
// u_ai(t) added to follower i's secure command after it left the agent.
// Several scheduled attacks on one target add up.
#include <vector>

#include "kairos/linalg.hpp"
#include "kairos/scenario.hpp"

namespace kairos::attacker {

class Attacker {
 public:
  explicit Attacker(const Scenario& scenario) : scenario_(scenario) {}
  /// u_ai(t) for follower `index` (0-based); zero when no attack is active.
  Vec injection(int index, double t) const;
  /// True when some attack on `index` is active at t.
  bool active(int index, double t) const;

 private:
  const Scenario& scenario_;
};

}  // namespace kairos::attacker
