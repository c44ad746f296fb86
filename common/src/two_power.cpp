#include "kairos/two_power.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace kairos {

TwoPowerExponents::TwoPowerExponents(double g1, double g2) : gamma1(g1), gamma2(g2) {
  if (!(g1 > 0.0 && g1 < 1.0 && g2 > 1.0 && std::isfinite(g2)))
    throw std::invalid_argument("two-power exponents need 0 < gamma1 < 1 < gamma2, got gamma1=" +
                                std::to_string(g1) + ", gamma2=" + std::to_string(g2));
}

double TwoPowerExponents::c_gamma() const {
  return 2.0 * std::tgamma(a_exponent()) * std::tgamma(b_exponent()) / (gamma2 - gamma1);
}

double TwoPowerExponents::frak_c_mu_nu() const {
  const double m = mu(), n = nu();
  return std::tgamma((n - 1.0) / (n - m)) * std::tgamma((1.0 - m) / (n - m)) / (n - m);
}

double normalized_predefined_time_constant(double alpha, double beta, double p, double q, double r) {
  if (!(0 < p && p < q && p * r < 1 && q * r > 1 && alpha > 0 && beta > 0 && r > 0))
    throw std::invalid_argument("normalized_predefined_time_constant: need 0<p<q, pr<1<qr, alpha,beta,r>0");
  const double e1 = (1.0 - p * r) / (q - p), e2 = (q * r - 1.0) / (q - p);
  return std::tgamma(e1) * std::tgamma(e2) / (std::pow(alpha, r) * std::tgamma(r) * (q - p)) *
         std::pow(alpha / beta, e1);
}

double two_power_settling_bound(const TwoPowerExponents& e, double a, double b) {
  return e.c_gamma() * std::pow(a, -e.a_exponent()) * std::pow(b, -e.b_exponent());
}

double two_power_settling_integral(const TwoPowerExponents& e, double a, double b, double y0) {
  if (y0 <= 0.0) return 0.0;
  // With w = s^(1-mu):  int_0^Y0 ds / (a s^mu + b s^nu) = 1/(1-mu) int_0^W0 dw / (a + b w^p),
  // p = (nu-mu)/(1-mu) > 1, W0 = Y0^(1-mu): a smooth bounded integrand. Simpson on
  // [0, min(W0, w_x)] (w_x the balance point a = b w^p), then on a log grid beyond,
  // where w / (a + b w^p) decays like w^(1-p).
  const double mu = e.mu(), nu = e.nu();
  const double p = (nu - mu) / (1.0 - mu);
  const double w0 = std::pow(y0, 1.0 - mu);
  const double wx = std::pow(a / b, 1.0 / p);
  auto simpson = [](auto f, double lo, double hi) {
    const int n = 20000;  // even
    const double h = (hi - lo) / n;
    double acc = f(lo) + f(hi);
    for (int k = 1; k < n; ++k) acc += (k % 2 ? 4.0 : 2.0) * f(lo + k * h);
    return acc * h / 3.0;
  };
  const double w1 = std::min(w0, wx);
  double total = simpson([&](double w) { return 1.0 / (a + b * std::pow(w, p)); }, 0.0, w1);
  if (w0 > wx) {
    total += simpson(
        [&](double v) {
          const double w = wx * std::exp(v);
          return w / (a + b * std::pow(w, p));
        },
        0.0, std::log(w0 / wx));
  }
  return total / (1.0 - mu);
}

double two_power_root(const TwoPowerExponents& e, double c1, double c2, double rhs) {
  if (rhs <= 0.0) return 0.0;
  auto g = [&](double s) { return c1 * std::pow(s, e.mu()) + c2 * std::pow(s, e.nu()) - rhs; };
  double lo = 0.0, hi = 1.0;
  while (g(hi) < 0.0) hi *= 2.0;
  for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace kairos
