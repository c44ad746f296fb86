#pragma once
// The physical world (DESIGN.md §1): every follower's true dynamics
//
//   x_i' = f_i(t, x_i) + g_i(x_i) (u_ci + u_ai) + d_i(x_i) omega_i(t)
//
// (eq. attacked_follower_model), integrated with RK4 at the scenario's Ts.
// The commands u_ci and attacks u_ai are held over a step (zero-order hold);
// the disturbance omega_i(t) is evaluated inside the step. The drift f_i and
// omega_i live only here: no agent sees them.
#include <nlohmann/json.hpp>

#include <array>
#include <optional>
#include <vector>

#include "kairos/linalg.hpp"
#include "kairos/scenario.hpp"
#include "kairos/signals.hpp"

namespace kairos::plant {

/// f_i(t, x) of follower `index` (0-based) under the scenario's drift model.
SmallVec drift(const DriftSpec& spec, int index, double t, const SmallVec& x);
/// paper_planar's f_i with its time-only forcing given: `forcing` =
/// (A cos(w_0 t + theta_i), A sin(w_1 t + theta_i)), forcing_signal()'s value at t.
SmallVec drift(const DriftSpec& spec, const SmallVec& x, const SmallVec& forcing);
/// paper_planar's forcing of follower `index` as a signal: no decay, channel
/// 0 the cos term, channel 1 the sin term (the plant evaluates it over a
/// step with SinusoidsOverStep).
DecayingSinusoids forcing_signal(const DriftSpec& spec, int index);

/// The plant's safe fallback for agent i at step k when no new valid command
/// arrived (bus.silent_agent): zero, or the last accepted command `last` of
/// step `last_step` while it is at most bus.hold_limit old, then zero.
Vec silent_agent_command(const BusSpec& bus, int m, const Vec* last, long last_step, long k, double dt);

/// The record of silent agents: per agent, the steps with no new valid
/// command, as spans, and whether its writer had lost liveliness.
class SilenceLog {
 public:
  explicit SilenceLog(int followers) : agents_(static_cast<std::size_t>(followers)) {}
  void note(int index, long k, bool silent, bool liveliness_lost);
  /// [{agent, silent_steps, fallback, spans: [{from_s, to_s, steps, liveliness_lost}]}], silent agents only.
  nlohmann::json report(double dt, const BusSpec& bus) const;

 private:
  struct Span {
    long from, to;
    bool liveliness_lost;
  };
  struct Agent {
    long steps = 0;
    bool open = false;
    std::vector<Span> spans;
  };
  std::vector<Agent> agents_;
};

class Plant {
 public:
  /// Followers start at Scenario::scaled_initial_state(i, scale).
  Plant(const Scenario& scenario, double scale);

  int followers() const { return static_cast<int>(states_.size()); }
  double time() const { return t_; }
  long step_index() const { return k_; }
  const Vec& state(int i) const { return states_[static_cast<std::size_t>(i)]; }

  /// omega_i(t) for follower i (zero when the scenario gives none). At
  /// t == time() it is the value the next step starts from, computed once.
  SmallVec disturbance(int i, double t) const;

  /// Advances every follower from t_k to t_{k+1} with the applied input
  /// u_i = u_ci + u_ai held constant. `applied[i]` has m entries. Allocates nothing.
  void step(const std::vector<Vec>& applied);

 private:
  const Scenario& scenario_;
  std::vector<Vec> states_;
  // Per follower, omega_i and the drift's forcing over a step (the
  // time-only terms: three RK4 times from one sin/cos per term).
  std::vector<std::optional<SinusoidsOverStep>> disturbance_over_step_, forcing_over_step_;
  // Their values at t_, t_ + dt/2 and t_ + dt, for the step from t_
  // (evaluate_time_terms, when t_ changes); omega_i zero without one.
  std::vector<std::array<SmallVec, 3>> disturbance_now_, forcing_now_;
  void evaluate_time_terms();
  double t_ = 0.0;
  long k_ = 0;
};

}  // namespace kairos::plant
