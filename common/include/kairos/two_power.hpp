#pragma once
// Constants of the two-power settling-time comparison (Lemma 2, Remark 2,
// Theorem 1 of the paper) and the scalar comparison integral itself.
//
// For 0 < gamma1 < 1 < gamma2:
//   mu = (gamma1 + 1)/2,  nu = (gamma2 + 1)/2
//   A = (gamma2 - 1)/(gamma2 - gamma1),  B = (1 - gamma1)/(gamma2 - gamma1)
//   C_gamma = 2 Gamma(A) Gamma(B) / (gamma2 - gamma1)
//   frak_C_{mu,nu} = Gamma((nu-1)/(nu-mu)) Gamma((1-mu)/(nu-mu)) / (nu - mu)
// and  Y' <= -a Y^mu - b Y^nu  settles before  C_gamma a^-A b^-B.
namespace kairos {

struct TwoPowerExponents {
  double gamma1;
  double gamma2;

  /// Throws std::invalid_argument unless 0 < gamma1 < 1 < gamma2.
  TwoPowerExponents(double g1, double g2);

  double mu() const { return 0.5 * (gamma1 + 1.0); }
  double nu() const { return 0.5 * (gamma2 + 1.0); }
  double a_exponent() const { return (gamma2 - 1.0) / (gamma2 - gamma1); }  ///< A_gamma
  double b_exponent() const { return (1.0 - gamma1) / (gamma2 - gamma1); }  ///< B_gamma
  double c_gamma() const;          ///< C_gamma (Remark 2)
  double frak_c_mu_nu() const;     ///< frak C_{mu,nu} (before Theorem 3)
};

/// Theorem 1: gamma_{p,q,r} of the normalised predefined-time comparison.
double normalized_predefined_time_constant(double alpha, double beta, double p, double q, double r);

/// Lemma 2's uniform bound C_gamma a^-A b^-B on the settling time of
/// Y' = -a Y^mu - b Y^nu.
double two_power_settling_bound(const TwoPowerExponents& e, double a, double b);

/// The exact settling time int_0^{Y0} ds / (a s^mu + b s^nu), by composite
/// Simpson quadrature on a logarithmic grid plus the analytic tail near 0.
double two_power_settling_integral(const TwoPowerExponents& e, double a, double b, double y0);

/// Positive root of c1 s^mu + c2 s^nu = rhs (eqs. Vbar_ci_root, network_Jbar_root).
double two_power_root(const TwoPowerExponents& e, double c1, double c2, double rhs);

}  // namespace kairos
