#include "kairos/agent/follower.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "kairos/agent/policy.hpp"
#include "kairos/graph.hpp"
#include "kairos/input_model.hpp"

namespace kairos::agent {

FollowerController::FollowerController(const Scenario& s, int index, const DeadlineDesign& design)
    : scenario_(s),
      index_(index),
      design_(design),
      basis_(s.critic),
      penalty_{s.cost.q, design.lambda_x, s.cost.kappa1, s.cost.kappa2, s.learning.gamma1,
               0.5 * (s.learning.gamma2 + 1.0)},
      window_(static_cast<int>(std::llround(s.learning.window / s.time.dt)), basis_.size(), s.time.dt),
      replay_(s.learning.replay.capacity, basis_.size(), s.learning.replay.selection),
      objective_(design.exponents),
      weights_(s.critic.initial_weights),
      initial_weights_(s.critic.initial_weights),
      last_command_(Vec::Zero(s.m)),
      learning_(s.learning.enabled),
      replay_period_steps_(std::llround(s.learning.replay.period / s.time.dt)) {
  if (index < 0 || index >= s.followers_count()) throw std::out_of_range("FollowerController: bad follower index");
}

NeighbourStatus FollowerController::status(const Vec& x) const {
  const auto& f = scenario_.followers[static_cast<std::size_t>(index_)];
  return {index_ + 1, x - f.offset, input_diagonal(scenario_.input_matrix, index_, x),
          input_diagonal(scenario_.disturbance_matrix, index_, x), last_command_};
}

FollowerOutput FollowerController::step(long k, double t, const Vec& x, const std::vector<NeighbourStatus>& nbs,
                                        const Vec& leader_state) {
  const auto& g = scenario_.graph;
  const auto& f = scenario_.followers[static_cast<std::size_t>(index_)];
  const auto& nb_ids = g.neighbours(index_);
  if (nbs.size() != nb_ids.size())
    throw std::invalid_argument("follower " + std::to_string(index_ + 1) + ": expected " +
                                std::to_string(nb_ids.size()) + " neighbour statuses, got " + std::to_string(nbs.size()));

  // 1. chi_i
  std::vector<Vec> shifted;
  shifted.reserve(nbs.size());
  for (const auto& s : nbs) shifted.push_back(s.shifted_state);
  FollowerOutput out;
  out.chi = coordination_error(g, index_, x - f.offset, shifted, leader_state);

  // 2. policy and running cost with W_k
  basis_.evaluate(out.chi, phi_, jac_);
  const Vec grad = jac_.transpose() * weights_;
  const double kappa = g.kappa(index_);
  const Vec gi = input_diagonal(scenario_.input_matrix, index_, x);
  const Vec di = input_diagonal(scenario_.disturbance_matrix, index_, x);
  const Mat G = velocity_channel_matrix(kappa * gi);
  Vec z = policy_argument(scenario_.control.u_bar, scenario_.control.r, G, grad);
  const auto& ex = scenario_.learning.excitation;
  if (ex.kind == ExcitationSpec::Kind::Sines && t < ex.stop)
    for (Eigen::Index l = 0; l < z.size(); ++l)
      for (Eigen::Index q = 0; q < ex.frequencies.size(); ++q)
        z(l) += ex.amplitude * std::sin(ex.frequencies(q) * t + static_cast<double>(index_ + l + q));
  out.command = saturate(scenario_.control.u_bar, z);

  const double gamma = scenario_.cost.attenuation;
  Mat Bi(scenario_.n, 2 * scenario_.m);
  Bi << velocity_channel_matrix(kappa * di), velocity_channel_matrix(kappa * gi);
  const Vec varpi_i = adversary_estimate(gamma, scenario_.cost.t_self, Bi, grad);
  double r_hat = penalty_(out.chi) + saturated_utility(out.command, scenario_.control.u_bar, scenario_.control.r) -
                 gamma * gamma * varpi_i.cwiseAbs2().dot(scenario_.cost.t_self);
  for (std::size_t q = 0; q < nbs.size(); ++q) {
    const double a = g.a(index_, nb_ids[q]);
    Mat Bij(scenario_.n, 2 * scenario_.m);
    Bij << velocity_channel_matrix(-a * nbs[q].disturbance_diagonal), velocity_channel_matrix(-a * nbs[q].input_diagonal);
    const Vec varpi_j = adversary_estimate(gamma, scenario_.cost.t_neighbour, Bij, grad);
    r_hat += saturated_utility(nbs[q].last_command, scenario_.control.u_bar, scenario_.control.r_neighbour) -
             gamma * gamma * varpi_j.cwiseAbs2().dot(scenario_.cost.t_neighbour);
  }

  // 3. Bellman window and replay
  window_.push(phi_, r_hat);
  out.weights = weights_;
  out.residual = std::numeric_limits<double>::quiet_NaN();
  Vec delta_phi;
  double rho = 0.0;
  if (window_.full()) {
    delta_phi = window_.delta_phi();
    rho = window_.integral();
    out.residual = bellman_residual(weights_, delta_phi, rho);
    const auto& rp = scenario_.learning.replay;
    if (t >= rp.start - 1e-12 && t <= rp.stop + 1e-12 && k % replay_period_steps_ == 0) {
      if (replay_.offer({delta_phi, rho, t})) {
        sigma_min_ = replay_.informativity();
        if (!informativity_time_ && replay_.size() >= basis_.size() &&
            sigma_min_ > rp.informativity_threshold)
          informativity_time_ = t;
      }
    }
  }
  out.sigma_min = sigma_min_;

  // 4. critic update
  if (learning_) update_critic(t, delta_phi, rho, window_.full());
  out.alpha_c = learning_ ? alpha_c_ : 0.0;

  // 5. command
  if (!out.command.allFinite()) throw std::runtime_error("follower " + std::to_string(index_ + 1) +
                                                         ": non-finite command from finite weights; inputs are not finite");
  last_command_ = out.command;
  return out;
}

double FollowerController::alpha_for_current_stack() {
  const auto& integ = scenario_.learning.integrator;
  if (integ.alpha) return std::min(*integ.alpha, integ.alpha_cap);
  gain_ = critic_gain(design_, scenario_.learning, sigma_min_, replay_.size());
  return std::min(gain_.alpha_required, integ.alpha_cap);
}

void FollowerController::update_critic(double t, const Vec& delta_phi, double rho, bool window_full) {
  const auto& L = scenario_.learning;
  objective_.clear();
  if (window_full) objective_.add(delta_phi, rho, L.k1, L.k2);
  for (const auto& s : replay_.samples()) objective_.add(s.delta_phi, s.rho, L.k1_replay, L.k2_replay);
  if (objective_.terms() == 0) return;
  alpha_c_ = alpha_for_current_stack();
  const double h = alpha_c_ * scenario_.time.dt;
  const Vec next = L.integrator.scheme == CriticIntegratorSpec::Scheme::Proximal
                       ? proximal_update(objective_, weights_, h, L.integrator.newton_iterations)
                       : euler_update(objective_, weights_, h);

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
