#include "kairos/deadline.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace kairos {

double window_rho(double gamma1, double rate_bound, double window, double energy) {
  const double a = std::pow(2.0, gamma1 - 1.0) * std::pow(rate_bound, -(1.0 - gamma1) / 2.0);
  const double b = std::pow(4.0, gamma1 - 1.0) * std::pow(window, 1.0 - gamma1) * std::pow(energy, (gamma1 - 1.0) / 2.0);
  return std::min(a, b);
}

DeadlineDesign design_deadline(const Scenario& s) {
  DeadlineDesign d;
  d.exponents = TwoPowerExponents(s.learning.gamma1, s.learning.gamma2);
  d.followers = s.followers_count();
  d.t_p = s.deadline.t_p;
  d.informativity_bound = s.deadline.informativity_bound.value_or(s.learning.replay.stop);
  d.t_max = s.learning.window;
  const double budget = d.t_p - d.informativity_bound - d.t_max;
  if (!(budget > 0))
    throw std::invalid_argument("deadline: T_p must exceed bar T_E + T_max");
  d.theta_w = s.deadline.theta_w;
  d.theta_j = s.deadline.theta_j;
  d.t_w = s.deadline.allocation * budget;
  d.t_x = (1.0 - s.deadline.allocation) * budget;
  d.c_gamma = d.exponents.c_gamma();
  d.frak_c = d.exponents.frak_c_mu_nu();
  d.lambda_cap_x = d.frak_c / ((1.0 - s.deadline.theta_j) * d.t_x);

  const double nu = d.exponents.nu();
  const double cbar = s.deadline.value_bound;
  const double energy = d.t_max * cbar * s.deadline.operating_radius * s.deadline.operating_radius;
  d.rho_window = window_rho(d.exponents.gamma1, s.deadline.value_rate_bound, d.t_max, energy);
  d.c1 = s.cost.kappa1 * std::pow(cbar, -d.exponents.gamma1);
  d.c2 = s.cost.kappa2 * std::pow(cbar, -nu);
  const double n2 = std::pow(2.0 * d.followers, nu - 1.0);
  d.lambda_x_required = std::max(d.lambda_cap_x / (d.c1 * d.rho_window),
                                 n2 * d.lambda_cap_x / (d.c2 * std::pow(d.t_max, 1.0 - nu)));
  d.lambda_x_synthesised = !s.cost.lambda_x.has_value();
  d.lambda_x = s.cost.lambda_x.value_or(d.lambda_x_required);
  return d;
}

CriticGain critic_gain(const DeadlineDesign& d, const LearningSpec& l, double sigma, int stack_size) {
  CriticGain g;
  const auto& e = d.exponents;
  const double g1 = e.gamma1, g2 = e.gamma2, A = e.a_exponent(), B = e.b_exponent();
  const double M = std::max(1, stack_size);
  if (!(sigma > 0)) {
    g.alpha_w = g.alpha_exact = g.alpha_x = g.alpha_required = std::numeric_limits<double>::infinity();
    return g;
  }
  g.h1 = std::pow(2.0, -(g1 + 1.0)) * l.k1_replay * std::pow(sigma, g1 + 1.0);
  g.h2 = std::pow(2.0, -(g2 + 1.0)) * l.k2_replay * std::pow(M, (1.0 - g2) / 2.0) * std::pow(sigma, g2 + 1.0);
  const double gg = std::tgamma(A) * std::tgamma(B);
  g.alpha_w = gg / ((1.0 - d.theta_w) * d.t_w * (g2 - g1)) * std::pow(g.h1, -A) * std::pow(g.h2, -B);
  g.alpha_exact = gg / (d.t_w * (g2 - g1) * sigma * sigma * std::pow(l.k1_replay, A) * std::pow(l.k2_replay, B) *
                        std::pow(M, (1.0 - g1) * (1.0 - g2) / (2.0 * (g2 - g1))));
  const double n2 = std::pow(2.0 * d.followers, e.nu() - 1.0);
  g.alpha_x = 0.5 * std::max(std::pow(d.lambda_cap_x / g.h1, 1.0 / e.mu()), std::pow(n2 * d.lambda_cap_x / g.h2, 1.0 / e.nu()));
  g.alpha_required = std::max(g.alpha_w, g.alpha_x);
  return g;
}

}  // namespace kairos
