#pragma once
// One follower's controller, the agent of DESIGN.md §4, with no transport in
// it: the kairos-agent process and kairos-sim both drive this class.
//
// At step k (time t_k) the agent
//   1. computes chi_i(k) from its own state, its neighbours' status and, if
//      pinned, the leader's state;
//   2. evaluates the policy u_hat(k) with its current weights W_k and the
//      running cost r_hat(k) (two-power Q_ii, saturated utilities of its own
//      and its neighbours' last commands, adversarial terms);
//   3. appends (phi(chi(k)), r_hat(k)) to its Bellman window and, once T_i of
//      history is held, forms delta(k) and offers the window to the replay
//      stack on the replay schedule;
//   4. if learning is on, integrates the two-power critic update over one step
//      (W_k -> W_{k+1}); the critic-health monitor rejects a non-finite or
//      exploding result and falls back (scenario learning.health);
//   5. returns u_hat(k), which the plant holds over [t_k, t_{k+1}).
// With learning off (a fixed critic, or one the health monitor stopped) no
// update reads r_hat or rho, so neither is evaluated: the window and the
// replay stack carry 0 for them (delta(k) and the informativity, which the
// telemetry reports, are formed as before).
#include <nlohmann/json.hpp>

#include <deque>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "kairos/agent/bellman.hpp"
#include "kairos/agent/certification.hpp"
#include "kairos/agent/off_policy.hpp"
#include "kairos/agent/cost.hpp"
#include "kairos/agent/critic.hpp"
#include "kairos/agent/critic_update.hpp"
#include "kairos/deadline.hpp"
#include "kairos/agent/replay_stack.hpp"
#include "kairos/agent/transient_plan.hpp"
#include "kairos/linalg.hpp"
#include "kairos/neighbour_status.hpp"
#include "kairos/ring_buffer.hpp"
#include "kairos/scenario.hpp"

namespace kairos::agent {

struct CriticHealth {
  bool healthy = true;
  double diverged_at = -1.0;  ///< time of the first rejected update, < 0 if none
  std::string reason;
  int rejected_updates = 0;
};

struct FollowerOutput {
  SmallVec command;   ///< u_ci(k)
  SmallVec chi;       ///< chi_i(k)
  Vec weights;   ///< W_k, the weights u_ci(k) came from
  double residual = 0.0;   ///< delta_i(k); NaN until the window is full
  double sigma_min = 0.0;  ///< varsigma_i after this step's replay offer
  double alpha_c = 0.0;    ///< the gain this step's update used (0 when not learning)
  long handovers_accepted = 0;  ///< certified hand-overs so far (certified_off_policy)
  long handovers_rejected = 0;
};

/// One hand-over attempt's candidate (certified off-policy learning).
struct CandidateRecord {
  double t = 0.0;
  Vec weights;          ///< in the learner's basis
  bool certified = false;
  bool installed = false;  ///< false for a certified candidate when learning.hand_over is false
  std::string reason;   ///< why it was refused; empty when certified
  double residual_ratio = 0.0;  ///< least squares: the evaluation's relative Bellman residual
};

/// The record of certified hand-overs of one agent.
struct HandoverRecord {
  long accepted = 0, rejected = 0;
  long certified_not_handed_over = 0;      ///< learning.hand_over: false
  std::map<std::string, long> rejections;  ///< by reason (numbers stripped)
  std::string last_reason;
  std::vector<double> accepted_at;         ///< times of accepted hand-overs
  std::vector<CandidateRecord> candidates; ///< every attempt, oldest first
};

class FollowerController {
 public:
  /// `index` is 0-based (follower id = index + 1).
  FollowerController(const Scenario& scenario, int index, const DeadlineDesign& design);

  int index() const { return index_; }
  /// The status this follower publishes at the current step.
  NeighbourStatus status(const SmallVec& own_state) const;

  /// One control step. `neighbours` are the statuses of graph.neighbours(i),
  /// in that order; `leader_state` is read only when b_i0 > 0. The output is
  /// the controller's own, valid until the next step; a steady-state step
  /// allocates nothing (tests/test_allocations.cpp).
  const FollowerOutput& step(long k, double t, const SmallVec& own_state, const std::vector<NeighbourStatus>& neighbours,
                             const SmallVec& leader_state);

  /// The critic's own weights (the initial critic's basis).
  const Vec& weights() const { return weights_; }
  /// True once a learned critic of a separate learner basis is in charge.
  bool learned_in_charge() const { return charge_learned_; }
  /// The weights in charge, in the basis in charge.
  const Vec& weights_in_charge() const { return charge_learned_ ? learned_weights_ : weights_; }
  const CriticBasis& basis_in_charge() const { return charge_learned_ ? learner_basis_ : basis_; }
  /// The run's transient (transient_plan.hpp): the planned slope when this
  /// agent planned it (critic.initial_from "transient_plan"), the realised
  /// one from its own chi_i, and sliding_cost at each — what an episode
  /// runner checks against the measured J_i before it trusts a plan.
  struct TransientSummary {
    std::optional<double> planned_slope, realized_slope, predicted_cost_planned, predicted_cost_realized;
  };
  TransientSummary transient_summary() const;
  /// The weights published per step (telemetry W columns, Scenario::weight_columns()):
  /// the critic's own; with a separate learner basis followed by the learned
  /// critic's, the part not in charge NaN.
  /// Written into `w` (no allocation once w has its size).
  void published_weights(Vec& w) const;
  const Vec& initial_weights() const { return initial_weights_; }
  const ReplayStack& replay_stack() const { return replay_; }
  const CriticHealth& health() const { return health_; }
  /// T_E,i: the first time varsigma_i exceeded the threshold, or nullopt.
  std::optional<double> informativity_time() const { return informativity_time_; }
  double sigma_min() const { return sigma_min_; }
  /// varsigma at T_E and its lowest value since (NaN before T_E).
  double sigma_min_at_informativity() const { return sigma_min_at_informativity_; }
  double sigma_min_lowest_after_informativity() const { return sigma_min_lowest_after_; }
  /// The first time after T_E that varsigma fell to the threshold or below
  /// (the stack lost rank, e.g. fifo replacing what made it informative).
  std::optional<double> informativity_lost_at() const { return informativity_lost_at_; }
  double alpha_c() const { return alpha_c_; }
  const CriticGain& last_gain() const { return gain_; }
  bool learning() const { return learning_; }
  const HandoverRecord& handovers() const { return handovers_; }

  /// Everything the controller has learned and holds: the critic (certified
  /// and learner) weights, the replay stack, the Bellman window ring, the
  /// off-policy windows and samples, health, hand-overs, the last command.
  /// JSON numbers carry 17 significant digits, so a restore is exact.
  /// `step` is the last step this state includes.
  nlohmann::json checkpoint(long step) const;
  /// Puts a checkpoint back. With `contiguous` false (the agent resumes at a
  /// later step than the checkpoint's next one) the Bellman window and the
  /// pending off-policy step are cleared: an integral across the gap would
  /// not be a Bellman sample. Throws std::invalid_argument when the
  /// checkpoint is of another scenario or malformed.
  void restore(const nlohmann::json& checkpoint, bool contiguous);
  /// The agent missed steps (it was cut off and the run went on): the
  /// Bellman window and the pending off-policy step are cleared, as after a
  /// non-contiguous restore; what was learned stays.
  void discontinuity();
  /// Grows whenever learned data change (a replay sample stored, a hand-over).
  long learned_events() const;

 private:
  // certified_off_policy (docs/learning.md)
  void off_policy_step(long k, double t, const SmallVec& chi, const SmallVec& command, const SmallVec& gain,
                       const std::vector<NeighbourStatus>& nbs, FollowerOutput& out);
  TargetPolicy target_policy() const;
  /// The greedy policy of learner-basis weights w.
  TargetPolicy learner_policy(const Vec& w) const;
  SmallVec gradient_in_charge(const SmallVec& chi) const;
  /// g_i(x) of the input model, evaluated once per state: status() and
  /// step() of the same step share it.
  const SmallVec& input_gain(const SmallVec& x) const;
  void note_informativity(double t, bool enough_samples);
  double running_cost(const SmallVec& chi, const SmallVec& command, const SmallVec& grad, const SmallVec& input_gain,
                      const SmallVec& disturbance_gain, const std::vector<NeighbourStatus>& nbs) const;
  Certificate least_squares_candidate(Vec& candidate);
  /// The greedy step must not raise the value on the recent states ("" when it does not).
  std::string improvement_refusal(const Vec& candidate, const Vec& evaluated, const std::vector<std::size_t>& used_index) const;
  bool ready_for_attempt(double t) const;
  Vec learner_basis_initial() const;
  std::vector<Vec> certification_probes() const;
  /// quadratic_bowl learner: the candidate projected onto the certifiable set
  /// (gain cap, bowl margin); the refusal when it cannot be, else empty.
  std::string project_candidate(Vec& candidate) const;
  /// The sampled-data cap on c at this margin (velocity_weight_cap for this agent).
  double gain_cap(double margin) const;
  /// The closed-loop checks (position feedback, command, predicted decrease); the refusal, else empty.
  std::string closed_loop_refusal(const Vec& candidate) const;
  Certificate gradient_flow_candidate(Vec& candidate);
  double policy_change(const Vec& candidate) const;
  void reevaluate_samples();
  void try_handover(double t);
  double alpha_for_current_stack();
  void offer_replay(double t);
  void update_critic(double t, const Vec& delta_phi, double rho, bool window_full);
  /// One step h of the scenario's integrator on objective_ from w into next_weights_.
  void integrate_critic(const Vec& w, double h);

  // Per-step buffers, sized once, so that a step allocates nothing.
  FollowerOutput out_;
  std::vector<SmallVec> shifted_;  ///< the neighbours' x_j - h_j
  Vec delta_phi_;
  Vec next_weights_;
  CriticUpdateWorkspace update_workspace_;

  const Scenario& scenario_;
  int index_;
  DeadlineDesign design_;
  CriticBasis basis_;
  StatePenalty penalty_;
  BellmanWindow window_;
  ReplayStack replay_;
  ResidualObjective objective_;
  Vec weights_, initial_weights_;
  SmallVec last_command_;
  mutable SmallVec gain_state_, input_gain_;  ///< input_gain()'s x and g_i(x)
  Vec phi_;
  Mat jac_;
  bool learning_;
  long replay_period_steps_;
  CriticHealth health_;
  std::optional<double> informativity_time_;
  double sigma_min_ = 0.0;
  double sigma_min_at_informativity_ = std::numeric_limits<double>::quiet_NaN();
  double sigma_min_lowest_after_ = std::numeric_limits<double>::quiet_NaN();
  std::optional<double> informativity_lost_at_;
  double alpha_c_ = 0.0;
  CriticGain gain_;

  // certified_off_policy state
  CriticBasis learner_basis_;                      ///< the critic's basis, or learning.learner.basis
  bool charge_learned_ = false;                    ///< a separate learner's critic is in charge
  Vec learned_weights_;                            ///< that critic's weights
  Vec learner_;                                    ///< W being learned (the value of the certified policy)
  RingBuffer<SmallVec> recent_command_;            ///< closed-loop u for the readiness check, as recent_chi_
  RingBuffer<SmallVec> recent_gain_;               ///< closed-loop diag G_ii, as recent_chi_
  RingBuffer<WindowPoint> window_points_;          ///< the last T_i + Ts of completed steps
  std::vector<std::vector<WindowPoint>> windows_;  ///< replay windows, at most M (oldest dropped)
  std::vector<OffPolicySample> samples_;           ///< the windows evaluated for the certified policy
  RingBuffer<SmallVec> recent_chi_;                ///< closed-loop chi for the decrease check
  std::optional<WindowPoint> pending_;             ///< step k-1, waiting for the neighbours' u(k-1)
  std::vector<SmallVec> previous_neighbour_gains_;
  HandoverRecord handovers_;
  long certification_period_steps_ = 100;

  // The planned transient
  void plan_transient(const SmallVec& chi);
  bool plan_transient_ = false;           ///< critic.initial_from asked for it
  std::optional<double> planned_slope_;   ///< set at the first step
  TransientObserver transient_;
};

}  // namespace kairos::agent
