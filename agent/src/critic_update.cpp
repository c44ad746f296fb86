#include "kairos/agent/critic_update.hpp"

#include <cmath>

#include "kairos/agent/bellman.hpp"
#include "kairos/agent/replay_stack.hpp"

namespace kairos::agent {

void ResidualObjective::add(const Vec& delta_phi, double rho, double k1, double k2) {
  terms_.push_back({delta_phi, rho, regressor_norm(delta_phi), k1, k2});
}

double ResidualObjective::value(const Vec& w) const {
  double v = 0.0;
  for (const auto& t : terms_) {
    const double a = std::abs(bellman_residual(w, t.delta_phi, t.rho));
    v += (t.k1 * std::pow(a, e_.gamma1 + 1.0) / (e_.gamma1 + 1.0) + t.k2 * std::pow(a, e_.gamma2 + 1.0) / (e_.gamma2 + 1.0)) /
         t.mu;
  }
  return v;
}

Vec ResidualObjective::gradient(const Vec& w) const {
  Vec g = Vec::Zero(w.size());
  for (const auto& t : terms_) {
    const double d = bellman_residual(w, t.delta_phi, t.rho);
    const double a = std::abs(d);
    const double s = (d > 0) - (d < 0);
    g += (s * (t.k1 * std::pow(a, e_.gamma1) + t.k2 * std::pow(a, e_.gamma2)) / t.mu) * t.delta_phi;
  }
  return g;
}

Mat ResidualObjective::hessian(const Vec& w, double floor) const {
  Mat h = Mat::Zero(w.size(), w.size());
  for (const auto& t : terms_) {
    const double a = std::max(std::abs(bellman_residual(w, t.delta_phi, t.rho)), floor);
    const double c = (t.k1 * e_.gamma1 * std::pow(a, e_.gamma1 - 1.0) + t.k2 * e_.gamma2 * std::pow(a, e_.gamma2 - 1.0)) / t.mu;
    h.selfadjointView<Eigen::Lower>().rankUpdate(t.delta_phi, c);
  }
  return h.selfadjointView<Eigen::Lower>();
}

Vec euler_update(const ResidualObjective& objective, const Vec& w, double step) {
  return w - step * objective.gradient(w);
}

Vec proximal_update(const ResidualObjective& objective, const Vec& w, double step, int iterations) {
  if (objective.terms() == 0) return w;
  const double inv = 1.0 / step;
  auto prox = [&](const Vec& v) { return objective.value(v) + 0.5 * inv * (v - w).squaredNorm(); };
  Vec v = w;
  double f = prox(v);
  for (int it = 0; it < iterations; ++it) {
    const Vec grad = objective.gradient(v) + inv * (v - w);
    const double gnorm = grad.norm();
    if (!(gnorm > 1e-14 * (1.0 + inv * v.norm()))) break;
    Mat h = objective.hessian(v);
    h.diagonal().array() += inv;
    Vec dir = -h.ldlt().solve(grad);
    if (!dir.allFinite() || dir.dot(grad) >= 0) dir = -grad / (objective.hessian(v).norm() + inv);
    // Armijo backtracking: accept only a decrease of the proximal objective.
    double t = 1.0;
    bool moved = false;
    for (int ls = 0; ls < 40; ++ls, t *= 0.5) {
      const Vec cand = v + t * dir;
      const double fc = prox(cand);
      if (std::isfinite(fc) && fc <= f + 1e-4 * t * grad.dot(dir)) {
        v = cand;
        f = fc;
        moved = true;
        break;
      }
    }
    if (!moved) break;
  }
  return v;
}

}  // namespace kairos::agent
