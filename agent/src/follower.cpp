#include "kairos/agent/follower.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include "kairos/agent/policy.hpp"
#include "kairos/agent/certification.hpp"
#include "kairos/agent/policy_iteration.hpp"
#include "kairos/graph.hpp"
#include "kairos/input_model.hpp"

namespace kairos::agent {

FollowerController::FollowerController(const Scenario& s, int index, const DeadlineDesign& design)
    : scenario_(s),
      index_(index),
      design_(design),
      basis_(s.critic),
      penalty_(state_penalty(s, design.lambda_x)),
      window_(static_cast<int>(std::llround(s.learning.window / s.time.dt)), basis_.size(), s.time.dt),
      replay_(s.learning.replay.capacity, basis_.size(), s.learning.replay.selection),
      objective_(design.exponents),
      weights_(s.critic.initial_weights),
      initial_weights_(s.critic.initial_weights),
      last_command_(Vec::Zero(s.m)),
      learning_(s.learning.enabled),
      replay_period_steps_(std::llround(s.learning.replay.period / s.time.dt)),
      learner_basis_(s.learner_critic()),
      learner_(s.learner_critic().initial_weights),
      recent_command_(static_cast<std::size_t>(std::llround(s.learning.certification.recent / s.time.dt))),
      recent_gain_(recent_command_.capacity()),
      window_points_(static_cast<std::size_t>(window_.window_steps()) + 1),
      recent_chi_(recent_command_.capacity()),
      certification_period_steps_(std::llround(s.learning.certification.period / s.time.dt)),
      transient_(s.deadline.residual_radius) {
  if (index < 0 || index >= s.followers_count()) throw std::out_of_range("FollowerController: bad follower index");
  if (!s.critic.initial_critics.empty()) {  // critic.initial_from: carried from an earlier run
    const auto& ic = s.critic.initial_critics[static_cast<std::size_t>(index)];
    if (ic.planned_transient) {
      plan_transient_ = true;  // the critic is made at the first step, from chi_i(0)
    } else if (ic.learned) {
      charge_learned_ = true;
      learned_weights_ = ic.weights;
      learner_ = ic.weights;
    } else {
      weights_ = initial_weights_ = ic.weights;
      if (!s.separate_learner()) learner_ = ic.weights;
    }
  }
}

NeighbourStatus FollowerController::status(const SmallVec& x) const {
  const auto& f = scenario_.followers[static_cast<std::size_t>(index_)];
  return {index_ + 1, x - f.offset, input_gain(x), input_diagonal(scenario_.disturbance_matrix, index_, x),
          last_command_};
}

const SmallVec& FollowerController::input_gain(const SmallVec& x) const {
  // Compared exactly (a NaN never matches, so it is evaluated again).
  if (gain_state_.size() != x.size() || gain_state_ != x) {
    input_gain_ = input_diagonal(scenario_.input_matrix, index_, x);
    gain_state_ = x;
  }
  return input_gain_;
}

// The paper's running cost r_hat(k) with the adversarial terms: Q_ii(chi) +
// U(u_i) - gamma^2 |varpi_i|^2_T + sum over neighbours j of U_j(u_j) - gamma^2 |varpi_j|^2_T,
// where varpi_j sees j's channels through -a_ij.
double FollowerController::running_cost(const SmallVec& chi, const SmallVec& command, const SmallVec& grad,
                                        const SmallVec& input_gain, const SmallVec& disturbance_gain,
                                        const std::vector<NeighbourStatus>& nbs) const {
  const auto& g = scenario_.graph;
  const auto& nb_ids = g.neighbours(index_);
  const double gamma = scenario_.cost.attenuation;
  // B_i = [D_i G_i] and B_ij = -a_ij [D_j G_j] on the velocity channels (adversary_cost).
  double r_hat = penalty_(chi) + saturated_utility(command, scenario_.control.u_bar, scenario_.control.r) -
                 adversary_cost(gamma, scenario_.cost.t_self, 1.0, disturbance_gain, input_gain, grad);
  for (std::size_t q = 0; q < nbs.size(); ++q) {
    const double a = g.a(index_, nb_ids[q]);
    r_hat += saturated_utility(nbs[q].last_command, scenario_.control.u_bar, scenario_.control.r_neighbour) -
             adversary_cost(gamma, scenario_.cost.t_neighbour, -a, nbs[q].disturbance_diagonal, nbs[q].input_diagonal, grad);
  }
  return r_hat;
}

// T_E is the first time varsigma passes the threshold; after it the stack
// must stay informative (the paper retains it): the lowest varsigma after
// T_E and the first time it fell back below the threshold are kept.
void FollowerController::note_informativity(double t, bool enough_samples) {
  const double threshold = scenario_.learning.replay.informativity_threshold;
  if (!informativity_time_) {
    if (enough_samples && sigma_min_ > threshold) {
      informativity_time_ = t;
      sigma_min_at_informativity_ = sigma_min_lowest_after_ = sigma_min_;
    }
    return;
  }
  sigma_min_lowest_after_ = std::min(sigma_min_lowest_after_, sigma_min_);
  if (!informativity_lost_at_ && !(sigma_min_ > threshold)) informativity_lost_at_ = t;
}

const FollowerOutput& FollowerController::step(long k, double t, const SmallVec& x,
                                               const std::vector<NeighbourStatus>& nbs, const SmallVec& leader_state) {
  const auto& g = scenario_.graph;
  const auto& f = scenario_.followers[static_cast<std::size_t>(index_)];
  const auto& nb_ids = g.neighbours(index_);
  if (nbs.size() != nb_ids.size())
    throw std::invalid_argument("follower " + std::to_string(index_ + 1) + ": expected " +
                                std::to_string(nb_ids.size()) + " neighbour statuses, got " + std::to_string(nbs.size()));

  // 1. chi_i
  shifted_.resize(nbs.size());
  for (std::size_t q = 0; q < nbs.size(); ++q) shifted_[q] = nbs[q].shifted_state;
  FollowerOutput& out = out_;
  out.residual = out.sigma_min = out.alpha_c = 0.0;
  out.chi = coordination_error(g, index_, x - f.offset, shifted_, leader_state);
  if (plan_transient_ && !planned_slope_) plan_transient(out.chi);
  transient_.add(out.chi);

  // 2. policy and running cost with W_k (the critic in charge)
  basis_.evaluate(out.chi, phi_, jac_);
  SmallVec grad(scenario_.n);
  if (charge_learned_) grad = gradient_in_charge(out.chi);
  else grad.noalias() = jac_.transpose() * weights_;
  const double kappa = g.kappa(index_);
  const SmallVec& gi = input_gain(x);
  const SmallMat G = velocity_channel_matrix(kappa * gi);
  SmallVec z = policy_argument(scenario_.control.u_bar, scenario_.control.r, G, grad);
  const auto& ex = scenario_.learning.excitation;
  if (ex.kind == ExcitationSpec::Kind::Sines && t < ex.stop)
    for (Eigen::Index l = 0; l < z.size(); ++l)
      for (Eigen::Index q = 0; q < ex.frequencies.size(); ++q)
        z(l) += ex.amplitude * std::sin(ex.frequencies(q) * t + static_cast<double>(index_ + l + q));
  out.command = saturate(scenario_.control.u_bar, z);

  // The off-policy learner evaluates its own running cost from the stored windows.
  if (scenario_.learning.method == LearningSpec::Method::CertifiedOffPolicy) {
    published_weights(out.weights);
    off_policy_step(k, t, out.chi, out.command, kappa * gi, nbs, out);
    if (!out.command.allFinite()) throw std::runtime_error("follower " + std::to_string(index_ + 1) + ": non-finite command");
    last_command_ = out.command;
    return out;
  }

  // Nothing reads r_hat or rho with learning off (follower.hpp).
  const double r_hat =
      learning_ ? running_cost(out.chi, out.command, grad, kappa * gi,
                               kappa * input_diagonal(scenario_.disturbance_matrix, index_, x), nbs)
                : 0.0;

  // 3. Bellman window and replay
  window_.push(phi_, r_hat);
  out.weights = weights_;
  out.residual = std::numeric_limits<double>::quiet_NaN();
  double rho = 0.0;
  if (window_.full()) {
    window_.delta_phi(delta_phi_);
    rho = learning_ ? window_.integral() : 0.0;
    // With learning off there is no residual to report (the fixed critic is not fitted).
    if (learning_) out.residual = bellman_residual(weights_, delta_phi_, rho);
    const auto& rp = scenario_.learning.replay;
    if (t >= rp.start - 1e-12 && t <= rp.stop + 1e-12 && k % replay_period_steps_ == 0) {
      if (replay_.offer({delta_phi_, rho, t})) {
        sigma_min_ = replay_.informativity();
        note_informativity(t, replay_.size() >= basis_.size());
      }
    }
  }
  out.sigma_min = sigma_min_;

  // 4. critic update
  if (learning_) update_critic(t, delta_phi_, rho, window_.full());
  out.alpha_c = learning_ ? alpha_c_ : 0.0;

  // 5. command
  if (!out.command.allFinite()) throw std::runtime_error("follower " + std::to_string(index_ + 1) +
                                                         ": non-finite command from finite weights; inputs are not finite");
  last_command_ = out.command;
  return out;
}

void FollowerController::published_weights(Vec& w) const {
  if (!scenario_.separate_learner()) {
    w = weights_;
    return;
  }
  w.setConstant(basis_.size() + learner_basis_.size(), std::numeric_limits<double>::quiet_NaN());
  if (charge_learned_) w.tail(learner_basis_.size()) = learned_weights_;
  else w.head(basis_.size()) = weights_;
}

SmallVec FollowerController::gradient_in_charge(const SmallVec& chi) const {
  return basis_in_charge().gradient(chi, weights_in_charge());
}

TargetPolicy FollowerController::target_policy() const {
  // The policy of the certified critic (the one in charge).
  return [this](const SmallVec& chi, const SmallVec& gain) {
    return saturated_policy(scenario_.control.u_bar, scenario_.control.r, velocity_channel_matrix(gain),
                            gradient_in_charge(chi));
  };
}

void FollowerController::reevaluate_samples() {
  samples_.clear();
  const auto pi = target_policy();
  for (const auto& w : windows_)
    samples_.push_back(off_policy_sample(learner_basis_, w, scenario_.time.dt, pi, penalty_, scenario_.control.u_bar,
                                         scenario_.control.r));
}

void FollowerController::off_policy_step(long k, double t, const SmallVec& chi, const SmallVec& command,
                                         const SmallVec& gain, const std::vector<NeighbourStatus>& nbs,
                                         FollowerOutput& out) {
  const auto& L = scenario_.learning;
  const auto& g = scenario_.graph;
  const auto& nb_ids = g.neighbours(index_);
  // Complete step k-1 now that the neighbours' commands u_j(k-1) are known.
  if (pending_) {
    SmallVec drive = SmallVec::Zero(scenario_.n);
    if (L.compensate_neighbours && previous_neighbour_gains_.size() == nbs.size())
      for (std::size_t q = 0; q < nbs.size(); ++q)
        drive.tail(scenario_.m) -= g.a(index_, nb_ids[q]) * previous_neighbour_gains_[q].cwiseProduct(nbs[q].last_command);
    pending_->neighbour_drive = drive;
    window_points_.push_back(*pending_);
    pending_.reset();
    const auto w_steps = static_cast<std::size_t>(window_.window_steps());
    const long kp = k - 1;
    const double tp = static_cast<double>(kp) * scenario_.time.dt;
    if (window_points_.size() == w_steps + 1 && tp >= L.replay.start - 1e-12 && tp <= L.replay.stop + 1e-12 &&
        kp % replay_period_steps_ == 0) {
      windows_.emplace_back(window_points_.begin(), window_points_.end());
      samples_.push_back(off_policy_sample(learner_basis_, windows_.back(), scenario_.time.dt, target_policy(), penalty_,
                                           scenario_.control.u_bar, scenario_.control.r));
      if (static_cast<int>(windows_.size()) > L.replay.capacity) {
        windows_.erase(windows_.begin());
        samples_.erase(samples_.begin());
      }
      if (static_cast<int>(samples_.size()) >= learner_basis_.size()) {
        Mat psi(learner_basis_.size(), static_cast<Eigen::Index>(samples_.size()));
        for (std::size_t q = 0; q < samples_.size(); ++q)
          psi.col(static_cast<Eigen::Index>(q)) = samples_[q].delta_psi / regressor_norm(samples_[q].delta_psi);
        sigma_min_ = Eigen::JacobiSVD<Mat>(psi).singularValues()(learner_basis_.size() - 1);
        note_informativity(tp, true);
      }
    }
  }
  pending_ = WindowPoint{chi, command, gain, SmallVec()};
  previous_neighbour_gains_.resize(nbs.size());
  for (std::size_t q = 0; q < nbs.size(); ++q) previous_neighbour_gains_[q] = nbs[q].input_diagonal;
  recent_chi_.push_back(chi);
  recent_command_.push_back(command);
  recent_gain_.push_back(gain);

  out.sigma_min = sigma_min_;
  out.residual = samples_.empty() ? std::numeric_limits<double>::quiet_NaN()
                                  : bellman_residual(learner_, samples_.back().delta_psi, samples_.back().rho);
  const bool gradient_flow = L.learner.evaluation == LearnerSpec::Evaluation::GradientFlow;
  if (learning_ && !samples_.empty() && !gradient_flow) {
    if (k > 0 && k % certification_period_steps_ == 0 && static_cast<int>(samples_.size()) >= L.replay.capacity &&
        ready_for_attempt(t))
      try_handover(t);
  }
  // The learner: the two-power update on the off-policy residuals.
  if (learning_ && !samples_.empty() && gradient_flow) {
    objective_.clear();
    for (const auto& smp : samples_) objective_.add(smp.delta_psi, smp.rho, L.k1_replay, L.k2_replay);
    alpha_c_ = alpha_for_current_stack();
    const double h = alpha_c_ * scenario_.time.dt;
    integrate_critic(learner_, h);
    Vec& next = next_weights_;
    if (!next.allFinite() || next.norm() > L.health.max_weight_norm) {
      ++health_.rejected_updates;
      // restart the learner from the certified critic (or where it started, for a learner basis of its own)
      next = !scenario_.separate_learner() ? weights_ : charge_learned_ ? learned_weights_ : learner_basis_initial();
    }
    learner_ = next;
    // Hand-overs only from a full replay stack: a fit to a few windows passes
    // any residual check and says nothing about the rest of the region.
    if (k > 0 && k % certification_period_steps_ == 0 && static_cast<int>(samples_.size()) >= L.replay.capacity &&
        ready_for_attempt(t))
      try_handover(t);
  }
  out.alpha_c = learning_ ? alpha_c_ : 0.0;
  out.handovers_accepted = handovers_.accepted;
  out.handovers_rejected = handovers_.rejected;
}

bool FollowerController::ready_for_attempt(double t) const {
  const auto& C = scenario_.learning.certification;
  if (t < C.start - 1e-12 || t > C.stop + 1e-12) return false;
  // Ready when the recent loop is out of saturation: while saturated the
  // applied input is the policy's sign, and the data say nothing of dV/dchi_v.
  if (C.ready_saturation < 1.0)
    for (const auto& u : recent_command_)
      if ((u.cwiseAbs().cwiseQuotient(scenario_.control.u_bar)).maxCoeff() >= C.ready_saturation) return false;
  return true;
}

Vec FollowerController::learner_basis_initial() const { return scenario_.learner_critic().initial_weights; }

double FollowerController::policy_change(const Vec& w) const {
  // Trust: how far the candidate's policy would move the commands on the recent closed loop.
  double worst = 0.0;
  Vec phi;
  Mat jac;
  for (std::size_t q = 0; q < recent_chi_.size(); ++q) {
    learner_basis_.evaluate(recent_chi_[q], phi, jac);
    const Mat G = velocity_channel_matrix(recent_gain_[q]);
    const Vec a = saturated_policy(scenario_.control.u_bar, scenario_.control.r, G, jac.transpose() * w);
    const Vec b = saturated_policy(scenario_.control.u_bar, scenario_.control.r, G, gradient_in_charge(recent_chi_[q]));
    worst = std::max(worst, ((a - b).cwiseAbs().cwiseQuotient(scenario_.control.u_bar)).maxCoeff());
  }
  return worst;
}

std::vector<Vec> FollowerController::certification_probes() const {
  std::vector<Vec> probes;
  for (const auto& w : windows_) probes.push_back(w.front().chi);
  probes.insert(probes.end(), recent_chi_.begin(), recent_chi_.end());
  // And the operating region itself: fixed pseudo-random directions (the
  // same in every run) at radii up to r_Omega.
  std::uint64_t seed = 0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(index_ + 1);
  auto next = [&seed] {
    seed ^= seed << 13;
    seed ^= seed >> 7;
    seed ^= seed << 17;
    return static_cast<double>(seed % 2000001) / 1000000.0 - 1.0;
  };
  for (int d = 0; d < 48; ++d) {
    Vec dir(scenario_.n);
    for (int c = 0; c < scenario_.n; ++c) dir(c) = next() * scenario_.critic.normalisation(c);
    if (dir.norm() == 0) continue;
    dir.normalize();
    for (double r : {0.1, 0.25, 0.5, 1.0}) probes.push_back(r * scenario_.deadline.operating_radius * dir);
  }
  return probes;
}

Certificate FollowerController::gradient_flow_candidate(Vec& candidate) {
  const auto& C = scenario_.learning.certification;
  candidate = learner_;
  if (!C.enabled) {
    Certificate cert;
    cert.accepted = learner_.allFinite();
    if (!cert.accepted) cert.reason = "non-finite weights";
    return cert;
  }
  Certificate cert;
  if (const auto refusal = project_candidate(candidate); !refusal.empty()) {
    cert.reason = refusal;
    return cert;
  }
  const std::vector<Vec> recent(recent_chi_.begin(), recent_chi_.end());
  cert = certify(learner_basis_, candidate, samples_, certification_probes(), recent, window_.window_steps(),
                 {C.radius_min, C.residual_tolerance, C.decrease_fraction, C.policy_trust},
                 [this](const Vec& w) { return policy_change(w); });
  if (cert.accepted)
    if (const auto refusal = closed_loop_refusal(candidate); !refusal.empty()) {
      cert.accepted = false;
      cert.reason = refusal;
    }
  return cert;
}

TargetPolicy FollowerController::learner_policy(const Vec& w) const {
  return [this, w](const SmallVec& chi, const SmallVec& gain) {
    return saturated_policy(scenario_.control.u_bar, scenario_.control.r, velocity_channel_matrix(gain),
                            learner_basis_.gradient(chi, w));
  };
}

// The largest velocity weight c this agent's sampled velocity loop carries
// (policy_iteration.hpp), with G_bar = kappa_i * max g_i.
double FollowerController::gain_cap(double margin) const {
  const Vec gain_bound = scenario_.graph.kappa(index_) * input_diagonal_bound(scenario_.input_matrix);
  return velocity_weight_cap(margin, scenario_.time.dt, scenario_.control.u_bar, scenario_.control.r, gain_bound,
                             scenario_.critic.normalisation.tail(scenario_.m));
}

// The planned transient (transient_plan.hpp): slide in on the line that
// minimises the closed-form cost from chi_i(0), with c at half the
// sampled-data gain cap, so the critic in charge is certifiable as it stands.
void FollowerController::plan_transient(const SmallVec& chi) {
  const auto m = scenario_.m;
  planned_slope_ = planned_slope(penalty_, chi.head(m), scenario_.time.horizon);
  const double margin = scenario_.learning.certification.gain_margin;
  const Vec& norm = scenario_.critic.normalisation;
  learned_weights_ = learner_ = transient_critic(*planned_slope_, gain_cap(margin > 0 ? margin : 0.95), norm(0), norm(m));
  charge_learned_ = true;
}

FollowerController::TransientSummary FollowerController::transient_summary() const {
  TransientSummary s;
  const Vec& p0 = transient_.initial_position_error();
  const double H = scenario_.time.horizon;
  s.planned_slope = planned_slope_;
  s.realized_slope = transient_.slope();
  if (p0.size() == scenario_.m && p0.norm() > 0) {
    if (planned_slope_) s.predicted_cost_planned = sliding_cost(penalty_, p0, *planned_slope_, H);
    if (s.realized_slope && *s.realized_slope > 0) s.predicted_cost_realized = sliding_cost(penalty_, p0, *s.realized_slope, H);
  }
  return s;
}

std::string FollowerController::project_candidate(Vec& candidate) const {
  if (learner_basis_.kind() != CriticSpec::Basis::QuadraticBowl) return {};
  const auto& C = scenario_.learning.certification;
  const double c_max = C.gain_margin > 0 ? gain_cap(C.gain_margin) : std::numeric_limits<double>::infinity();
  const auto proj = project_to_bowl(candidate, c_max);
  if (proj.refusal.empty()) candidate = proj.weights;
  return proj.refusal;
}

std::string FollowerController::closed_loop_refusal(const Vec& candidate) const {
  const auto& C = scenario_.learning.certification;
  const auto& u_bar = scenario_.control.u_bar;
  const bool structured = learner_basis_.kind() == CriticSpec::Basis::QuadraticBowl;
  if (structured && C.position_feedback > 0 &&
      !(candidate(1) >= C.position_feedback * 2.0 * std::sqrt(candidate(0) * candidate(2)))) {
    return "too little position feedback: b = " + std::to_string(candidate(1));
  }
  if (structured && C.damping > 0 && !recent_gain_.empty()) {
    const auto m = scenario_.m;
    const Vec& norm = scenario_.critic.normalisation;
    Vec least = recent_gain_.front();
    for (const auto& g : recent_gain_) least = least.cwiseMin(g);
    for (Eigen::Index l = 0; l < m; ++l) {
      const double zeta = damping_ratio(candidate, least(l), scenario_.control.r(l), norm(l), norm(m + l));
      if (!(zeta >= C.damping)) return "too little damping: zeta = " + std::to_string(zeta) + " on axis " + std::to_string(l + 1);
    }
  }
  const std::vector<Vec> recent(recent_chi_.begin(), recent_chi_.end());
  Vec phi;
  Mat jac;
  if (C.command_limit > 0)
    for (std::size_t q = 0; q < recent.size(); ++q) {
      learner_basis_.evaluate(recent[q], phi, jac);
      const Vec u = saturated_policy(u_bar, scenario_.control.r, velocity_channel_matrix(recent_gain_[q]),
                                     jac.transpose() * candidate);
      const double share = (u.cwiseAbs().cwiseQuotient(u_bar)).maxCoeff();
      if (!(share <= C.command_limit)) {
        return "command too large on the recent closed loop: " + std::to_string(share) + " of u_bar";
      }
    }
  if (C.predicted_decrease) {
    // Under its own policy, the candidate's value changes over a window by
    // W^T Delta psi(candidate policy) (the off-policy identity, first order):
    // it must fall on average over the recent windows.
    const TargetPolicy own = learner_policy(candidate);
    // The stored windows end every replay period: the last recent/period of them.
    const auto last = static_cast<std::size_t>(
        std::max(1LL, std::llround(scenario_.learning.certification.recent / scenario_.learning.replay.period)));
    double sum = 0.0;
    int count = 0;
    const double dt = scenario_.time.dt;
    for (std::size_t w = windows_.size() > last ? windows_.size() - last : 0; w < windows_.size(); ++w) {
      const auto smp = off_policy_sample(learner_basis_, windows_[w], dt, own, penalty_, u_bar, scenario_.control.r);
      sum += candidate.dot(smp.delta_psi);
      ++count;
    }
    if (count == 0 || !(sum < 0.0)) {
      return "no predicted decrease: the candidate's value would not fall along the recent windows";
    }
  }
  return {};
}

// V' of the candidate's own policy from the same windows: the greedy step
// must not raise the value on the recent states (V' <= V on average).
std::string FollowerController::improvement_refusal(const Vec& candidate, const Vec& evaluated,
                                                    const std::vector<std::size_t>& used_index) const {
  const TargetPolicy own = learner_policy(candidate);
  std::vector<OffPolicySample> theirs;
  for (std::size_t w : used_index)
    theirs.push_back(off_policy_sample(learner_basis_, windows_[w], scenario_.time.dt, own, penalty_, scenario_.control.u_bar,
                                       scenario_.control.r));
  const auto next = evaluate_policy(theirs);
  if (!next) return "no improvement: the candidate's policy cannot be evaluated";
  double now = 0.0, then = 0.0;
  for (const auto& chi : recent_chi_) {
    const Vec phi_r = learner_basis_.features(chi);
    now += evaluated.dot(phi_r);
    then += next->weights.dot(phi_r);
  }
  if (then <= now) return "";
  return "no improvement: the candidate's own value is above the value in charge on the recent states (" +
         std::to_string(then / std::max(1e-300, std::abs(now))) + ")";
}

Certificate FollowerController::least_squares_candidate(Vec& candidate) {
  const auto& C = scenario_.learning.certification;
  const auto& u_bar = scenario_.control.u_bar;
  Certificate cert;
  // 1. Evaluation of the policy in charge on the unsaturated windows.
  std::vector<OffPolicySample> used;
  std::vector<std::size_t> used_index;
  for (std::size_t w = 0; w < windows_.size(); ++w) {
    double worst = 0.0;
    for (const auto& p : windows_[w]) worst = std::max(worst, (p.command.cwiseAbs().cwiseQuotient(u_bar)).maxCoeff());
    if (worst < C.unsaturated) {
      used.push_back(samples_[w]);
      used_index.push_back(w);
    }
  }
  const auto eval = evaluate_policy(used);
  if (!eval) {
    cert.reason = "too few unsaturated windows: " + std::to_string(used.size());
    return cert;
  }
  if (!(eval->inverse_condition > C.min_informativity)) {
    cert.reason = "uninformative windows: inverse condition " + std::to_string(eval->inverse_condition);
    return cert;
  }
  cert.residual_ratio = eval->residual_ratio;
  // 2. Improvement: the greedy policy of the fitted value, projected onto the certifiable set.
  candidate = eval->weights;
  if (const auto refusal = project_candidate(candidate); !refusal.empty()) {
    cert.reason = refusal;
    return cert;
  }
  if (!C.enabled) {
    cert.accepted = candidate.allFinite();
    if (!cert.accepted) cert.reason = "non-finite weights";
    return cert;
  }
  if (cert.reason = residual_refusal(eval->residual_ratio, C.residual_tolerance); !cert.reason.empty()) return cert;
  // 3. The structural and closed-loop checks, and the improvement inequality;
  //    a projected greedy step that fails them may pass as a shorter step from
  //    the learned critic in charge (step_back halvings, each checked again).
  const Vec greedy = candidate;
  for (int half = 0;; ++half) {
    cert.reason = closed_loop_refusal(candidate);
    if (cert.reason.empty() && C.improvement) cert.reason = improvement_refusal(candidate, eval->weights, used_index);
    if (cert.reason.empty()) break;
    if (half >= C.step_back || !charge_learned_) return cert;
    candidate = learned_weights_ + std::ldexp(1.0, -(half + 1)) * (greedy - learned_weights_);
  }
  if (C.policy_trust < 1.0) {
    cert.policy_change = policy_change(candidate);
    if (cert.reason = trust_region_refusal(cert.policy_change, C.policy_trust); !cert.reason.empty()) return cert;
  }
  cert.accepted = true;
  return cert;
}

void FollowerController::try_handover(double t) {
  const auto& L = scenario_.learning;
  Vec candidate;
  const Certificate cert = L.learner.evaluation == LearnerSpec::Evaluation::LeastSquares
                               ? least_squares_candidate(candidate)
                               : gradient_flow_candidate(candidate);
  CandidateRecord rec{t, candidate, cert.accepted, cert.accepted && L.hand_over, cert.reason, cert.residual_ratio};
  handovers_.candidates.push_back(rec);
  if (cert.accepted && !L.hand_over) {
    ++handovers_.certified_not_handed_over;
    return;
  }
  if (cert.accepted) {
    if (scenario_.separate_learner()) {
      learned_weights_ = candidate;
      charge_learned_ = true;
    } else {
      weights_ = candidate;
    }
    if (L.learner.evaluation == LearnerSpec::Evaluation::LeastSquares) learner_ = candidate;
    ++handovers_.accepted;
    handovers_.accepted_at.push_back(t);
    reevaluate_samples();  // the data stay valid; the target policy changed
    return;
  }
  ++handovers_.rejected;
  handovers_.last_reason = cert.reason;
  std::string key;
  for (char c : cert.reason) {
    if (c == ':' || c == '(') break;
    key += c;
  }
  ++handovers_.rejections[key];
}

double FollowerController::alpha_for_current_stack() {
  const auto& integ = scenario_.learning.integrator;
  const int stack = scenario_.learning.method == LearningSpec::Method::CertifiedOffPolicy ? static_cast<int>(samples_.size())
                                                                                          : replay_.size();
  // The design's gain is computed (and reported as alpha_c_required) also when a fixed alpha is used.
  gain_ = critic_gain(design_, scenario_.learning, sigma_min_, stack);
  if (integ.alpha) return std::min(*integ.alpha, integ.alpha_cap);
  return std::min(gain_.alpha_required, integ.alpha_cap);
}

void FollowerController::integrate_critic(const Vec& w, double h) {
  const auto& integ = scenario_.learning.integrator;
  if (integ.scheme == CriticIntegratorSpec::Scheme::Proximal)
    proximal_update(objective_, w, h, integ.newton_iterations, next_weights_, update_workspace_);
  else
    euler_update(objective_, w, h, next_weights_, update_workspace_);
}

void FollowerController::update_critic(double t, const Vec& delta_phi, double rho, bool window_full) {
  const auto& L = scenario_.learning;
  objective_.clear();
  if (window_full) objective_.add(delta_phi, rho, L.k1, L.k2);
  for (const auto& s : replay_.samples()) objective_.add(s.delta_phi, s.rho, L.k1_replay, L.k2_replay);
  if (objective_.terms() == 0) return;
  alpha_c_ = alpha_for_current_stack();
  const double h = alpha_c_ * scenario_.time.dt;
  integrate_critic(weights_, h);
  const Vec& next = next_weights_;

  // Critic-health monitor.
  std::string reason;
  if (!next.allFinite()) reason = "non-finite weights";
  else if (next.norm() > L.health.max_weight_norm) reason = "weight norm " + std::to_string(next.norm()) + " exceeds " + std::to_string(L.health.max_weight_norm);
  else if (window_full && !(std::abs(bellman_residual(next, delta_phi, rho)) <= L.health.max_residual))
    reason = "residual exceeds " + std::to_string(L.health.max_residual);
  if (reason.empty()) {
    weights_ = next;
    return;
  }
  ++health_.rejected_updates;
  if (health_.healthy) {
    health_.healthy = false;
    health_.diverged_at = t;
    health_.reason = reason;
  }
  if (L.health.fallback == HealthSpec::Fallback::Initial) weights_ = initial_weights_;
  learning_ = false;  // a diverged critic stops learning; the fallback critic stays in charge
}

}  // namespace kairos::agent
