#include "kairos/agent/transient_plan.hpp"

#include <cmath>
#include <stdexcept>

namespace kairos::agent {

namespace {
// (1 - e^{-k r H}) / (k r): the integral of e^{-k r t} over [0, H].
double decay_integral(double k, double r, double horizon) { return -std::expm1(-k * r * horizon) / (k * r); }
}  // namespace

double sliding_cost(const StatePenalty& q, const Vec& chi_p0, double slope, double horizon) {
  const Eigen::Index m = chi_p0.size();
  if (!(slope > 0) || !(horizon > 0)) throw std::invalid_argument("sliding_cost: slope and horizon must be positive");
  if (q.q.size() != 2 * m) throw std::invalid_argument("sliding_cost: Q has " + std::to_string(q.q.size()) + " entries, chi has 2 x " + std::to_string(m));
  const Vec p2 = chi_p0.cwiseAbs2();
  const double A = q.q.head(m).dot(p2) + slope * slope * q.q.tail(m).dot(p2);
  const double n0 = chi_p0.norm() * std::sqrt(1.0 + slope * slope);
  double j = A * decay_integral(2.0, slope, horizon);
  if (q.lambda_x != 0 && n0 > 0) {
    j += q.lambda_x * q.kappa1 * std::pow(n0, 2 * q.gamma1) * decay_integral(2 * q.gamma1, slope, horizon);
    j += q.lambda_x * q.kappa2 * std::pow(n0, 2 * q.nu) * decay_integral(2 * q.nu, slope, horizon);
  }
  return j;
}

double planned_slope(const StatePenalty& q, const Vec& chi_p0, double horizon) {
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  double lo = std::log(1e-3), hi = std::log(1e3);
  auto J = [&](double s) { return sliding_cost(q, chi_p0, std::exp(s), horizon); };
  double x1 = hi - phi * (hi - lo), x2 = lo + phi * (hi - lo);
  double f1 = J(x1), f2 = J(x2);
  for (int it = 0; it < 80; ++it) {
    if (f1 < f2) {
      hi = x2, x2 = x1, f2 = f1;
      x1 = hi - phi * (hi - lo), f1 = J(x1);
    } else {
      lo = x1, x1 = x2, f1 = f2;
      x2 = lo + phi * (hi - lo), f2 = J(x2);
    }
  }
  return std::exp(0.5 * (lo + hi));
}

Vec transient_critic(double slope, double c_max, double s_p, double s_v, double c_fraction, double margin) {
  if (!(slope > 0) || !(c_max > 0) || !(s_p > 0) || !(s_v > 0) || !(c_fraction > 0 && c_fraction <= 1) || !(margin > 0 && margin < 1))
    throw std::invalid_argument("transient_critic: slope, c_max, scales positive; c_fraction in (0, 1], margin in (0, 1)");
  const double c = c_fraction * (std::isfinite(c_max) ? c_max : 1.0);
  const double b = 2.0 * c * slope * s_p / s_v;
  const double a = (b / (2.0 * margin)) * (b / (2.0 * margin)) / c;
  Vec w(3);
  w << a, b, c;
  return w;
}

void TransientObserver::add(const SmallVec& chi) {
  const Eigen::Index m = chi.size() / 2;
  const double n = chi.norm();
  if (chi0_norm_ < 0) {
    chi0_norm_ = n;
    chi_p0_ = chi.head(m);
  }
  if (entered_) return;
  if (n <= radius_) {
    entered_ = true;
    return;
  }
  if (n > 0.8 * chi0_norm_) return;
  sum_pv_ += chi.head(m).dot(chi.tail(m));
  sum_pp_ += chi.head(m).squaredNorm();
  ++samples_;
}

std::optional<double> TransientObserver::slope() const {
  if (samples_ < 10 || !(sum_pp_ > 0)) return std::nullopt;
  return -sum_pv_ / sum_pp_;
}

void TransientObserver::restore(const State& s) {
  chi_p0_ = s.chi_p0;
  chi0_norm_ = s.chi0_norm;
  sum_pv_ = s.sum_pv;
  sum_pp_ = s.sum_pp;
  samples_ = s.samples;
  entered_ = s.entered;
}

}  // namespace kairos::agent
