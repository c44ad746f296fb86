#pragma once
// Inverse deadline design (Section IV): the user assigns T_p, the gains follow.
//
//   T_W = vartheta_T (T_p - bar T_E - T_max),  T_X = (1 - vartheta_T)(T_p - bar T_E - T_max)
//   Lambda_X = frak_C_{mu,nu} / ((1 - theta_J) T_X)
//   lambda_x >= max{ Lambda_X / min_i c_i1 rho_iT,  (2N)^(nu-1) Lambda_X / min_i c_i2 T_i^(1-nu) }
//   c_i1 = kappa_i1 bar c_i^-gamma1,  c_i2 = kappa_i2 bar c_i^-nu
//   rho_iT = min{ 2^(gamma1-1) L^(-(1-gamma1)/2), 4^(gamma1-1) T_i^(1-gamma1) bar I_i^((gamma1-1)/2) },
//            bar I_i = T_i bar c_i r_Omega^2                                     (Lemma 5)
//   underline h_i1 = 2^-(gamma1+1) k1r varsigma^(gamma1+1)
//   underline h_i2 = 2^-(gamma2+1) k2r M^((1-gamma2)/2) varsigma^(gamma2+1)
//   alpha_W,i = Gamma(A) Gamma(B) / ((1-theta_W) T_W (gamma2-gamma1)) h_i1^-A h_i2^-B   (eq. alpha_ci_practical)
//   alpha_X,i = 1/2 max{ (Lambda_X / h_i1)^(1/mu), ((2N)^(nu-1) Lambda_X / h_i2)^(1/nu) }
//   alpha_c,i = max{alpha_W,i, alpha_X,i}
#include "kairos/scenario.hpp"
#include "kairos/two_power.hpp"

namespace kairos {

struct DeadlineDesign {
  TwoPowerExponents exponents{0.65, 1.70};
  int followers = 0;
  double t_p = 0, informativity_bound = 0, t_max = 0;
  double t_w = 0, t_x = 0;
  double theta_w = 0.5, theta_j = 0.5;
  double c_gamma = 0, frak_c = 0;
  double lambda_cap_x = 0;   ///< Lambda_X
  double rho_window = 0;     ///< rho_{i,T} (the same for every follower: shared parameters)
  double c1 = 0, c2 = 0;     ///< c_i1, c_i2
  double lambda_x_required = 0;  ///< the synthesised lower bound
  double lambda_x = 0;           ///< what the run uses (scenario value or the bound)
  bool lambda_x_synthesised = true;
};

/// Everything that does not depend on measured data. Throws
/// std::invalid_argument when T_p <= bar T_E + T_max.
DeadlineDesign design_deadline(const Scenario& scenario);

/// rho_{gamma1,T} of Lemma 5.
double window_rho(double gamma1, double rate_bound, double window, double window_energy_bound);

struct CriticGain {
  double h1 = 0, h2 = 0;      ///< underline h_i1, underline h_i2
  double alpha_w = 0;         ///< eq. alpha_ci_practical
  double alpha_exact = 0;     ///< eq. alpha_ci_exact
  double alpha_x = 0;
  double alpha_required = 0;  ///< max(alpha_w, alpha_x); inf when varsigma = 0
};

/// The critic gains that the measured informativity varsigma and the stack
/// size M call for.
CriticGain critic_gain(const DeadlineDesign& design, const LearningSpec& learning, double sigma_min, int stack_size);

}  // namespace kairos
