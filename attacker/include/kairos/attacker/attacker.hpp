#pragma once
// The adversary (DESIGN.md §7).
//
// Attacker: the actuator channel (eq. input_decomposition), the FDI signal
// u_ai(t) added to follower i's secure command after it left the agent;
// several scheduled attacks on one target add up. Shapes (scenario
// attacks[k].shape): the paper's decaying sinusoids, constant, ramp, seeded
// random (uniform, fresh every step, a function of (seed, target, step) only)
// and replay of a recorded command stream.
//
// Spoofer: forged samples on another agent's topic. A forged status says the
// victim sits at x0(t_k) + bias (a plausible, finite, in-range claim that
// validation cannot refuse without authentication); a forged command is the
// constant `bias`. The attacker publishes the forgery of step k+1 on tick k,
// so it reaches the readers before the true sample of step k+1 exists.
#include <optional>
#include <vector>

#include "kairos/neighbour_status.hpp"
#include "kairos/leader/leader.hpp"
#include "kairos/linalg.hpp"
#include "kairos/scenario.hpp"

namespace kairos::attacker {

class Attacker {
 public:
  explicit Attacker(const Scenario& scenario) : scenario_(scenario) {}
  /// u_ai(t_k) for follower `index` (0-based); zero when no attack is active.
  SmallVec injection(int index, double t) const;
  /// True when some attack on `index` is active at t.
  bool active(int index, double t) const;

 private:
  SmallVec shape_value(const AttackSpec& a, double t) const;
  const Scenario& scenario_;
};

class Spoofer {
 public:
  explicit Spoofer(const Scenario& scenario);
  bool any() const { return !scenario_.faults.spoof.empty(); }
  /// The forged status of follower `victim` (id) for step k, when a status
  /// spoof on it is active at t_k. k must not decrease between calls.
  std::optional<NeighbourStatus> forged_status(int victim, long k);
  /// The forged command of `victim` for step k.
  std::optional<Vec> forged_command(int victim, long k) const;

 private:
  const SpoofSpec* active(BusTopic topic, int victim, long k) const;
  const Scenario& scenario_;
  leader::Leader leader_;
  long leader_step_ = 0;
};

}  // namespace kairos::attacker
